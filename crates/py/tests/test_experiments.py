"""The experiments from Python against the CLI's `sdmg experiment X --out DIR` of the same
scenario and sizes: every table equals its CSV, `.result` (and its text) result.json, and
shards merge into the bytes of a single run."""

from __future__ import annotations

import json
import pathlib
import re
import threading

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest

import sdmg

# Four DERs, two tertiary periods of 6 s: the security matrix in about a second.
SHORT = "crates/py/tests/small.toml"


SETS = pa.list_(pa.int64())


def set_text(ids: list[int] | None) -> str | None:
    """A set of DER ids as the CSV files write it: `{1, 2, 4}`."""
    return None if ids is None else "{" + ", ".join(map(str, ids)) + "}"


def csv_view(t: pa.Table) -> pa.Table:
    """`t` as its CSV file can show it: a set of DER ids as its text, and an empty string
    as an empty cell, read as missing."""
    columns = []
    for c in t.columns:
        if c.type == SETS:
            c = pa.array([set_text(x) for x in c.to_pylist()], pa.string())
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
    SETS: {pa.string(), pa.null()},
}


def read_typed(path: pathlib.Path, t: pa.Table) -> pa.Table:
    """The CSV file read with the types of `t`, a set column as its text."""
    schema = pa.schema(
        [pa.field(f.name, pa.string()) if f.type == SETS else f for f in t.schema]
    )
    return pacsv.read_csv(
        path,
        convert_options=pacsv.ConvertOptions(column_types=schema, strings_can_be_null=True),
    )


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
    typed = read_typed(path, t)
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
    periods = r.tables["periods"]
    assert csv_view(periods).equals(read_typed(tmp_path / "periods.csv", periods))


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


def test_attack_is_the_cli_outputs(tmp_path, cli, der_keyed):
    run_cli(cli, "attack", "--out", tmp_path)
    r = sdmg.attack()
    assert isinstance(r, sdmg.AttackResult)
    assert_is_cli_output(r, tmp_path, ["table"])
    assert list(r.runs) == ["static-no-jam", "static-jam", "dynamic-jam"]
    for name, run in r.runs.items():
        assert run.summary == der_keyed(json.loads((tmp_path / name / "summary.json").read_text()))
        series = run.timeseries
        modes = [c for c in series.column_names if c.startswith("mode_")]
        assert modes
        for m in modes:
            assert series.schema.field(m).type == pa.dictionary(pa.int8(), pa.string())
        as_csv = series.cast(
            pa.schema([pa.field(f.name, pa.string()) if f.name in modes else f
                       for f in series.schema])
        )
        assert as_csv.equals(pacsv.read_csv(tmp_path / name / "timeseries.csv"))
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
    # the CLI's message, naming shard=(k, n) for --shard K/N
    assert "run the missing shard=(k, n) slice(s)" in str(info.value)
    assert err == f"sdmg: error: {info.value}\n".replace("shard=(k, n)", "--shard K/N")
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


def test_bad_arguments_have_the_cli_messages_with_the_keywords(tmp_path, cli):
    """The CLI's messages, but each names the keyword where the CLI names its flag."""
    code, _, err = cli("experiment", "topologies", "--graphs", 0, "--out", tmp_path)
    assert code == 2 and "--graphs" in err
    with pytest.raises(ValueError, match="^graphs must be between 1 and"):
        sdmg.topologies(graphs=0)
    with pytest.raises(ValueError, match="^realizations must be between 1 and"):
        sdmg.realizations(realizations=0)
    for call in (lambda: sdmg.campaign(runs=0), lambda: sdmg.security(runs=0)):
        with pytest.raises(ValueError, match="^runs must be between 1 and 4294967296, got 0$"):
            call()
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
    with pytest.raises(ValueError, match="^duration must be a positive whole number") as info:
        sdmg.campaign(runs=1, duration=15.0)
    assert err == f"sdmg: error: --{info.value}\n"
    # the scenario's own duration: the message says how to override it from Python
    d = sdmg.Scenario.example().to_dict()
    d["run"]["duration"] = 15.0
    with pytest.raises(ValueError, match=r"\(pass duration= to override it\)") as info:
        sdmg.campaign(sdmg.Scenario.from_dict(d), runs=1)
    assert "--" not in str(info.value)
    # and merge's
    a = sdmg.realizations(realizations=20, shard=(1, 2))
    b = sdmg.realizations(realizations=30, shard=(2, 2))
    with pytest.raises(ValueError) as info:
        sdmg.merge([a, b])
    assert "--" not in str(info.value) and "realizations" in str(info.value)


