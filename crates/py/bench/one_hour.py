"""How long a one-hour run's time series takes to reach pandas beyond the simulation itself
(docs/performance.md, "From Python"). Prints the medians of N repetitions of

- the simulation alone: ``Simulation(s, record_every=3600).run_until(3600)``, two rows kept;
- ``simulate(s, record_every=R)``: the simulation with its columns built as Arrow arrays;
- ``.to_pandas()`` of that result.

pandas and pyarrow are imported before the timings (a notebook has them loaded).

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
    alone, sim, pandas = [], [], []
    rows = 0
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        run = sdmg.Simulation(s, record_every=3600.0)
        run.run_until(3600.0)
        run.finish()
        t1 = time.perf_counter()
        r = sdmg.simulate(s, record_every=a.record_every)
        t2 = time.perf_counter()
        df = r.to_pandas()
        t3 = time.perf_counter()
        rows = len(df)
        alone.append(t1 - t0)
        sim.append(t2 - t1)
        pandas.append(t3 - t2)
        del df, r
    m = statistics.median
    print(f"rows {rows}, columns of the time series recorded every {a.record_every} s")
    print(f"simulation alone        {m(alone):8.3f} s")
    print(f"simulate() (Arrow)      {m(sim):8.3f} s")
    print(f".to_pandas()            {m(pandas):8.3f} s")
    print(f"beyond the simulation   {m(sim) - m(alone) + m(pandas):8.3f} s")


if __name__ == "__main__":
    main()
