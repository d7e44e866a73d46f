"""How long a one-hour run's time series takes to reach pandas beyond the simulation itself
(docs/performance.md, "From Python"). Prints the medians of N repetitions of

- the simulation alone: ``simulate(s, record_every=3600)``, the same call keeping two rows;
- ``simulate(s, record_every=R)``: the simulation with its columns built as Arrow arrays;
- ``.to_pandas()`` of that result.

pandas and pyarrow are imported before the timings (a notebook has them loaded). Each
repetition runs the two simulations (in turn first) and the conversion; the figures are
medians of wall-clock time and of the process's CPU time (less moved by other work on a
shared machine).

Usage: ``python3 crates/py/bench/one_hour.py [--record-every 1e-3] [--repeat 3]``
"""

import argparse
import statistics
import time

import pandas  # noqa: F401  (imported up front, as in a notebook: not part of the timings)
import pyarrow  # noqa: F401
import pyarrow.compute  # noqa: F401

import sdmg


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--record-every", type=float, default=1e-3)
    p.add_argument("--repeat", type=int, default=3)
    a = p.parse_args()
    s = sdmg.Scenario.example().with_duration(3600.0)
    wall: dict[str, list[float]] = {"alone": [], "sim": [], "pandas": []}
    cpu: dict[str, list[float]] = {"alone": [], "sim": [], "pandas": []}
    rows = 0
    for k in range(a.repeat):
        runs: dict[str, sdmg.SimulationResult] = {}
        for key in ("alone", "sim") if k % 2 == 0 else ("sim", "alone"):
            every = 3600.0 if key == "alone" else a.record_every
            w, c = time.perf_counter(), time.process_time()
            runs[key] = sdmg.simulate(s, record_every=every)
            wall[key].append(time.perf_counter() - w)
            cpu[key].append(time.process_time() - c)
        w, c = time.perf_counter(), time.process_time()
        df = runs["sim"].to_pandas()
        wall["pandas"].append(time.perf_counter() - w)
        cpu["pandas"].append(time.process_time() - c)
        rows = len(df)
        del df, runs
    m = statistics.median
    print(f"rows {rows}, columns of the time series recorded every {a.record_every} s")
    print(f"{'':24}{'wall':>9}{'cpu':>9}")
    for label, key in (
        ("simulation alone", "alone"),
        ("simulate() (Arrow)", "sim"),
        (".to_pandas()", "pandas"),
    ):
        print(f"{label:24}{m(wall[key]):8.3f}s{m(cpu[key]):8.3f}s")
    beyond = [m(t["sim"]) - m(t["alone"]) + m(t["pandas"]) for t in (wall, cpu)]
    print(f"{'beyond the simulation':24}{beyond[0]:8.3f}s{beyond[1]:8.3f}s")


if __name__ == "__main__":
    main()
