"""docs/python.md tells how to build the package: the Rust toolchain it needs (the workspace's
rust-version), and the commands that show the build's progress."""

from __future__ import annotations

import pathlib
import re
import tomllib


def test_the_build_instructions(root: pathlib.Path) -> None:
    doc = (root / "docs" / "python.md").read_text()
    workspace = tomllib.loads((root / "Cargo.toml").read_text())
    rust = workspace["workspace"]["package"]["rust-version"]
    assert f"Rust {rust} or newer" in doc
    assert "`cargo`" in doc
    # the commands that show cargo's output, and how long the first build takes
    blocks = "\n".join(re.findall(r"```sh\n(.*?)```", doc, re.S))
    assert re.search(r"^pip install -v \./crates/py\b", blocks, re.M)
    assert re.search(r"^maturin develop --release -m crates/py/Cargo\.toml\b", blocks, re.M)
    assert re.search(r"first\s+build compiles[^.]*takes several minutes", doc)
    # the package's build backend is maturin, whose output pip shows with -v
    pyproject = tomllib.loads((root / "crates/py/pyproject.toml").read_text())
    assert pyproject["build-system"]["build-backend"] == "maturin"
