"""simulate and the stepping API against the CLI's `sdmg simulate` of the same scenario."""

from __future__ import annotations

import json
import pathlib
import pickle

import pandas as pd
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest

import sdmg

DURATION = 22.0

MODE_TYPE = pa.dictionary(pa.int8(), pa.string())


def decoded(t: pa.Table) -> pa.Table:
    """`t` with its dictionary-encoded mode columns as plain strings: what a CSV file of it
    reads back as."""
    return t.cast(
        pa.schema(
            [
                pa.field(f.name, pa.string()) if pa.types.is_dictionary(f.type) else f
                for f in t.schema
            ]
        )
    )


def short(root: pathlib.Path | None = None, name: str | None = None) -> sdmg.Scenario:
    """The case study (its load step at 10 s, its jammer from 5 s, a second tertiary period
    from 20 s) or an example, cut to DURATION s."""
    if name is None:
        d = sdmg.Scenario.example().to_dict()
    else:
        assert root is not None
        d = sdmg.Scenario.from_toml(root / "examples" / name).to_dict()
    d["run"]["duration"] = DURATION
    return sdmg.Scenario.from_dict(d)


def cli_run(cli, tmp_path: pathlib.Path, s: sdmg.Scenario, *flags: str):
    path = tmp_path / "scenario.toml"
    path.write_text(s.to_toml())
    out = tmp_path / "out"
    code, _, err = cli("simulate", path, "--out", out, *flags)
    assert code == 0, err
    csv = pacsv.read_csv(out / "timeseries.csv")
    summary = json.loads((out / "summary.json").read_text())
    return csv, summary


@pytest.mark.parametrize("name", [None, "fourteen-ders.toml"])
def test_timeseries_and_summary_are_the_cli_outputs(name, root, tmp_path, cli, der_keyed):
    s = short(root, name)
    csv, summary = cli_run(cli, tmp_path, s)
    r = sdmg.simulate(s)
    t = r.timeseries
    assert isinstance(t, pa.Table)
    assert t.column_names == csv.column_names
    modes = [c for c in t.column_names if c.startswith("mode_")]
    assert modes and all(t.schema.field(m).type == MODE_TYPE for m in modes)
    assert decoded(t).schema == csv.schema
    assert t.num_rows == csv.num_rows == round(DURATION / 1e-3) + 1
    assert decoded(t).equals(csv)
    assert r.summary == der_keyed(summary)
    assert r.final == der_keyed(summary)["final"] and r.periods == der_keyed(summary)["periods"]
    df = r.to_pandas()
    assert list(df.columns) == csv.column_names
    assert all(isinstance(df[m].dtype, pd.CategoricalDtype) for m in modes)
    expected = csv.to_pandas()
    assert df.astype({m: expected[m].dtype for m in modes}).equals(expected)
    used = set(t.column("mode_1").to_pylist())
    assert used <= set(sdmg.MODE_NAMES) and used


def test_record_every(root, tmp_path, cli):
    s = short()
    csv, _ = cli_run(cli, tmp_path, s, "--record-every", "0.0137")
    t = sdmg.simulate(s, record_every=0.0137).timeseries
    assert decoded(t).equals(csv)
    assert t.num_rows == round(DURATION / 0.0137) + 1
    for bad in (1e-5, float("nan")):
        with pytest.raises(ValueError, match="at least one primary period"):
            sdmg.simulate(s, record_every=bad)


def test_the_table_shares_the_buffers():
    """One buffer per column, no copy at all: the array's data buffer is the memory the run
    recorded into, exported read-only by the native side."""
    r = sdmg.simulate(short().with_duration(0.1))
    col = r.timeseries.column("v_bus").chunk(0)
    assert col.buffers()[0] is None  # no validity bitmap
    assert col.buffers()[1].size == 8 * len(col)
    assert r.timeseries.column("time").to_pylist()[:3] == [0.0, 0.001, 0.002]
    names, _, floats, modes, rows, _ = r._columns
    native = floats[names.index("v_bus")]
    assert isinstance(native, sdmg._sdmg.Buffer) and len(native) == 8 * rows
    # the same memory, not a copy of it
    assert col.buffers()[1].address == pa.py_buffer(native).address
    # a mode column's indices are the run's codes, one byte per row, not a copy either
    mode = r.timeseries.column("mode_1").chunk(0)
    codes = modes[[n for n in names if n.startswith("mode_")].index("mode_1")]
    assert len(codes) == rows
    assert mode.indices.buffers()[1].address == pa.py_buffer(codes).address
    view = memoryview(native)
    assert view.readonly and view.nbytes == len(native)
    with pytest.raises(TypeError, match="read-only"):
        view[0] = 0


def test_a_result_pickles_with_its_time_series():
    """A result crosses processes (Dask, multiprocessing): its columns pickle as bytes."""
    r = sdmg.simulate(short().with_duration(0.5))
    back = pickle.loads(pickle.dumps(r))
    assert back.timeseries.equals(r.timeseries)
    assert back.summary == r.summary


