"""The binaries the tests compare with are found, never built: $SDMG_BIN, else `release/sdmg`
in cargo's target directory (CARGO_TARGET_DIR moves it). Each case runs this directory's
conftest.py in a pytest of its own, with a `cargo` first on PATH that logs its calls and
refuses to build."""

from __future__ import annotations

import pathlib
import subprocess

import binaries

HERE = pathlib.Path(__file__).resolve().parent

PROBE = """
def test_probe(sdmg_bin):
    print("FOUND", sdmg_bin)
"""


def probe(tmp_path: pathlib.Path, **env: str) -> tuple[subprocess.CompletedProcess[str], str]:
    """Runs a test that asks for the `sdmg_bin` fixture with `env` (binaries.probe)."""
    return binaries.probe(tmp_path, HERE, PROBE, **env)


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
