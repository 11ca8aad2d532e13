#!/usr/bin/python3
"""same_runs.py A B: every run of campaign A is bitwise equal to the run of the
same name in campaign B: each dataset of its series (/series and /events) and
of its newest checkpoint (the final state). Exit 1, naming the first
difference, where they are not."""
import sys
from pathlib import Path

import h5py
import numpy as np


def datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None)
    return out


def newest_checkpoint(run):
    return max(run.glob("checkpoint-*.h5"), key=lambda p: int(p.stem.split("-")[1]))


def same(a, b, what):
    da, db = datasets(a), datasets(b)
    if sorted(da) != sorted(db):
        sys.exit(f"{what}: different datasets: {sorted(set(da) ^ set(db))}")
    for name in da:
        x, y = np.asarray(da[name]), np.asarray(db[name])
        if x.shape != y.shape or x.tobytes() != y.tobytes():
            sys.exit(f"{what}: dataset {name} differs")


def main():
    a, b = Path(sys.argv[1]), Path(sys.argv[2])
    runs = sorted(p.name for p in (a / "runs").iterdir())
    if runs != sorted(p.name for p in (b / "runs").iterdir()):
        sys.exit("the campaigns hold different runs")
    for name in runs:
        same(a / "runs" / name / "series.h5", b / "runs" / name / "series.h5", f"{name} series.h5")
        ca, cb = newest_checkpoint(a / "runs" / name), newest_checkpoint(b / "runs" / name)
        if ca.name != cb.name:
            sys.exit(f"{name}: final checkpoints at different steps: {ca.name} and {cb.name}")
        same(ca, cb, f"{name} {ca.name}")
    print(f"{len(runs)} runs bitwise equal: series, events and final states")


main()