def test_stepping_reaches_the_state_of_one_simulate_call():
    s = short()
    whole = sdmg.simulate(s)
    sim = sdmg.Simulation(s)
    assert sim.time == 0.0 and sim.steps == (0, round(DURATION / s.primary_period))
    for t in (0.25, 0.7, 0.7, 1.31):
        sim.run_until(t)
        assert sim.time == pytest.approx(t, abs=1e-9)
        # the state there is the final state of a run that ends there
        assert sim.state() == sdmg.simulate(s.with_duration(t)).final
    state = sim.state()
    assert set(state) == {"time", "bus_voltage", "der_current", "der_mode"}
    assert set(state["der_mode"].values()) <= {"vsc", "csc", "off"}
    assert list(state["bus_voltage"]) == s.bus_ids
    assert len(sim.periods()) == 1
    stepped = sim.finish()
    assert stepped.summary == whole.summary
    assert stepped.timeseries.equals(whole.timeseries)
    with pytest.raises(RuntimeError, match="finished"):
        sim.state()


def test_an_applied_event_is_one_of_the_scenario():
    base = short()
    events = [
        {"at": 0.3, "kind": "load", "load": "pcc", "power": 9000.0},
        {"kind": "trip", "der": 3},  # at the time reached, 0.8 s
        'at = 1.2\nkind = "jam"\ncenter = [0.0, 150.0]\nradius = 40.0\nuntil = 1.7\n',
        {"at": 1.5, "kind": "insider", "der": 5, "v_bias": 20.0},
    ]
    sim = sdmg.Simulation(base)
    sim.run_until(0.1)
    sim.apply(events[0])
    sim.run_until(0.8)
    sim.apply(events[1])
    sim.apply(events[2])
    sim.apply(events[3])
    stepped = sim.finish()
    d = base.to_dict()
    d["event"] += [
        events[0],
        {"at": 0.8, "kind": "trip", "der": 3},
        {"at": 1.2, "kind": "jam", "center": [0.0, 150.0], "radius": 40.0, "until": 1.7},
        events[3],
    ]
    whole = sdmg.simulate(sdmg.Scenario.from_dict(d))
    assert stepped.summary == whole.summary
    assert stepped.timeseries.equals(whole.timeseries)
    assert whole.final["der_mode"][3] == "off"
    # and it changed the run
    assert not stepped.timeseries.equals(sdmg.simulate(base).timeseries)


def test_bad_events():
    sim = sdmg.Simulation(short())
    sim.run_until(0.5)
    with pytest.raises(sdmg.ScenarioError) as info:
        sim.apply({"kind": "trip", "der": 42})
    e = info.value
    assert (e.file, e.key, e.kind) == ("<event>", "event.der", "invalid")
    assert "unknown" in e.message and e.line is not None
    with pytest.raises(sdmg.ScenarioError) as info:
        sim.apply('at = 1.0\nkind = "jam"\ncenter = [0.0, 0.0]\nradius = -3.0\n')
    e = info.value
    assert (e.line, e.column, e.key) == (4, 10, "event.radius")
    assert str(e).startswith("<event>:4:10: event.radius: ")
    with pytest.raises(sdmg.ScenarioError) as info:
        sim.apply('kind = "jam"\ncenter = [0.0, 0.0]\nradius = ')
    assert info.value.kind == "syntax" and info.value.line == 3
    with pytest.raises(ValueError, match="before the time reached"):
        sim.apply({"at": 0.1, "kind": "trip", "der": 1})
    with pytest.raises(ValueError, match="interference"):
        sim.apply({"kind": "interference", "bus": "bus", "power": 300.0, "pattern": "noise"})
    # a trip of a DER that is already offline
    sim.apply({"kind": "trip", "der": 1})
    with pytest.raises(sdmg.ScenarioError, match="offline"):
        sim.apply({"at": 0.9, "kind": "trip", "der": 1})


BLOW_UP = """
[[der]]
id = 1
position = [0, 0]
capacity = 1e300
[[load]]
power = 10000
[control]
kp_primary = 1e6
[run]
duration = 1.0
[selection]
policy = "static"
static = [1]
"""


def test_a_blow_up_raises_with_the_partial_result(tmp_path, cli, der_keyed):
    s = sdmg.Scenario.from_toml(BLOW_UP)
    with pytest.raises(sdmg.SimulationError) as info:
        sdmg.simulate(s)
    e = info.value
    assert "numerical blow-up" in str(e)
    assert e.summary["error"] == str(e)
    rows = e.result.timeseries
    assert 0 < rows.num_rows < 1001
    # the CLI's partial outputs are the same
    path = tmp_path / "blow.toml"
    path.write_text(BLOW_UP)
    code, _, err = cli("simulate", path, "--out", tmp_path / "out")
    assert code == 1 and str(e) in err
    assert decoded(rows).equals(pacsv.read_csv(tmp_path / "out" / "timeseries.partial.csv"))
    partial = json.loads((tmp_path / "out" / "summary.partial.json").read_text())
    assert e.summary == der_keyed(partial)
    # and stepping stops there too
    sim = sdmg.Simulation(s)
    with pytest.raises(sdmg.SimulationError, match="numerical blow-up"):
        sim.run_until(1.0)
    with pytest.raises(sdmg.SimulationError) as info:
        sim.finish()
    assert info.value.result.timeseries.equals(rows)


