"""A campaign's shards as Dask `distributed` tasks on a LocalCluster (in this process: no
network), merged: the bytes and tables of a single run, and of the CLI's."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys

import pyarrow.parquet as pq
from distributed import Client, LocalCluster

import sdmg

SMALL = "crates/py/tests/small.toml"


def test_campaign_shards_as_dask_tasks_merge_into_one_run(root, tmp_path, cli):
    s = sdmg.Scenario.from_toml(root / SMALL)
    # what a worker in another process would get
    assert pickle.loads(pickle.dumps(s)) == s
    assert pickle.loads(pickle.dumps(s)).text == s.text
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster, Client(cluster) as client:
        shards = [
            client.submit(sdmg.campaign, s, runs=8, shard=(k, 4), pure=False)
            for k in range(1, 5)
        ]
        merged = client.submit(sdmg.merge, shards).result()
        texts = client.gather(shards)
    assert [json.loads(t)["shard"]["k"] for t in texts] == [1, 2, 3, 4]
    whole = sdmg.campaign(s, runs=8)
    assert isinstance(merged, sdmg.CampaignResult)
    assert merged.result_json == whole.result_json
    for name, table in whole.tables.items():
        assert merged.tables[name].equals(table), name
    code, _, err = cli("experiment", "campaign", "--scenario", root / SMALL, "--runs", 8,
                       "--out", tmp_path / "cli")
    assert code == 0, err
    assert merged.result_json == (tmp_path / "cli" / "result.json").read_text()


def test_the_example_script(root, tmp_path):
    out = tmp_path / "out"
    p = subprocess.run(
        [sys.executable, root / "examples" / "dask_campaign.py", root / SMALL,
         "--runs", "4", "--shards", "3", "--workers", "2", "--out", out],
        capture_output=True, text=True, cwd=tmp_path,
    )
    assert p.returncode == 0, p.stderr
    whole = sdmg.campaign(sdmg.Scenario.from_toml(root / SMALL), runs=4)
    assert (out / "result.json").read_text() == whole.result_json
    for name, table in whole.tables.items():
        assert pq.read_table(out / f"{name}.parquet").equals(table), name
    assert "4 runs in 3 shards" in p.stdout
