"""Scenario: the round trips and every error class with its location, as the CLI says it."""

from __future__ import annotations

import json
import pathlib

import pytest

import sdmg


def scenario_files(root: pathlib.Path) -> list[pathlib.Path]:
    files = sorted((root / "examples").glob("*.toml"))
    files += sorted((root / "crates/sim/tests/fixtures").glob("*.toml"))
    assert files
    return files


def test_example_round_trips_through_toml_and_dict():
    s = sdmg.Scenario.example()
    text = s.to_toml()
    back = sdmg.Scenario.from_toml(text)
    assert back == s
    assert back.to_toml() == text
    assert sdmg.Scenario.from_dict(s.to_dict()) == s
    assert sdmg.Scenario.from_toml(sdmg.Scenario.example_toml()) == s
    # a change is seen
    d = s.to_dict()
    d["seed"] = s.seed + 1
    assert sdmg.Scenario.from_dict(d) != s
    assert s.name == "case-study" and s.der_ids == list(range(1, 10))


def test_every_scenario_file_round_trips(root):
    for path in scenario_files(root):
        s = sdmg.Scenario.from_toml(path)  # a PathLike
        assert sdmg.Scenario.from_toml(str(path)) == s  # a path as str
        assert sdmg.Scenario.from_toml(s.to_toml()) == s, path
        assert sdmg.Scenario.from_dict(s.to_dict()) == s, path


def test_to_dict_is_the_toml():
    d = sdmg.Scenario.example().to_dict()
    assert d["grid"]["v_ref"] == 380.0
    assert [der["id"] for der in d["der"]] == list(range(1, 10))
    assert [e["kind"] for e in d["event"]] == ["load", "load", "load", "jam"]
    json.dumps(d)  # plain data


def test_with_duration():
    s = sdmg.Scenario.example().with_duration(2.5)
    assert s.duration == 2.5
    with pytest.raises(sdmg.ScenarioError) as e:
        s.with_duration(-1.0)
    assert e.value.key == "run.duration"


# (kind, text, line, column, key) of one error of each class
BAD = {
    "syntax": ('name = "x"\n[grid\nv_ref = 1\n', 2, None, None),
    "schema": ('name = "x"\n[grid]\nvoltage = 380.0\n', 3, 1, "grid.voltage"),
    "invalid": (
        '[[der]]\nid = 1\nposition = [0, 0]\ncapacity = -5.0\n',
        4,
        12,
        "der.capacity",
    ),
}


@pytest.mark.parametrize("kind", sorted(BAD))
def test_each_error_class_has_its_location_and_the_cli_message(kind, tmp_path, cli):
    text, line, column, key = BAD[kind]
    path = tmp_path / f"{kind}.toml"
    path.write_text(text)
    with pytest.raises(sdmg.ScenarioError) as info:
        sdmg.Scenario.from_toml(path)
    e = info.value
    assert isinstance(e, ValueError)
    assert e.kind == kind
    assert e.file == str(path)
    assert e.line == line
    if column is not None:
        assert e.column == column
    else:
        assert e.column is not None and e.column >= 1
    assert e.key == key
    assert e.snippet is not None and "^" in e.snippet
    assert str(e).startswith(f"{path}:{line}:{e.column}: ")
    assert e.message in str(e)
    code, out, err = cli("select", path)
    assert code == 2 and out == ""
    assert err == f"sdmg: error: {e}\n"
    # the same from text, named <string>
    with pytest.raises(sdmg.ScenarioError) as info:
        sdmg.Scenario.from_toml(text)
    assert (info.value.file, info.value.line, info.value.kind) == ("<string>", line, kind)