def test_the_thread_count_does_not_change_the_result(short):
    one = sdmg.realizations(realizations=400, threads=1)
    assert_same(sdmg.realizations(realizations=400, threads=2), one)
    assert_same(sdmg.realizations(realizations=400), one)
    assert_same(sdmg.campaign(short, runs=4, threads=1), sdmg.campaign(short, runs=4, threads=2))


def test_the_gil_is_released_during_an_experiment(short):
    """Python runs on other threads while an experiment computes in Rust, shown by a
    handshake, not by timing: the experiment's worker calls `progress` from its own thread,
    which takes the GIL, so it can only run because the calling thread released it; and the
    worker then waits for the main thread, which can only signal it by running Python while
    the experiment's call has not returned (the record, and so the call, cannot finish
    before the callback does). (Were the GIL held, the worker could never take it: the test
    would hang rather than fail.)"""
    signal = threading.Event()  # the callback is running, or the call ended
    inside = threading.Event()  # set by the callback: the worker is in Python
    resume = threading.Event()  # set by the main thread: lets the worker go on
    callers: list[int] = []
    out: list[sdmg.CampaignResult] = []
    errors: list[BaseException] = []

    def progress(done: int, total: int) -> None:
        callers.append(threading.get_ident())
        if done == 1:
            inside.set()
            signal.set()
            resume.wait()

    def experiment() -> None:
        try:
            out.append(sdmg.campaign(short, runs=3, threads=1, progress=progress))
        except BaseException as e:  # noqa: BLE001 - reported by the main thread
            errors.append(e)
        finally:
            signal.set()

    t = threading.Thread(target=experiment)
    t.start()
    signal.wait()
    try:
        assert not errors, errors
        assert inside.is_set()
        # The main thread runs Python here while the experiment thread is inside its call.
        assert t.is_alive() and not out
        assert callers and callers[0] not in (t.ident, threading.get_ident())
    finally:
        resume.set()
        t.join()
    assert not errors, errors
    assert len(out) == 1 and out[0].result["runs"] == 3


def test_progress_is_called_up_to_the_total(short):
    calls: list[tuple[int, int]] = []
    whole = sdmg.campaign(short, runs=5, threads=2, progress=lambda d, n: calls.append((d, n)))
    assert calls[-1] == (5, 5)
    assert all(n == 5 for _, n in calls)
    done = [d for d, _ in calls]
    assert done == sorted(set(done)) and 1 <= len(done) <= 5
    # the result does not depend on it
    assert whole.result_json == sdmg.campaign(short, runs=5).result_json
    # a shard counts its own records
    calls.clear()
    sdmg.realizations(realizations=10, shard=(2, 3), progress=lambda d, n: calls.append((d, n)))
    assert calls[-1] == (3, 3)
    # at most about a thousand calls, however many records
    calls.clear()
    sdmg.realizations(realizations=20000, threads=1, progress=lambda d, n: calls.append((d, n)))
    assert calls[-1] == (20000, 20000) and len(calls) <= 1001
    assert [d for d, _ in calls] == list(range(20, 20001, 20))


def test_an_exception_in_progress_is_raised(short):
    calls: list[int] = []

    def progress(done: int, total: int) -> None:
        calls.append(done)
        raise KeyError("stop here")

    with pytest.raises(KeyError, match="stop here"):
        sdmg.security(short, 1, threads=1, progress=progress)
    assert len(calls) == 1  # not called again after it raised
    with pytest.raises(TypeError, match="progress must be a callable"):
        sdmg.realizations(realizations=10, progress=3)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="security\\(\\) got an unexpected keyword argument 'seeds'"):
        sdmg.security(short, 1, seeds=3)  # type: ignore[call-overload]


# A set of DER ids as the CSV files write it.
SET_TEXT = re.compile(r"^\{(\d+(, \d+)*)?\}$")


