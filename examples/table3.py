#!/usr/bin/env python3
"""Table III of the paper from Python: the attack experiment on the case study (the static set
without and with the jammer, DVSSS with it), printed from its DataFrame as
`sdmg experiment attack` prints it.

    python examples/table3.py                   # the case study
    python examples/table3.py my-scenario.toml  # any scenario with a jammer and a static set
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib

import pandas as pd

import sdmg


def sci(x: float) -> str:
    """`x` with two decimals in scientific notation as Rust writes it: 6.77e-1, 1.88e-7."""
    mantissa, exponent = f"{x:.2e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def amps(x: float) -> str:
    """A current [A] with three decimals, `-` when the period has none."""
    return "-" if math.isnan(x) else f"{x:.3f}"


def id_set(ids: "list[int]") -> str:
    """A set of DER ids (a list column of the table) as the CLI prints it: {1, 2, 4, 5}."""
    return "{" + ", ".join(str(i) for i in ids) + "}"


def render(header: list[str], rows: list[list[str]]) -> str:
    """Right-aligned columns, two spaces apart and before the first (the CLI's tables)."""
    width = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    lines = ["  " + "  ".join(c.rjust(w) for c, w in zip(r, width)).rstrip() for r in [header, *rows]]
    return "\n".join(lines) + "\n"


def table3(result: sdmg.AttackResult) -> str:
    """The experiment's header line and Table III, from the `table` DataFrame."""
    df: pd.DataFrame = result.to_pandas("table")
    r = result.result
    static_set = json.dumps(r["static_set"], separators=(",", ":"))
    rows = [
        [
            str(p.period),
            sci(p.static_no_jam_j_cq),
            amps(p.static_no_jam_j_sc),
            sci(p.static_jam_j_cq),
            amps(p.static_jam_j_sc),
            id_set(p.dynamic_vsc),
            sci(p.dynamic_j_cq),
            amps(p.dynamic_j_sc),
            "-" if pd.isna(p.agreed) else ("yes" if p.agreed else "no"),
        ]
        for p in df.itertuples()
    ]
    header = ["period", "no jam J^cq", "J^sc [A]", "jam J^cq", "J^sc [A]", "DVSSS V",
              "J^cq", "J^sc [A]", "agreed"]
    return (
        f"Attack on '{r['scenario']}': static V = {static_set} without and with the "
        f"jammer, and DVSSS with it\n" + render(header, rows)
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", nargs="?", type=pathlib.Path,
                   help="scenario file (TOML) [default: the case study]")
    args = p.parse_args()
    scenario = sdmg.Scenario.from_toml(args.scenario) if args.scenario else sdmg.Scenario.example()
    print(table3(sdmg.attack(scenario)), end="")


if __name__ == "__main__":
    main()
