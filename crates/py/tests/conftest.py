"""Shared fixtures: the repository, the CLI binary the package is compared with."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def sdmg_bin() -> Path:
    """`target/release/sdmg` (SDMG_BIN overrides), built when it is missing."""
    path = Path(os.environ.get("SDMG_BIN", ROOT / "target" / "release" / "sdmg"))
    if not path.exists():
        subprocess.run(
            ["cargo", "build", "--release", "-q", "-p", "sdmg"], cwd=ROOT, check=True
        )
    assert path.exists(), f"no sdmg binary at {path}"
    return path


@pytest.fixture(scope="session")
def cli(sdmg_bin: Path):
    """Runs the CLI: (exit code, stdout, stderr)."""

    def run(*args: str | os.PathLike[str]) -> tuple[int, str, str]:
        p = subprocess.run(
            [str(sdmg_bin), *map(str, args)], capture_output=True, text=True, cwd=ROOT
        )
        return p.returncode, p.stdout, p.stderr

    return run
