"""The binaries the tests compare with are found, never built: $SDMG_BIN, else `release/sdmg`
in cargo's target directory (CARGO_TARGET_DIR moves it). Each case runs this directory's
conftest.py in a pytest of its own, with a `cargo` first on PATH that logs its calls and
refuses to build."""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import sys

HERE = pathlib.Path(__file__).resolve().parent

PROBE = """
def test_probe(sdmg_bin):
    print("FOUND", sdmg_bin)
"""


def probe(tmp_path: pathlib.Path, **env: str) -> tuple[subprocess.CompletedProcess[str], str]:
    """Runs a test that asks for the `sdmg_bin` fixture with `env` (SDMG_BIN unset unless
    given): the pytest run, and the calls of cargo."""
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
    (tests / "test_probe.py").write_text(PROBE)
    full = {k: v for k, v in os.environ.items() if k not in ("SDMG_BIN", "CARGO_TARGET_DIR")}
    full["PATH"] = f"{bin_dir}{os.pathsep}{full.get('PATH', '')}"
    full["PYTHONPATH"] = str(HERE)
    full.update(env)
    p = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-s", "-p", "conftest", "-p", "no:cacheprovider",
         str(tests)],
        capture_output=True, text=True, cwd=tmp_path, env=full,
    )
    return p, log.read_text()


def test_the_binary_is_in_cargo_s_target_directory(tmp_path):
    target = tmp_path / "elsewhere"
    exe = target / "release" / "sdmg"
    exe.parent.mkdir(parents=True)
    exe.write_text("")
    p, calls = probe(tmp_path, CARGO_TARGET_DIR=str(target))
    assert p.returncode == 0, p.stdout + p.stderr
    assert f"FOUND {exe}\n" in p.stdout
    assert calls.startswith("metadata --format-version 1 --no-deps")
    assert "build" not in calls


def test_a_missing_binary_fails_with_the_command_that_builds_it(tmp_path):
    target = tmp_path / "empty"
    p, calls = probe(tmp_path, CARGO_TARGET_DIR=str(target))
    assert p.returncode == 1, p.stdout + p.stderr
    assert "FOUND" not in p.stdout
    assert (
        f"no sdmg binary at {target / 'release' / 'sdmg'}: build it with "
        "`cargo build --release -p sdmg`"
    ) in p.stdout
    assert "build" not in calls and not target.exists()


def test_sdmg_bin_is_taken_as_it_is(tmp_path):
    exe = tmp_path / "my-sdmg"
    exe.write_text("")
    p, calls = probe(tmp_path, SDMG_BIN=str(exe))
    assert p.returncode == 0, p.stdout + p.stderr
    assert f"FOUND {exe}\n" in p.stdout and calls == ""
    again = tmp_path / "again"
    again.mkdir()
    p, calls = probe(again, SDMG_BIN=str(tmp_path / "missing"))
    assert p.returncode == 1 and "SDMG_BIN=" in p.stdout and "is not a file" in p.stdout
    assert calls == ""