def all_tables(short: sdmg.Scenario, security_run: sdmg.SecurityResult):
    """(experiment, name, table) of every experiment's tables, at small sizes."""
    results = [
        sdmg.realizations(realizations=30),
        sdmg.topologies(graphs=2, realizations=10),
        sdmg.campaign(short, runs=2),
        security_run,
        sdmg.attack(),
    ]
    return [(r.experiment, name, t) for r in results for name, t in r.tables.items()]


def test_sets_of_der_ids_are_lists(short, security_run):
    """Every column of DER-id sets is a list<int64> column; no string column is left whose
    values are all sets written as text (so none was missed)."""
    tables = all_tables(short, security_run)
    lists = {
        (e, name, f.name) for e, name, t in tables for f in t.schema if f.type == SETS
    }
    assert lists == {
        ("realizations", "histogram", "set"),
        ("realizations", "samples", "vsc"),
        ("topologies", "boxplots", "static_set"),
        ("topologies", "samples", "vsc"),
        ("campaign", "periods", "missing"),
        ("campaign", "periods", "dynamic_vsc"),
        ("campaign", "periods", "static_vsc"),
        ("security", "runs", "final_v"),
        ("security", "runs", "flagged"),
        ("attack", "table", "dynamic_vsc"),
    }
    for e, name, t in tables:
        for f in t.schema:
            if pa.types.is_string(f.type):
                values = [v for v in t.column(f.name).to_pylist() if v is not None]
                assert not (values and all(SET_TEXT.match(v) for v in values)), (e, name, f)
    histogram = sdmg.realizations(realizations=200).tables["histogram"]
    for ids in histogram.column("set").to_pylist():
        assert ids == sorted(set(ids)) and ids and set(ids) <= set(range(1, 10))
    attack = sdmg.attack()
    vsc = attack.tables["table"].column("dynamic_vsc").to_pylist()
    assert vsc == [p["dynamic"]["vsc"] for p in attack.result["periods"]]
    assert attack.to_pandas("table")["dynamic_vsc"].map(list).tolist() == vsc


#: The Arrow type of each column type of the tables' schema.
ARROW = {"f64": pa.float64(), "u64": pa.uint64(), "bool": pa.bool_(), "str": pa.string(),
         "ids": SETS}


def schema_fields(schema: dict, periods: int) -> list[pa.Field]:
    """The fields the Rust schema of a table declares for runs of `periods` periods,
    expanded here as tables.toml says (apart from the Rust expansion): a run of columns
    with `{policy}` once for `dynamic` and once for `static`, one with `{period}` once per
    period; each field with its unit as `sdmg.unit` metadata."""
    def placeholder(column: dict) -> str | None:
        return next((p for p in ("{policy}", "{period}") if p in column["name"]), None)

    values = {None: [None], "{policy}": ["dynamic", "static"],
              "{period}": [str(k) for k in range(1, periods + 1)]}
    fields, columns = [], schema["columns"]
    while columns:
        p = placeholder(columns[0])
        n = next((k for k, c in enumerate(columns) if placeholder(c) != p), len(columns))
        for v in values[p]:
            for c in columns[:n]:
                unit = {"sdmg.unit": c["unit"]} if c["unit"] else None
                name = c["name"] if p is None else c["name"].replace(p, v)
                fields.append(pa.field(name, ARROW[c["type"]], metadata=unit))
        columns = columns[n:]
    return fields


def disagreements(t: pa.Table, schema: dict, periods: int) -> list[str]:
    """Where the fields of `t` are not those of its schema (names, order, types, units)."""
    expected = schema_fields(schema, periods)
    if t.column_names != [f.name for f in expected]:
        return [f"columns {t.column_names}, schema {[f.name for f in expected]}"]
    return [
        f"{f.name}: {f.type} {f.metadata}, schema {e.type} {e.metadata}"
        for f, e in zip(t.schema, expected)
        if f.type != e.type or f.metadata != e.metadata
    ]


