#!/usr/bin/python3
"""Check of tools/paper_statements.py on synthetic runs whose answers are known.

Two runs at rate A and one quasi-static run (grouped as AQS), each a
series.h5 and a summary.toml written here: first jamming at phi 0.64, K
below K0 from 0.65 on (B defined from phi - phi_J = 0.01), three events of
1e-3 in phi each from phi_J on (so 5% of the strain after it inside
events, none merged), two of them with a pressure drop, all three with a C*
drop; K 1e-8 = 0.7 K_a over the last 0.01 in phi but inside a truncated
event there, which covers more than half of those rows; state-line shifts
of phi_J +1e-4, -1e-4, +2e-4; stretches of p0 1.0,
1.2 and 0.8 after the first (and one too short to count). Left out: an
event before phi_J, a truncated one, and a run without summary.toml. A
directory without finished runs is refused with exit status 2.

    tests/check_paper_statements.py SOURCE_DIR
"""
import math
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import h5py
import numpy as np


def write_run(d, rate, K_baseline, driving="strain", summary=True):
    d.mkdir(parents=True)
    phi = 0.60 + 1e-4 * np.arange(1001)
    K = np.where(phi < 0.64, 10.0, np.where(phi < 0.65 - 1e-9, 1e-3, 1e-8))
    K_a = np.full(len(phi), 1e-8 / 0.7)
    in_truncated = (phi >= 0.694 - 1e-9) & (phi <= 0.6995 + 1e-9)
    K[in_truncated] = 1e-5  # more than half the top rows: counted, they would move the median
    with h5py.File(d / "series.h5", "w") as f:
        f.attrs["rate_label"], f.attrs["particles"], f.attrs["K0"] = rate.encode(), 1000, 4e-7
        f.attrs["driving"] = driving.encode()
        s = f.create_group("series")
        s["phi"], s["energy_ratio"], s["leg"] = phi, K, np.zeros(len(phi), np.int64)
        s["affine_energy_ratio"] = K_a
        e = f.create_group("events")
        e["phi_start"] = np.array([0.62, 0.66, 0.67, 0.68, 0.694])
        e["phi_end"] = np.array([0.621, 0.661, 0.671, 0.681, 0.6995])
        e["pressure_before"] = np.array([1.0, 1.0, 1.0, 1.0, 1.0])
        e["pressure_after"] = np.array([0.5, 0.9, 1.1, 0.8, 0.5])
        e["coordination_before"] = np.full(5, 6.5)
        e["coordination_after"] = np.full(5, 6.4)
        e["truncated"] = np.array([0, 0, 0, 0, 1])
        e["leg"] = np.zeros(5, np.int64)
    if not summary:
        return
    lines = [(9.0, 100), (1.0, 50), (5.0, 5), (1.2, 40), (0.8, 20)]
    (d / "summary.toml").write_text(
        "[jamming]\nphi_J = 0.64\n\n"
        f"[[K_baseline]]\nphi_minus_phi_J_decade = -2\nmedian_K = {K_baseline}\nmedian_K_over_K_a = 0.9\n\n"
        + "".join(f"[[event_phi_J]]\nevent = {i}\nshift = {x}\n\n" for i, x in enumerate((1e-4, -1e-4, 2e-4)))
        + "".join(f"[[state_line]]\np0_reduced = {p0}\nrows = {rows}\n\n" for p0, rows in lines))


def main(source):
    tool = Path(source) / "tools" / "paper_statements.py"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        write_run(tmp / "camp" / "runs" / "a-1", "A", 5e-10)
        write_run(tmp / "camp" / "runs" / "a-2", "A", 7e-10)
        write_run(tmp / "camp" / "runs" / "a-3", "A", 1.0, summary=False)  # still running: left out
        write_run(tmp / "aqs", "S", float("nan"), driving="quasistatic")
        r = subprocess.run([sys.executable, tool, tmp / "camp", tmp / "aqs", "--out", tmp / "out"],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        runs = tomllib.loads((tmp / "out" / "summary.toml").read_text())["run"]
        assert sorted(x["rate"] for x in runs) == ["A", "A", "AQS"], runs
        expected = {"B_from": 0.01, "events": 3, "in_events": 3e-3 / 0.06, "merged": 0, "p_drops": 2 / 3,
                    "C_drops": 1, "phi_J_rises": 2 / 3, "phi_J_shift": 1e-4, "stretches": 3,
                    "p0_cv": np.std([1.0, 1.2, 0.8]), "p0_last_over_first": 0.8, "K_over_K_a": 0.9,
                    "K_top": 1e-8, "K_top_over_K_a": 0.7}
        for x in runs:
            for k, v in expected.items():
                assert math.isclose(x[k], v, rel_tol=1e-5, abs_tol=1e-9), (x["run"], k, x[k], v)
        assert sorted(x["K"] for x in runs if x["rate"] == "A") == [5e-10, 7e-10]
        table = (tmp / "out" / "summary.md").read_text()
        assert "A, N = 1000 (2 runs)" in table and "AQS, N = 1000 (1 run)" in table, table
        assert "6.00e-10 ± 1.00e-10 (5.00e-10, 7.00e-10)" in table, table

        r = subprocess.run([sys.executable, tool, tmp / "camp" / "runs" / "a-3"], capture_output=True, text=True)
        assert r.returncode == 2 and "no finished run" in r.stderr, r.stderr
    print("check_paper_statements: all checks passed")


if __name__ == "__main__":
    main(sys.argv[1])
