"""The release binaries the Python tests compare with, found and never built, and the probe
that tests how they are found: shared by the package's tests (crates/py/tests) and the
FMU's (crates/fmu/tests/python), whose conftests import it."""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def target_directory(build: str) -> pathlib.Path:
    """cargo's target directory (`cargo metadata`'s `target_directory`, which follows
    CARGO_TARGET_DIR and .cargo/config); `build` is the command that builds the binaries,
    for the message when cargo cannot say."""
    p = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps",
         "--manifest-path", str(ROOT / "Cargo.toml")],
        capture_output=True, text=True, cwd=ROOT,
    )
    if p.returncode != 0:
        pytest.fail(
            f"`cargo metadata` failed, so the sdmg binary cannot be found; set SDMG_BIN to "
            f"it (built with `{build}`):\n{p.stderr}",
            False,
        )
    return pathlib.Path(json.loads(p.stdout)["target_directory"])


def find_sdmg(build: str) -> pathlib.Path:
    """The `sdmg` binary: $SDMG_BIN, else `release/sdmg` in cargo's target directory. A
    missing binary is an error that says how to build it (`build`)."""
    given = os.environ.get("SDMG_BIN")
    if given:
        path = pathlib.Path(given)
        if not path.is_file():
            pytest.fail(f"SDMG_BIN={given} is not a file; build it with `{build}`", False)
        return path
    path = target_directory(build) / "release" / "sdmg"
    if not path.is_file():
        pytest.fail(
            f"no sdmg binary at {path}: build it with `{build}` (or set SDMG_BIN to one)",
            False,
        )
    return path


def probe(
    tmp_path: pathlib.Path, conftest: pathlib.Path, test: str, **env: str
) -> tuple[subprocess.CompletedProcess[str], str]:
    """Runs `test` (the text of a test module) in a pytest of its own with the conftest.py
    of the directory `conftest`, `env` set (SDMG_BIN and CARGO_TARGET_DIR unset unless
    given) and a `cargo` first on PATH that logs its calls and refuses to build: the pytest
    run, and the calls of cargo."""
    real = shutil.which("cargo")
    assert real, "cargo is not on PATH"
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    log = tmp_path / "cargo.log"
    log.write_text("")
    fake = bin_dir / "cargo"
    fake.write_text(
        f'#!/bin/sh\necho "$*" >> "{log}"\ncase "$1" in build) exit 1;; esac\n'
        f'exec "{real}" "$@"\n'
    )
    fake.chmod(0o755)
    tests = tmp_path / "probe"
    tests.mkdir()
    (tests / "test_probe.py").write_text(test)
    full = {k: v for k, v in os.environ.items() if k not in ("SDMG_BIN", "CARGO_TARGET_DIR")}
    full["PATH"] = f"{bin_dir}{os.pathsep}{full.get('PATH', '')}"
    full["PYTHONPATH"] = os.pathsep.join([str(conftest), str(pathlib.Path(__file__).parent)])
    full.update(env)
    p = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-s", "-p", "conftest", "-p", "no:cacheprovider",
         str(tests)],
        capture_output=True, text=True, cwd=tmp_path, env=full,
    )
    return p, log.read_text()
