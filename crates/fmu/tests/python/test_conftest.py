"""The binaries the FMU's tests use are found, never built: $SDMG_BIN, else `release/sdmg` in
cargo's target directory (CARGO_TARGET_DIR moves it), and the FMU's library beside it. Each
case runs this directory's conftest.py in a pytest of its own, with a `cargo` first on PATH
that logs its calls and refuses to build."""

import pathlib

import binaries
from conftest import BUILD, library_name

HERE = pathlib.Path(__file__).resolve().parent

PROBE = """
def test_probe(sdmg, fmu_library):
    print("FOUND", sdmg, fmu_library)
"""


def probe(tmp_path, **env):
    """Runs a test that asks for the binaries with `env` (binaries.probe)."""
    return binaries.probe(tmp_path, HERE, PROBE, **env)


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
