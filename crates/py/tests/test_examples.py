"""The example scripts run: examples/table3.py prints Table III as `sdmg experiment attack` does."""

from __future__ import annotations

import re
import subprocess
import sys


def test_table3_prints_the_cli_table(root, tmp_path, cli):
    code, out, err = cli("experiment", "attack", "--out", tmp_path / "attack")
    assert code == 0, err
    cli_lines = [line for line in out.splitlines() if not line.startswith("wrote ")]
    p = subprocess.run(
        [sys.executable, root / "examples" / "table3.py"],
        capture_output=True, text=True, cwd=tmp_path,
    )
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines == cli_lines
    # a header line, the column titles, one row per tertiary period of the 60 s case study
    assert len(lines) == 2 + 3
    rows = [line.split() for line in lines[2:]]
    assert [r[0] for r in rows] == ["1", "2", "3"]
    # its numbers are those of table.csv
    import pyarrow.csv as pacsv

    table = pacsv.read_csv(tmp_path / "attack" / "table.csv").to_pylist()
    for row, line in zip(table, lines[2:]):
        sci = re.findall(r"\d\.\d\de-?\d+", line)
        assert [float(x) for x in sci] == [
            float(f"{row[k]:.2e}")
            for k in ("static_no_jam_j_cq", "static_jam_j_cq", "dynamic_j_cq")
        ]
        assert f"{row['static_jam_j_sc']:.3f}" in line