def test_io_errors(tmp_path, cli):
    missing = tmp_path / "missing.toml"
    with pytest.raises(sdmg.ScenarioError) as info:
        sdmg.Scenario.from_toml(missing)
    e = info.value
    assert (e.kind, e.file, e.line, e.column, e.key) == ("io", str(missing), None, None, None)
    assert "cannot read file" in str(e)
    code, _, err = cli("select", missing)
    assert code == 2 and err == f"sdmg: error: {e}\n"

    binary = tmp_path / "latin1.toml"
    binary.write_bytes(b'name = "caf\xe9"\n')
    with pytest.raises(sdmg.ScenarioError) as info:
        sdmg.Scenario.from_toml(binary)
    e = info.value
    assert (e.kind, e.line, e.column) == ("io", 1, 12)
    assert "not valid UTF-8" in e.message
    code, _, err = cli("select", binary)
    assert code == 2 and err == f"sdmg: error: {e}\n"


def test_from_dict_errors_name_the_key():
    d = sdmg.Scenario.example().to_dict()
    d["der"][3]["capacity"] = -1.0
    with pytest.raises(sdmg.ScenarioError) as info:
        sdmg.Scenario.from_dict(d)
    e = info.value
    assert (e.kind, e.key, e.file) == ("invalid", "der.capacity", "<dict>")
    assert e.line is not None and e.column is not None
    d = sdmg.Scenario.example().to_dict()
    d["wireless"]["rnage"] = 1.0
    with pytest.raises(sdmg.ScenarioError) as info:
        sdmg.Scenario.from_dict(d)
    assert (info.value.kind, info.value.key) == ("schema", "wireless.rnage")
    with pytest.raises(ValueError, match="None has no TOML form"):
        sdmg.Scenario.from_dict({"name": None})
    with pytest.raises(TypeError):
        sdmg.Scenario.from_dict([1, 2])  # type: ignore[arg-type]


def test_select_is_the_cli_json(root, cli):
    for path in [None, *scenario_files(root)]:
        if path is None:
            s = sdmg.Scenario.example()
            path = root / "target" / "case-study.toml"
            path.write_text(sdmg.Scenario.example_toml())
        else:
            s = sdmg.Scenario.from_toml(path)
        code, out, err = cli("select", "--json", path)
        assert code == 0, err
        assert sdmg.select(s) == json.loads(out)
        code, out, _ = cli("select", "--json", "--exhaustive", path)
        assert sdmg.select(s, exhaustive=True) == json.loads(out)


def test_ptch_is_the_cli_json(root, cli):
    example = root / "examples" / "fourteen-ders.toml"
    cases = [
        ({}, []),
        ({"protocol": "paper"}, ["--protocol", "paper"]),
        (
            {"ders": 16, "tertiary_period": 40.0, "recovery_rounds": 2},
            ["--ders", "16", "--tertiary-period", "40", "--recovery-rounds", "2"],
        ),
        ({"tag_bits": 16}, ["--tag-bits", "16"]),
        ({"scenario": sdmg.Scenario.from_toml(example)}, ["--scenario", str(example)]),
    ]
    for kwargs, flags in cases:
        code, out, err = cli("ptch", "--json", *flags)
        assert code == 0, err
        assert sdmg.ptch(**kwargs) == json.loads(out), flags
    assert "resilient" in sdmg.ptch()
    assert "resilient" not in sdmg.ptch(protocol="paper")
    # the same messages
    code, _, err = cli("ptch", "--protocol", "paper", "--noise", "0.1")
    assert code == 2
    with pytest.raises(ValueError) as info:
        sdmg.ptch(protocol="paper", noise=0.1)
    assert err == f"sdmg: error: {info.value}\n"
    code, _, err = cli("ptch", "--guard=-1")
    assert code == 2
    with pytest.raises(ValueError) as info:
        sdmg.ptch(guard=-1.0)
    assert err == f"sdmg: error: {info.value}\n"
    with pytest.raises(ValueError, match="recovery-rounds"):
        sdmg.ptch(recovery_rounds=9)


def test_a_panic_becomes_an_internal_error():
    with pytest.raises(sdmg.InternalError, match="internal error: boom 42") as info:
        sdmg._sdmg._panic_for_test("boom 42")
    assert isinstance(info.value, RuntimeError)