def test_tables_are_their_rust_schemas(short, security_run):
    """Every table of every experiment has the columns of its schema in tables.toml (as
    `_sdmg.table_schemas_json` gives it), in order, of its types, each field with its unit;
    and the tables are the schema's, in its order. A schema that says otherwise fails."""
    results = [
        sdmg.realizations(realizations=30),
        sdmg.topologies(graphs=2, realizations=10),
        sdmg.attack(),
        sdmg.campaign(short, runs=2),
        security_run,
    ]
    assert [r.experiment for r in results] == [
        "realizations", "topologies", "attack", "campaign", "security"
    ]
    for r in results:
        schemas = json.loads(sdmg._sdmg.table_schemas_json(r.experiment))
        assert list(r.tables) == [s["name"] for s in schemas], r.experiment
        periods = r.result.get("periods_per_run", 0)
        assert isinstance(periods, int)
        for s in schemas:
            assert disagreements(r.tables[s["name"]], s, periods) == [], (r.experiment, s)
    # the comparison is not vacuous: a column's type, a unit or a name changed is caught
    periods = json.loads(sdmg._sdmg.table_schemas_json("campaign"))[0]
    table = results[3].tables["periods"]
    for column, key, value in [(0, "type", "f64"), (5, "unit", "kW"), (6, "name", "vsc")]:
        changed = json.loads(json.dumps(periods))
        changed["columns"][column][key] = value
        assert disagreements(table, changed, 2) != [], (column, key)
    with pytest.raises(ValueError, match="no experiment"):
        sdmg._sdmg.table_schemas_json("simulate")


def test_tables_carry_units_in_their_field_metadata(short):
    """Each field of a table Python returns has its SI unit as the field metadata
    `sdmg.unit`, from the Rust schema; a column without a unit has none. The time series
    carry the units of their quantities."""
    c = sdmg.campaign(short, runs=2)
    periods = c.tables["periods"].schema
    assert periods.field("headroom").metadata == {b"sdmg.unit": b"W"}
    assert periods.field("static_v_min").metadata == {b"sdmg.unit": b"V"}
    assert periods.field("dynamic_j_sc").metadata == {b"sdmg.unit": b"A"}
    assert periods.field("run").metadata is None
    assert c.tables["load_steps"].schema.field("at").metadata == {b"sdmg.unit": b"s"}
    assert c.tables["cdf"].schema.field("x").metadata == {b"sdmg.unit": b"A"}
    r = sdmg.realizations(realizations=30)
    assert r.tables["cdf"].schema.field("x").metadata is None  # J^cq, a probability
    layouts = sdmg.topologies(graphs=2, realizations=10).tables["layouts"].schema
    assert layouts.field("x").metadata == {b"sdmg.unit": b"m"}
    simulated = sdmg.simulate(sdmg.Scenario.example().with_duration(0.01)).timeseries.schema
    attacked = sdmg.attack().runs["static-jam"].timeseries.schema
    for schema in (simulated, attacked):
        units = {f.name: (f.metadata or {}).get(b"sdmg.unit") for f in schema}
        assert units["time"] == b"s" and units["v_bus"] == b"V" and units["i_1"] == b"A"
        assert units["mode_1"] is None
        assert {u for n, u in units.items() if n.startswith("i_")} == {b"A"}


def test_tables_have_the_metadata_of_the_cli_parquet(tmp_path, cli, root, short):
    """Each table's schema metadata is that of the CLI's `--format parquet` file of the same
    experiment (the sdmg version, the seed, the scenario's SHA-256)."""
    run_cli(cli, "realizations", "--realizations", 40, "--seed", 5, "--format", "parquet",
            "--out", tmp_path / "r")
    run_cli(cli, "campaign", "--scenario", root / SHORT, "--runs", 2, "--format", "parquet",
            "--out", tmp_path / "c")
    for r, out in [(sdmg.realizations(realizations=40, seed=5), tmp_path / "r"),
                   (sdmg.campaign(short, runs=2), tmp_path / "c"),
                   (sdmg.merge([sdmg.campaign(short, runs=2, shard=(k, 2)) for k in (1, 2)]),
                    tmp_path / "c")]:
        for name, t in r.tables.items():
            parquet = pq.read_table(out / f"{name}.parquet")
            meta = {k: v for k, v in parquet.schema.metadata.items() if k.startswith(b"sdmg.")}
            assert set(meta) == {b"sdmg.version", b"sdmg.seed", b"sdmg.scenario_sha256"}
            assert t.schema.metadata == meta, name
            assert csv_view(t).equals(csv_view(parquet)), name
