#!/usr/bin/python3
"""Check of tools/jamming_vs_preparation.py on a synthetic campaign whose answers are known.

Two preparation rates x two N x three seeds, each run with a summary.toml
(phi_J and phi_isostatic chosen here) and a series whose pressure first
crosses 1e-4 (reduced) at 0.630, dips below it once at 0.640 and stays above
from 0.6405 on: phi_J (p) is where it stays above, not where it first
crossed. Rate -1e-3 puts phi_J (K) at 0.641 for both N, rate -1e-2 at 0.646
for one N only: only -1e-3 matches the paper at every N. A run without a
summary is left out; a campaign without finished runs is refused.

    tests/check_jamming_vs_preparation.py SOURCE_DIR
"""
import subprocess
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np

PHI_J = {(-1e-3, 1000): [0.6405, 0.6410, 0.6415], (-1e-3, 3375): [0.6408, 0.6410, 0.6412],
         (-1e-2, 1000): [0.6455, 0.6460, 0.6465], (-1e-2, 3375): [0.6410, 0.6410, 0.6410]}


def write_run(run, rate, n, seed, phi_J, finished=True):
    run.mkdir(parents=True)
    (run / "profile.toml").write_text(f"[protocol]\nprepare_rate = {rate}\n[scene]\nparticles = {n}\nseed = {seed}\n")
    if finished:
        (run / "summary.toml").write_text(f"[jamming]\nphi_J = {phi_J}\nphi_isostatic = {phi_J + 0.005}\n")
    phi = np.round(np.arange(0.60, 0.66, 1e-4), 10)
    reduced = np.where(phi < 0.630, 1e-6, 1e-3)
    reduced[(phi >= 0.640) & (phi < 0.6405)] = 5e-5  # one dip below the threshold
    with h5py.File(run / "series.h5", "w") as f:
        f.attrs.update({"mean_diameter": 2.0, "stiffness": 100.0})  # p = reduced * k_n / <d>
        f["series/phi"] = phi
        f["series/pressure"] = reduced * 50.0
        f["series/leg"] = np.zeros(len(phi), np.int64)


def main():
    source = Path(sys.argv[1])
    tool = source / "tools/jamming_vs_preparation.py"
    failures = []

    def check(ok, message):
        print(("ok    " if ok else "FAIL  ") + message)
        if not ok:
            failures.append(message)

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for (rate, n), values in PHI_J.items():
            for seed, phi_J in enumerate(values, 1):
                write_run(tmp / "c" / "runs" / f"r{rate}_n{n}_s{seed}", rate, n, seed, phi_J)
        write_run(tmp / "c" / "runs" / "running", -1e-3, 1000, 9, 0.7, finished=False)
        r = subprocess.run(["/usr/bin/python3", str(tool), str(tmp / "c"), "--out", str(tmp / "out")],
                           capture_output=True, text=True)
        check(r.returncode == 0, f"the tool runs ({r.stderr.strip()[-200:]})")
        text = (tmp / "out" / "jamming-vs-preparation.md").read_text() if r.returncode == 0 else ""
        se = np.std([0.6455, 0.6460, 0.6465], ddof=1) / np.sqrt(3)
        check(f"| -0.01 | 1000 | 3 | 0.64600 ± {se:.5f} | 0.64050 ± 0.00000 | 0.65100 ± {se:.5f} |" in text,
              "mean and standard error over the seeds; phi_J (p) where p stays above 1e-4, past the dip")
        check("at every N (1000, 3375): -0.001\n" in text, "only the rate that matches at every N is named")
        check("(1 runs not finished, left out.)" in text, "the unfinished run is left out")
        check((tmp / "out" / "jamming-vs-preparation.png").is_file(), "the figure is written")
        (tmp / "empty" / "runs").mkdir(parents=True)
        r = subprocess.run(["/usr/bin/python3", str(tool), str(tmp / "empty")], capture_output=True, text=True)
        check(r.returncode != 0 and "no finished run" in r.stderr, f"no finished runs: refused ({r.stderr.strip()})")
    print("FAILED" if failures else "passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
