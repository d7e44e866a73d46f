"""The experiments from Python against the CLI's `sdmg experiment X --out DIR` of the same
scenario and sizes: every table equals its CSV, `.result` (and its text) result.json, and
shards merge into the bytes of a single run."""

from __future__ import annotations

import json
import pathlib
import threading
import time

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pacsv
import pytest

import sdmg

# Four DERs, two tertiary periods of 6 s: the security matrix in about a second.
SHORT = "crates/py/tests/small.toml"


def csv_view(t: pa.Table) -> pa.Table:
    """`t` as its CSV file can show it: an empty string is an empty cell, read as missing."""
    columns = []
    for c in t.columns:
        if pa.types.is_string(c.type):
            c = pc.if_else(pc.equal(c, ""), pa.scalar(None, pa.string()), c)
        columns.append(c)
    return pa.table(columns, names=t.column_names)


# What pyarrow infers from the CLI's CSV text for a column of each of our types ("null" when
# every cell is empty).
INFERRED = {
    pa.float64(): {pa.float64(), pa.null()},
    pa.uint64(): {pa.int64(), pa.null()},
    pa.bool_(): {pa.bool_(), pa.null()},
    pa.string(): {pa.string(), pa.null()},
}


def assert_table_is_csv(t: pa.Table, path: pathlib.Path) -> None:
    """`t` has the columns of the CSV file, types that fit its text, and its values."""
    inferred = pacsv.read_csv(path)
    assert t.column_names == inferred.column_names, path.name
    for field in t.schema:
        assert inferred.schema.field(field.name).type in INFERRED[field.type], (
            path.name,
            field,
            inferred.schema.field(field.name),
        )
    typed = pacsv.read_csv(
        path,
        convert_options=pacsv.ConvertOptions(
            column_types=t.schema, strings_can_be_null=True
        ),
    )
    assert typed.num_rows == t.num_rows > 0, path.name
    assert csv_view(t).equals(typed), path.name


def assert_is_cli_output(r: sdmg.ExperimentResult, out: pathlib.Path, names: list[str]) -> None:
    """`r` is the CLI's output directory `out`: result.json byte for byte, every table."""
    text = (out / "result.json").read_text()
    assert r.result_json == text
    assert r.result == json.loads(text)
    assert list(r.tables) == names
    for name in names:
        assert_table_is_csv(r.tables[name], out / f"{name}.csv")
        df = r.to_pandas(name)
        assert list(df.columns) == r.tables[name].column_names
        assert len(df) == r.tables[name].num_rows
    with pytest.raises(KeyError, match="has no table"):
        r.to_pandas("nonexistent")


def run_cli(cli, *args) -> None:
    code, _, err = cli("experiment", *map(str, args))
    assert code == 0, err


def assert_same(a: sdmg.ExperimentResult, b: sdmg.ExperimentResult) -> None:
    assert a.result_json == b.result_json
    assert list(a.tables) == list(b.tables)
    for name in a.tables:
        assert a.tables[name].equals(b.tables[name]), name


@pytest.fixture(scope="module")
def short(root: pathlib.Path) -> sdmg.Scenario:
    return sdmg.Scenario.from_toml(root / SHORT)


def test_realizations_are_the_cli_outputs(tmp_path, cli):
    run_cli(cli, "realizations", "--realizations", 300, "--seed", 7, "--out", tmp_path)
    r = sdmg.realizations(sdmg.Scenario.example(), 300, seed=7)
    assert isinstance(r, sdmg.RealizationsResult)
    assert r.result["realizations"] == 300 and r.result["seed"] == 7
    assert_is_cli_output(r, tmp_path, ["histogram", "cdf", "samples"])
    samples = r.to_pandas("samples")
    assert samples["realization"].tolist() == list(range(300))
    assert str(samples["realization"].dtype) == "uint64"
    assert str(samples["j_cq_dynamic"].dtype) == "float64"
    # the seed is the scenario's by default, and it matters
    assert sdmg.realizations(realizations=300).result["seed"] == sdmg.Scenario.example().seed
    assert sdmg.realizations(realizations=300).result_json != r.result_json


def test_topologies_are_the_cli_outputs(tmp_path, cli):
    run_cli(cli, "topologies", "--graphs", 3, "--realizations", 40, "--out", tmp_path)
    r = sdmg.topologies(graphs=3, realizations=40)
    assert isinstance(r, sdmg.TopologiesResult)
    assert [g["graph"] for g in r.result["per_graph"]] == [1, 2, 3]
    assert_is_cli_output(r, tmp_path, ["boxplots", "outliers", "layouts", "samples"])


