"""Shared fixtures of the FMU's Python tests: the `sdmg` binary and the FMU's library (found,
never built), scenarios cut from the embedded case study, their FMUs (written by `sdmg fmu`)
and their `sdmg simulate` runs."""

import json
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[4]
# The search for the binaries, shared with the Python package's tests.
sys.path.append(str(ROOT / "crates" / "py" / "tests"))
from binaries import find_sdmg, target_directory  # noqa: E402

BUILD = "cargo build --release -p sdmg -p sdmg-fmu"


def library_name():
    """The FMU's binary as cargo names it on this platform."""
    if sys.platform == "darwin":
        return "libsdmg_fmu.dylib"
    if sys.platform == "win32":
        return "sdmg_fmu.dll"
    return "libsdmg_fmu.so"


def find_binaries():
    """(sdmg, the FMU's library): sdmg as binaries.find_sdmg finds it ($SDMG_BIN, else
    `release/sdmg` of cargo's target directory); the library beside that sdmg (where
    `sdmg fmu` looks for it), else in the target directory's `release/`. Never built here:
    a missing one is an error that says how to build it."""
    exe = find_sdmg(BUILD)
    beside = exe.parent / library_name()
    if beside.is_file():
        return exe, beside
    built = target_directory(BUILD) / "release" / library_name()
    if built.is_file():
        return exe, built
    pytest.fail(
        f"the FMU's binary {library_name()} is neither beside {exe} nor at {built}: "
        f"build it with `{BUILD}`",
        False,
    )


@pytest.fixture(scope="session")
def binaries():
    """(sdmg, the FMU's library) the tests use (see find_binaries)."""
    exe, library = find_binaries()
    return str(exe), str(library)


@pytest.fixture(scope="session")
def sdmg(binaries):
    """The release `sdmg`: $SDMG_BIN, or cargo's target directory's."""
    return binaries[0]


@pytest.fixture(scope="session")
def fmu_library(binaries):
    """The FMU's binary `sdmg fmu` packages (passed as --library)."""
    return binaries[1]


def case_study(sdmg, duration, policy):
    """The case study's text over `duration` seconds under `policy`."""
    text = subprocess.run([sdmg, "example"], check=True, capture_output=True, text=True).stdout
    text = text.replace("duration = 60.0", f"duration = {duration!r}")
    return text.replace('policy = "dynamic"', f'policy = "{policy}"')


class Built:
    """A scenario, its FMU and its `sdmg simulate` run."""

    def __init__(self, sdmg, library, directory, name, text, record_every):
        directory.mkdir()
        self.text = text
        self.scenario = directory / f"{name}.toml"
        self.scenario.write_text(text)
        self.fmu = directory / f"{name}.fmu"
        subprocess.run(
            [sdmg, "fmu", str(self.scenario), "--out", str(self.fmu), "--library", library],
            check=True,
            capture_output=True,
        )
        out = directory / "simulate"
        subprocess.run(
            [sdmg, "simulate", str(self.scenario), "--out", str(out),
             "--record-every", repr(record_every)],
            check=True,
            capture_output=True,
        )
        self.summary = json.loads((out / "summary.json").read_text())
        self.timeseries = (out / "timeseries.csv").read_text().splitlines()
        self.record_every = record_every


@pytest.fixture(scope="session")
def static_case(sdmg, fmu_library, tmp_path_factory):
    """12 s of the case study under the static set: the jammer at 5 s, a load step at 10 s."""
    d = tmp_path_factory.mktemp("static")
    return Built(sdmg, fmu_library, d / "run", "static", case_study(sdmg, 12.0, "static"), 1e-3)


@pytest.fixture(scope="session")
def dynamic_case(sdmg, fmu_library, tmp_path_factory):
    """The first tertiary period of the case study under DVSSS: discovery, the power-talk
    channel from 10 s, the decision at 16.07 s."""
    d = tmp_path_factory.mktemp("dynamic")
    return Built(
        sdmg, fmu_library, d / "run", "dynamic", case_study(sdmg, 20.0, "dynamic"), 1e-3
    )
