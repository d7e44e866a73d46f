"""The binaries the FMU's tests use are found, never built: $SDMG_BIN, else `release/sdmg` in
cargo's target directory (CARGO_TARGET_DIR moves it), and the FMU's library beside it. Each
case runs this directory's conftest.py in a pytest of its own, with a `cargo` first on PATH
that logs its calls and refuses to build."""

import os
import pathlib
import shutil
import subprocess
import sys

HERE = pathlib.Path(__file__).resolve().parent

PROBE = """
def test_probe(sdmg, fmu_library):
    print("FOUND", sdmg, fmu_library)
"""

BUILD = "cargo build --release -p sdmg -p sdmg-fmu"


def library_name():
    """The FMU's binary as cargo names it here (DLL_PREFIX sdmg_fmu DLL_SUFFIX)."""
    if sys.platform == "darwin":
        return "libsdmg_fmu.dylib"
    if sys.platform == "win32":
        return "sdmg_fmu.dll"
    return "libsdmg_fmu.so"


def probe(tmp_path, **env):
    """Runs a test that asks for the binaries with `env` (SDMG_BIN unset unless given): the
    pytest run, and the calls of cargo."""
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


def fake_release(directory, library=True):
    """A `release/` directory with (empty) sdmg and, if `library`, the FMU's binary."""
    release = directory / "release"
    release.mkdir(parents=True)
    (release / "sdmg").write_text("")
    if library:
        (release / library_name()).write_text("")
    return release


def test_the_binaries_are_in_cargo_s_target_directory(tmp_path):
    release = fake_release(tmp_path / "elsewhere")
    p, calls = probe(tmp_path, CARGO_TARGET_DIR=str(release.parent))
    assert p.returncode == 0, p.stdout + p.stderr
    assert f"FOUND {release / 'sdmg'} {release / library_name()}\n" in p.stdout
    assert calls.startswith("metadata --format-version 1 --no-deps") and "build" not in calls


def test_the_library_beside_sdmg_bin(tmp_path):
    release = fake_release(tmp_path / "mine")
    p, calls = probe(tmp_path, SDMG_BIN=str(release / "sdmg"))
    assert p.returncode == 0, p.stdout + p.stderr
    assert f"FOUND {release / 'sdmg'} {release / library_name()}\n" in p.stdout
    assert calls == ""


def test_a_missing_binary_fails_with_the_command_that_builds_it(tmp_path):
    target = tmp_path / "empty"
    p, calls = probe(tmp_path, CARGO_TARGET_DIR=str(target))
    assert p.returncode == 1, p.stdout + p.stderr
    assert f"no sdmg binary at {target / 'release' / 'sdmg'}: build it with `{BUILD}`" in p.stdout
    assert "build" not in calls and not target.exists()
    # sdmg without the FMU's library
    release = fake_release(tmp_path / "half", library=False)
    again = tmp_path / "again"
    again.mkdir()
    p, calls = probe(again, CARGO_TARGET_DIR=str(release.parent))
    assert p.returncode == 1, p.stdout + p.stderr
    assert f"the FMU's binary {library_name()} is neither beside" in p.stdout
    assert f"build it with `{BUILD}`" in p.stdout and "build" not in calls
