#!/usr/bin/python3
"""Check of bench/ensemble_compare.py's Student t and KS p values against tabulated ones.

Two-sided p of t at dof degrees of freedom (t tables: the 0.05 and 0.01
critical values), the limits where t^2 vanishes against dof or dof against
t^2 (both once raised a math domain error), and the two-sample KS test on
samples from one and from two distributions.

    tests/check_ensemble_compare.py SOURCE_DIR
"""
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(sys.argv[1]) / "bench"))
from ensemble_compare import ks_two_sample, two_sided  # noqa: E402

failures = []


def check(ok, message):
    print(("ok    " if ok else "FAIL  ") + message)
    if not ok:
        failures.append(message)


for t, dof, p in ((2.571, 5, 0.05), (4.032, 5, 0.01), (2.228, 10, 0.05), (12.706, 1, 0.05), (1.960, 1e6, 0.05)):
    got = two_sided(t, dof)[0]
    check(abs(got - p) < 2e-4, f"t = {t}, dof = {dof}: p {got:.5f} (table {p})")
check(two_sided(-2.571, 5)[1] < 0 < two_sided(2.571, 5)[1], "z carries the sign of t")
check(abs(two_sided(2.571, 5)[1] - 1.960) < 2e-3, "z of p = 0.05 is 1.96")
check(two_sided(1e-12, 5) == (1.0, 0.0), "t^2 vanishing against dof: p = 1, z = 0")
p, z = two_sided(1e200, 5)
check(p == 0.0 and z > 30, f"dof vanishing against t^2: p = 0, z = {z:.1f}")
check(all(math.isnan(v) for v in two_sided(math.nan, 5)), "a NaN t gives NaN")
rng = np.random.default_rng(1)
same = ks_two_sample(rng.normal(size=400), rng.normal(size=400))[1]
shifted = ks_two_sample(rng.normal(size=400), rng.normal(0.5, 1, size=400))[1]
check(same > 0.01 and shifted < 1e-6, f"KS: p {same:.3f} for one distribution, {shifted:.2g} for a shifted one")
print("FAILED" if failures else "passed")
sys.exit(1 if failures else 0)
