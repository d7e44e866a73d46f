"""Shared fixtures: the repository, the CLI binary the package is compared with."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path
from typing import Any

import pytest

from binaries import ROOT, find_sdmg

BUILD = "cargo build --release -p sdmg"


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def sdmg_bin() -> Path:
    """The release `sdmg`: $SDMG_BIN, or cargo's target directory's (see
    binaries.find_sdmg); never built here."""
    return find_sdmg(BUILD)


@pytest.fixture(scope="session")
def cli(sdmg_bin: Path):
    """Runs the CLI: (exit code, stdout, stderr)."""

    def run(*args: str | os.PathLike[str]) -> tuple[int, str, str]:
        p = subprocess.run(
            [str(sdmg_bin), *map(str, args)], capture_output=True, text=True, cwd=ROOT
        )
        return p.returncode, p.stdout, p.stderr

    return run


def _der_keyed(summary: dict[str, Any]) -> dict[str, Any]:
    """summary.json's value as the package gives it: the DER ids that JSON writes as string
    keys (final's der_current and der_mode, each period's capacity, views and their roster)
    as ints. Written out here, apart from the package's own conversion."""
    final = summary["final"]
    out = dict(summary)
    out["final"] = dict(
        final,
        der_current={int(k): v for k, v in final["der_current"].items()},
        der_mode={int(k): v for k, v in final["der_mode"].items()},
    )
    periods = []
    for p in summary["periods"]:
        p = dict(p, capacity={int(k): v for k, v in p["capacity"].items()})
        if "views" in p:
            p["views"] = {
                int(k): dict(v, roster={int(d): c for d, c in v["roster"].items()})
                for k, v in p["views"].items()
            }
        periods.append(p)
    out["periods"] = periods
    return out


@pytest.fixture(scope="session")
def der_keyed():
    """summary.json's value (the CLI's) with its DER ids as int keys, as sdmg gives it."""
    return _der_keyed