def test_campaign_is_the_cli_outputs(tmp_path, cli, root, short):
    run_cli(cli, "campaign", "--scenario", root / SHORT, "--runs", 3, "--out", tmp_path)
    r = sdmg.campaign(short, runs=3)
    assert isinstance(r, sdmg.CampaignResult)
    assert r.result["runs"] == 3 and r.result["periods_per_run"] == 2
    assert r.result["scenario"] == "small"
    assert_is_cli_output(r, tmp_path, ["periods", "runs", "load_steps", "cdf", "agreement"])
    # missing values are nulls (a run without a trip), never zeros
    runs = r.tables["runs"]
    assert runs.column("trip_der").null_count == sum(
        1 for t in runs.column("trip_at").to_pylist() if t is None
    )


def test_campaign_flags(tmp_path, cli, root, short):
    run_cli(
        cli, "campaign", "--scenario", root / SHORT, "--runs", 2, "--duration", 6,
        "--no-trips", "--seed", 3, "--out", tmp_path,
    )
    r = sdmg.campaign(short, runs=2, duration=6.0, no_trips=True, seed=3)
    assert r.result["periods_per_run"] == 1 and r.result["trips"] is False
    assert r.result_json == (tmp_path / "result.json").read_text()
    assert r.tables["periods"].equals(
        pacsv.read_csv(
            tmp_path / "periods.csv",
            convert_options=pacsv.ConvertOptions(
                column_types=r.tables["periods"].schema, strings_can_be_null=True
            ),
        )
    )


@pytest.fixture(scope="module")
def security_run(short):
    return sdmg.security(short, 1)


def test_security_is_the_cli_outputs(tmp_path, cli, root, security_run):
    run_cli(cli, "security", "--scenario", root / SHORT, "--runs", 1, "--out", tmp_path)
    r = security_run
    assert isinstance(r, sdmg.SecurityResult)
    assert_is_cli_output(r, tmp_path, ["security", "runs", "aim"])
    cells = r.to_pandas("security")
    assert len(cells) == len(r.result["attacks"]) * len(r.result["defences"])


def test_attack_is_the_cli_outputs(tmp_path, cli):
    run_cli(cli, "attack", "--out", tmp_path)
    r = sdmg.attack()
    assert isinstance(r, sdmg.AttackResult)
    assert_is_cli_output(r, tmp_path, ["table"])
    assert list(r.runs) == ["static-no-jam", "static-jam", "dynamic-jam"]
    for name, run in r.runs.items():
        assert run.summary == json.loads((tmp_path / name / "summary.json").read_text())
        assert run.timeseries.equals(pacsv.read_csv(tmp_path / name / "timeseries.csv"))
    # 5 ms rows by default, as the CLI
    assert r.runs["static-jam"].timeseries.column("time").to_pylist()[:2] == [0.0, 0.005]


def test_attack_needs_a_jammer_and_a_static_set(tmp_path, cli):
    d = sdmg.Scenario.example().to_dict()
    d["event"] = [e for e in d["event"] if e["kind"] != "jam"]
    s = sdmg.Scenario.from_dict(d)
    path = tmp_path / "nojam.toml"
    path.write_text(s.to_toml())
    code, _, err = cli("experiment", "attack", "--scenario", path, "--out", tmp_path / "o")
    assert code == 2
    with pytest.raises(ValueError, match="needs a jammer") as info:
        sdmg.attack(sdmg.Scenario.from_toml(path))
    assert str(info.value) in err
    with pytest.raises(ValueError, match="at least one primary period"):
        sdmg.attack(record_every=1e-6)


def test_shards_are_the_cli_shard_files_and_merge_into_one_run(tmp_path, cli, root, short):
    run_cli(
        cli, "campaign", "--scenario", root / SHORT, "--runs", 3, "--shard", "2/2",
        "--out", tmp_path,
    )
    shards = [sdmg.campaign(short, runs=3, shard=(k, 2)) for k in (1, 2)]
    assert all(isinstance(s, str) for s in shards)
    # the CLI's shard file, byte for byte (the header carries the file's text)
    assert shards[1] == (tmp_path / "shard-2-of-2.json").read_text()
    assert json.loads(shards[0])["header"]["scenario"] == (root / SHORT).read_text()
    whole = sdmg.campaign(short, runs=3)
    merged = sdmg.merge(shards)
    assert isinstance(merged, sdmg.CampaignResult)
    assert_same(merged, whole)
    # a shard file of the CLI merges with one of Python, in any order
    assert_same(sdmg.merge([tmp_path / "shard-2-of-2.json", shards[0]]), whole)


@pytest.mark.parametrize("experiment", ["realizations", "topologies"])
def test_draw_shards_merge_into_one_run(experiment):
    run = getattr(sdmg, experiment)
    kwargs = {"realizations": 50} | ({"graphs": 2} if experiment == "topologies" else {})
    whole = run(**kwargs)
    shards = [run(**kwargs, shard=(k, 3)) for k in (3, 1, 2)]
    assert_same(sdmg.merge(shards), whole)


