#!/usr/bin/env python3
"""A fault campaign spread over a Dask cluster: each shard of `sdmg experiment campaign` is one
`distributed` task, the shards are merged into the result of a single run (the same
result.json, byte for byte), written to OUT as result.json and one Parquet file per table.

    python examples/dask_campaign.py examples/fourteen-ders.toml --runs 200 --shards 16 --out c
    python examples/dask_campaign.py --runs 40 --scheduler tcp://head:8786 --out c

Without --scheduler it starts a LocalCluster on this machine (threads: sdmg releases the GIL,
so the shards run in parallel). A scheduler's workers need the sdmg package installed.
"""

from __future__ import annotations

import argparse
import pathlib
import time

import pyarrow.parquet as pq
from distributed import Client, LocalCluster

import sdmg


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", nargs="?", type=pathlib.Path,
                   help="scenario file (TOML) [default: the case study]")
    p.add_argument("--runs", type=int, default=40, help="N, the campaign's runs [40]")
    p.add_argument("--shards", type=int, default=8, help="tasks to split the runs into [8]")
    p.add_argument("--duration", type=float, default=None,
                   help="simulated time of every run [s] [default: the scenario's]")
    p.add_argument("--seed", type=int, default=None, help="seed [default: the scenario's]")
    p.add_argument("--workers", type=int, default=None,
                   help="workers of the LocalCluster [default: one per core]")
    p.add_argument("--scheduler", default=None,
                   help="address of a running Dask scheduler instead of a LocalCluster")
    p.add_argument("--out", type=pathlib.Path, required=True, help="output directory")
    args = p.parse_args()

    scenario = sdmg.Scenario.from_toml(args.scenario) if args.scenario else sdmg.Scenario.example()
    start = time.perf_counter()
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1,
                               processes=False, dashboard_address=None)
        client = Client(cluster)
    with client:
        # One task per shard; each returns the text of its shard file (a few hundred kB).
        shards = [
            client.submit(sdmg.campaign, scenario, runs=args.runs, duration=args.duration,
                          seed=args.seed, shard=(k, args.shards), pure=False)
            for k in range(1, args.shards + 1)
        ]
        result = sdmg.merge(client.gather(shards))
        assert isinstance(result, sdmg.CampaignResult)  # merge gives whichever sweep's
    elapsed = time.perf_counter() - start

    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "result.json").write_text(result.result_json)
    for name, table in result.tables.items():
        pq.write_table(table, args.out / f"{name}.parquet")
    r = result.result
    agreed = r["agreement"]["periods"]
    print(f"campaign on {r['scenario']!r}: {r['runs']} runs in {args.shards} shards, "
          f"{elapsed:.1f} s; DVSSS agreed in {agreed['count']}/{agreed['of']} periods")
    print(f"wrote {args.out}: result.json, {', '.join(n + '.parquet' for n in result.tables)}")


if __name__ == "__main__":
    main()