def test_mode_names_are_laid_out_natively():
    """The mode columns' strings: a name per code, from a native column or its bytes; a code
    that names no mode is refused."""
    offsets, data, large = sdmg._sdmg.mode_strings_raw(bytes([2, 0, 1, 2]))
    assert not large
    a = pa.Array.from_buffers(
        pa.string(), 4, [None, pa.py_buffer(offsets), pa.py_buffer(data)]
    )
    a.validate(full=True)
    assert a.to_pylist() == ["vsc", "off", "csc", "vsc"]
    with pytest.raises(ValueError, match="mode code 3 is not one of 0..3"):
        sdmg._sdmg.mode_strings_raw(bytes([0, 3]))


def test_der_ids_are_int_keys_as_in_the_scenario():
    """state(), periods() and the summary key DERs by the ints of Scenario.der_ids (JSON
    writes them as strings); buses stay keyed by their string ids."""
    s = short()
    sim = sdmg.Simulation(s)
    sim.run_until(0.4)
    state = sim.state()
    for key in ("der_current", "der_mode"):
        assert list(state[key]) == s.der_ids, key
    assert list(state["bus_voltage"]) == s.bus_ids
    (period,) = sim.periods()
    assert list(period["capacity"]) == s.der_ids
    r = sim.finish()
    assert list(r.final["der_current"]) == list(r.final["der_mode"]) == s.der_ids
    assert state["der_mode"][s.der_ids[0]] in sdmg.MODE_NAMES
    for p in r.periods:
        assert list(p["capacity"]) == s.der_ids
    # the dynamic policy's views of the first period: by DER, each with its roster by DER
    views = r.periods[0]["views"]
    assert views and set(views) <= set(s.der_ids)
    for view in views.values():
        assert view["roster"] and set(view["roster"]) <= set(s.der_ids)


def test_a_simulation_has_a_repr_in_every_state():
    sim = sdmg.Simulation(short().with_duration(0.5))
    assert repr(sim) == "Simulation('case-study', t=0.0 s, step 0/5000)"
    sim.run_until(0.25)
    assert repr(sim) == "Simulation('case-study', t=0.25 s, step 2500/5000)"
    sim.finish()
    assert repr(sim) == "Simulation('case-study', finished)"
    assert sim.finished and not sdmg.Simulation(short()).finished
    # a run that stopped early, then finished
    blow = sdmg.Simulation(sdmg.Scenario.from_toml(BLOW_UP))
    with pytest.raises(sdmg.SimulationError):
        blow.run_until(1.0)
    text = repr(blow)
    assert text.startswith("Simulation('unnamed', t=") and "stopped: " in text
    assert "numerical blow-up" in text
    with pytest.raises(sdmg.SimulationError):
        blow.finish()
    assert repr(blow) == "Simulation('unnamed', finished)"


def test_the_time_series_has_the_metadata_of_the_cli_parquet(tmp_path, cli):
    """The schema's metadata is that of `sdmg simulate --format parquet` of the same file,
    and the modes are categoricals in pandas."""
    path = tmp_path / "scenario.toml"
    path.write_text(short().to_toml())
    code, _, err = cli("simulate", path, "--out", tmp_path / "out", "--format", "parquet",
                       "--record-every", "0.01")
    assert code == 0, err
    parquet = pq.read_table(tmp_path / "out" / "timeseries.parquet")
    t = sdmg.simulate(sdmg.Scenario.from_toml(path), record_every=0.01).timeseries
    meta = {k: v for k, v in parquet.schema.metadata.items() if k.startswith(b"sdmg.")}
    assert set(meta) == {b"sdmg.version", b"sdmg.seed", b"sdmg.scenario_sha256",
                         b"sdmg.record_every"}
    assert t.schema.metadata == meta
    assert decoded(t).equals(parquet)
    # the stepped run's table too
    sim = sdmg.Simulation(path, record_every=0.01)
    assert sim.finish().timeseries.schema.metadata == meta
    df = t.to_pandas()
    assert isinstance(df["mode_1"].dtype, pd.CategoricalDtype)
    assert list(df["mode_1"].cat.categories) == list(sdmg.MODE_NAMES)
    # a pickled result keeps it
    r = pickle.loads(pickle.dumps(sdmg.simulate(path, record_every=0.01)))
    assert r.timeseries.schema.metadata == meta