def test_security_shards_merge_into_one_run(short, security_run):
    shards = [sdmg.security(short, 1, shard=(k, 2)) for k in (1, 2)]
    assert_same(sdmg.merge(shards), security_run)


def test_merge_refuses_what_the_cli_refuses(tmp_path, cli):
    a = sdmg.realizations(realizations=20, shard=(1, 3))
    c = sdmg.realizations(realizations=20, shard=(3, 3))
    (tmp_path / "shard-1-of-3.json").write_text(a)
    (tmp_path / "shard-3-of-3.json").write_text(c)
    code, _, err = cli("experiment", "merge", tmp_path, "--out", tmp_path / "out")
    assert code == 2
    with pytest.raises(ValueError, match=r"covers indices 6\.\.13") as info:
        sdmg.merge([tmp_path])  # a directory, as the CLI takes it
    assert str(info.value) in err
    other = sdmg.realizations(realizations=20, seed=9, shard=(2, 3))
    with pytest.raises(ValueError, match="seed 9 rather than"):
        sdmg.merge([a, other, c])
    with pytest.raises(ValueError, match="no shard files"):
        sdmg.merge([])
    with pytest.raises(ValueError, match="not an sdmg experiment shard file"):
        sdmg.merge(['{"format": "csv"}'])


def test_a_bad_scenario_in_a_shard_is_a_scenario_error(tmp_path, cli):
    shard = json.loads(sdmg.realizations(realizations=10, shard=(1, 1)))
    shard["header"]["scenario"] = shard["header"]["scenario"].replace(
        "capacity = 3000.0", "capacity = -3000.0", 1
    )
    path = tmp_path / "shard-1-of-1.json"
    path.write_text(json.dumps(shard))
    code, _, err = cli("experiment", "merge", path, "--out", tmp_path / "out")
    assert code == 2
    with pytest.raises(sdmg.ScenarioError) as info:
        sdmg.merge([path])
    e = info.value
    assert e.key == "der.capacity" and e.kind == "invalid" and e.line is not None
    assert e.file == f"{path} (its scenario)"
    assert str(e) in err


def test_bad_arguments_have_the_cli_messages(tmp_path, cli):
    code, _, err = cli("experiment", "topologies", "--graphs", 0, "--out", tmp_path)
    assert code == 2 and "--graphs" in err
    with pytest.raises(ValueError, match="--graphs must be between 1 and"):
        sdmg.topologies(graphs=0)
    with pytest.raises(ValueError, match="--realizations must be between 1 and"):
        sdmg.realizations(realizations=0)
    with pytest.raises(ValueError, match="K = 3 is not one of the 2 slices"):
        sdmg.realizations(realizations=10, shard=(3, 2))
    with pytest.raises(ValueError, match="threads must be between 1 and 256"):
        sdmg.realizations(realizations=10, threads=0)
    # a scenario without [generation]
    d = sdmg.Scenario.example().to_dict()
    del d["generation"]
    path = tmp_path / "nogen.toml"
    path.write_text(sdmg.Scenario.from_dict(d).to_toml())
    code, _, err = cli("experiment", "realizations", "--scenario", path, "--out", tmp_path / "o")
    assert code == 2
    with pytest.raises(ValueError, match=r"no \[generation\] section") as info:
        sdmg.realizations(sdmg.Scenario.from_toml(path))
    assert str(info.value) in err
    code, _, err = cli(
        "experiment", "campaign", "--runs", 1, "--duration", 15, "--out", tmp_path / "c"
    )
    assert code == 2
    with pytest.raises(ValueError, match="--duration must be a positive whole number") as info:
        sdmg.campaign(runs=1, duration=15.0)
    assert str(info.value) in err


def test_the_thread_count_does_not_change_the_result(short):
    one = sdmg.realizations(realizations=400, threads=1)
    assert_same(sdmg.realizations(realizations=400, threads=2), one)
    assert_same(sdmg.realizations(realizations=400), one)
    assert_same(sdmg.campaign(short, runs=4, threads=1), sdmg.campaign(short, runs=4, threads=2))


def test_the_gil_is_released_during_an_experiment(short):
    """Another Python thread runs while the experiment computes in Rust."""
    ticks: list[float] = []
    span: list[float] = []
    stop = threading.Event()

    def experiment() -> None:
        span.append(time.perf_counter())
        sdmg.campaign(short, runs=6, threads=1)
        span.append(time.perf_counter())
        stop.set()

    def ticker() -> None:
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.005)

    t = threading.Thread(target=ticker)
    t.start()
    experiment()
    t.join()
    start, end = span
    during = [x for x in ticks if start + 0.05 < x < end - 0.05]
    # the call takes a few tenths of a second; with the GIL held, no tick would fall in it
    assert end - start > 0.2
    assert len(during) > 5, (len(during), end - start)
