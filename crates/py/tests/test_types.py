"""The type check: mypy (strict, crates/py/pyproject.toml) on the package and the examples,
stubtest of the native module's stubs against the built module, and a wrong use caught."""

from __future__ import annotations

import pathlib
import subprocess
import sys

CONFIG = "crates/py/pyproject.toml"


def mypy(root: pathlib.Path, cache: pathlib.Path, *args: str | pathlib.Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file", root / CONFIG, "--cache-dir", cache,
         *map(str, args)],
        capture_output=True, text=True, cwd=root,
    )


def test_the_package_and_the_examples_type_check(root, tmp_path):
    examples = sorted((root / "examples").glob("*.py"))
    assert {p.name for p in examples} >= {"table3.py", "dask_campaign.py"}
    package = root / "crates/py/python/sdmg"
    sources = [f for f in package.iterdir() if f.suffix in (".py", ".pyi")]
    assert package / "_sdmg.pyi" in sources
    p = mypy(root, tmp_path / "cache", package, *examples)
    assert p.returncode == 0, p.stdout + p.stderr
    assert f"no issues found in {len(sources) + len(examples)} source files" in p.stdout


def test_the_stubs_are_the_native_module(root, tmp_path):
    """Every function and class of sdmg._sdmg with the parameters of the stubs, and nothing
    in the stubs that the module lacks."""
    p = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "sdmg._sdmg", "--mypy-config-file",
         str(root / CONFIG)],
        capture_output=True, text=True, cwd=tmp_path,
    )
    assert p.returncode == 0, p.stdout + p.stderr


WRONG = """
import sdmg

s = sdmg.Scenario.example()
sdmg.campaign(s, 8)
r: sdmg.RealizationsResult = sdmg.realizations(s, 100, shard=(1, 2))
sdmg.topologies(s, graphs="3")
t: int = sdmg.attack(s).result_json
"""


def test_a_wrong_signature_is_caught(root, tmp_path):
    path = tmp_path / "wrong.py"
    path.write_text(WRONG)
    p = mypy(root, tmp_path / "cache", path)
    assert p.returncode == 1, p.stdout
    lines = {int(line.split(":")[1]) for line in p.stdout.splitlines() if ": error:" in line}
    assert lines == {5, 6, 7, 8}, p.stdout
