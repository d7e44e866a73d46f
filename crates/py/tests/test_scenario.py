"""Scenario: the round trips and every error class with its location, as the CLI says it."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys
import warnings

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


def test_select_is_the_cli_json(root, cli, tmp_path):
    for path in [None, *scenario_files(root)]:
        if path is None:
            s = sdmg.Scenario.example()
            path = tmp_path / "case-study.toml"
            path.write_text(sdmg.Scenario.example_toml())
        else:
            s = sdmg.Scenario.from_toml(path)
        code, out, err = cli("select", "--json", path)
        assert code == 0, err
        assert sdmg.select(s) == json.loads(out)
        code, out, err = cli("select", "--json", "--exhaustive", path)
        if code == 0:
            assert sdmg.select(s, exhaustive=True) == json.loads(out)
        else:
            # Beyond 24 candidates both refuse the exhaustive search with one message (the
            # CLI's names the file, Python's the scenario).
            assert code == 2, err
            with pytest.raises(ValueError) as refused:
                sdmg.select(s, exhaustive=True)
            assert str(refused.value).split(": ", 1)[1] in err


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
    # the same messages, naming the keywords where the CLI names its flags
    code, _, err = cli("ptch", "--protocol", "paper", "--noise", "0.1")
    assert code == 2 and "--noise" in err
    with pytest.raises(ValueError) as info:
        sdmg.ptch(protocol="paper", noise=0.1)
    assert str(info.value) == (
        'noise only applies to the resilient protocol, and protocol="paper" was chosen: '
        'pass protocol="resilient", or leave them out'
    )
    assert err == "sdmg: error: " + (
        "--noise only applies to the resilient protocol, and --protocol paper was chosen: "
        "pass --protocol resilient, or leave them out\n"
    )
    code, _, err = cli("ptch", "--guard=-1")
    assert code == 2 and err.startswith("sdmg: error: --guard: ")
    with pytest.raises(ValueError) as info:
        sdmg.ptch(guard=-1.0)
    assert err == f"sdmg: error: --{info.value}\n" and str(info.value).startswith("guard: ")
    with pytest.raises(ValueError, match="^recovery_rounds: 9 is not in 0..=8$"):
        sdmg.ptch(recovery_rounds=9)
    with pytest.raises(ValueError, match="^tag_bits: 0 is not in 1..=256$"):
        sdmg.ptch(tag_bits=0)


def test_a_panic_becomes_an_internal_error():
    with pytest.raises(sdmg.InternalError, match="internal error: boom 42") as info:
        sdmg._sdmg._panic_for_test("boom 42")
    assert isinstance(info.value, RuntimeError)


def test_from_dict_takes_numpy_values():
    """numpy scalars (ints, floats, bools) and arrays where lists go, as a DataFrame or an
    array computation gives them, in a scenario dict and in an event."""
    np = pytest.importorskip("numpy")
    s = sdmg.Scenario.example()
    d = s.to_dict()
    d["seed"] = np.int64(s.seed)
    d["der"][0]["capacity"] = np.float32(3000.0)
    d["der"][1]["id"] = np.uint32(2)
    d["der"][2]["position"] = np.array(d["der"][2]["position"])
    d["grid"]["v_ref"] = np.float64(380.0)
    d["selection"]["static"] = np.array(d["selection"]["static"], dtype=np.int64)
    d["selection"]["robust"] = np.bool_(d["selection"]["robust"])
    d["event"][3]["center"] = np.array(d["event"][3]["center"])
    assert sdmg.Scenario.from_dict(d) == s
    # a changed value is taken, not dropped
    d["seed"] = np.int64(s.seed + 1)
    assert sdmg.Scenario.from_dict(d).seed == s.seed + 1
    # and a 2-D array of positions, one row per DER
    positions = np.array([der["position"] for der in s.to_dict()["der"]])
    d = s.to_dict()
    for der, xy in zip(d["der"], positions):
        der["position"] = xy
    assert sdmg.Scenario.from_dict(d) == s
    sim = sdmg.Simulation(s.with_duration(1.0))
    sim.run_until(0.2)
    sim.apply({"kind": "trip", "der": np.int64(3), "at": np.float64(0.5)})
    sim.run_until(0.6)
    assert sim.state()["der_mode"][3] == "off"
    # what has no JSON form still says so
    with pytest.raises(TypeError, match="Object of type object is not JSON serializable"):
        sdmg.Scenario.from_dict({"name": object()})


def test_importing_sdmg_does_not_import_numpy():
    code = (
        "import sys, sdmg\n"
        "sdmg.Scenario.from_dict(sdmg.Scenario.example().to_dict())\n"
        "assert 'numpy' not in sys.modules, 'numpy imported'\n"
        "print('ok')\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout == "ok\n", p.stderr


def test_a_mistyped_path_is_a_missing_file_not_toml(tmp_path, cli):
    """A str that looks like a path (ends in .toml, or one line without `=`) is read as a
    file: a missing one is an io ScenarioError naming it, not a TOML syntax error."""
    typos = ["exampels/fourteen-ders.toml", str(tmp_path / "missing"), "case_study"]
    for typo in typos:
        with pytest.raises(sdmg.ScenarioError) as info:
            sdmg.Scenario.from_toml(typo)
        e = info.value
        assert (e.kind, e.file, e.line) == ("io", typo, None), typo
        assert str(e).startswith(f"{typo}: cannot read file: ")
    for typo in typos:
        for read in (sdmg.Scenario.from_file, sdmg.simulate):
            with pytest.raises(sdmg.ScenarioError) as info:
                read(typo)
            e = info.value
            assert (e.kind, e.file, e.line) == ("io", typo, None), (typo, read)
            assert str(e).startswith(f"{typo}: cannot read file: ")
    # with the CLI's message for the same path
    missing = str(tmp_path / "missing")
    with pytest.raises(sdmg.ScenarioError) as info:
        sdmg.Scenario.from_toml(missing)
    code, _, err = cli("select", missing)
    assert code == 2 and err == f"sdmg: error: {info.value}\n"
    # one line of TOML text is still text, and an existing file a file
    with pytest.raises(sdmg.ScenarioError) as info:
        sdmg.Scenario.from_toml("name = 'x'")
    assert (info.value.kind, info.value.file) == ("invalid", "<string>")
    odd = tmp_path / "a=b"
    odd.write_text(sdmg.Scenario.example_toml())
    assert sdmg.Scenario.from_toml(str(odd)) == sdmg.Scenario.example()
    assert sdmg.Scenario.from_file(odd).origin == str(odd)
    # from_file never takes text
    with pytest.raises(sdmg.ScenarioError, match="cannot read file"):
        sdmg.Scenario.from_file(sdmg.Scenario.example_toml()[:40])


def test_a_path_is_a_scenario_everywhere(root, tmp_path):
    """simulate, Simulation, select, ptch and the experiments take a path (str or PathLike)
    to a TOML file where they take a Scenario, read as Scenario.from_toml reads it."""
    small = root / "crates/py/tests/small.toml"
    s = sdmg.Scenario.from_toml(small)
    short = tmp_path / "short.toml"
    short.write_text(s.with_duration(0.5).to_toml())
    for path in (short, str(short)):
        r = sdmg.simulate(path)
        assert r.summary == sdmg.simulate(sdmg.Scenario.from_toml(short)).summary
        sim = sdmg.Simulation(path)
        assert sim.scenario == sdmg.Scenario.from_toml(short)
        assert sim.scenario.origin == str(short)
    for path in (small, str(small)):
        assert sdmg.select(path) == sdmg.select(s)
        assert sdmg.ptch(path) == sdmg.ptch(s)
        assert sdmg.realizations(path, 20).result_json == sdmg.realizations(s, 20).result_json
        assert (sdmg.topologies(path, 2, 10).result_json
                == sdmg.topologies(s, 2, 10).result_json)
        assert sdmg.campaign(path, runs=1).result_json == sdmg.campaign(s, runs=1).result_json
        assert sdmg.campaign(path, runs=1, shard=(1, 1)) == sdmg.campaign(s, runs=1, shard=(1, 1))
    assert sdmg.security(small, 1).result_json == sdmg.security(s, 1).result_json
    # errors name the file
    missing = tmp_path / "nope.toml"
    for call in (sdmg.simulate, sdmg.Simulation, sdmg.select, sdmg.ptch, sdmg.realizations,
                 sdmg.topologies, sdmg.security, sdmg.attack,
                 lambda p: sdmg.campaign(p, runs=1)):
        with pytest.raises(sdmg.ScenarioError) as info:
            call(missing)
        assert (info.value.kind, info.value.file) == ("io", str(missing))
    with pytest.raises(TypeError, match="expected a Scenario or a path"):
        sdmg.simulate(42)  # type: ignore[arg-type]


def test_under_generation_the_listed_capacities_are_not_a_run_s():
    """With [generation] every period's capacities are drawn, the first one's at t = 0
    included: a listed capacity changes select (the listed capacities' selection) and not a
    run (docs/python.md says so); without [generation] the run has the listed ones."""
    s = sdmg.Scenario.example().with_duration(20.0)
    d = s.to_dict()
    d["der"][0]["capacity"] = 500.0
    with pytest.warns(sdmg.ScenarioWarning, match="a run never uses it"):
        edited = sdmg.Scenario.from_dict(d)
    assert sdmg.select(edited) != sdmg.select(s)
    assert sdmg.simulate(edited).summary == sdmg.simulate(s).summary
    del d["generation"]
    listed = sdmg.simulate(sdmg.Scenario.from_dict(d)).periods[0]["capacity"]
    assert listed[1] == 500.0


def test_a_capacity_under_generation_that_no_draw_gives_is_warned_of(tmp_path, cli):
    """A [[der]] capacity outside [generation]'s [min, max] is a ScenarioWarning through
    warnings.warn, with the CLI's line (its stderr says `warning: ` before it), and stays on
    the scenario as Scenario.warnings; a capacity within the range, or no [generation], is
    not warned of."""
    text = sdmg.Scenario.example_toml().replace("capacity = 3200.0", "capacity = 500.0", 1)
    path = tmp_path / "edited.toml"
    path.write_text(text)
    with pytest.warns(sdmg.ScenarioWarning) as record:
        s = sdmg.Scenario.from_file(path)
    assert len(record) == 1
    w = record[0].message
    assert isinstance(w, sdmg.ScenarioWarning) and isinstance(w, UserWarning)
    line = text.splitlines().index("capacity = 500.0") + 1
    assert (w.file, w.line, w.key) == (str(path), line, "der.capacity")
    assert w.message.startswith("DER 2: capacity = 500.0 W lies outside [generation]'s "
                                "[1000, 4000] W; every period's capacity is drawn")
    assert str(w) == f"{path}:{line}: der.capacity: {w.message}"
    assert [str(x) for x in s.warnings] == [str(w)]
    code, _, err = cli("select", path)
    assert code == 0
    assert err == f"warning: {w}\n"
    # Text and dict are warned of too, naming their origin; a copy keeps them unwarned.
    with pytest.warns(sdmg.ScenarioWarning, match="^<string>:"):
        assert sdmg.Scenario.from_toml(text) == s
    with pytest.warns(sdmg.ScenarioWarning, match="^<dict>:"):
        sdmg.Scenario.from_dict(s.to_dict())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(s.with_duration(5.0).warnings) == 1
        assert sdmg.Scenario.example().warnings == []
        inside = text.replace("capacity = 500.0", "capacity = 1000.0", 1)
        assert sdmg.Scenario.from_toml(inside).warnings == []
        d = s.to_dict()
        del d["generation"]
        assert sdmg.Scenario.from_dict(d).warnings == []
