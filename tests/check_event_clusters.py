#!/usr/bin/python3
"""Check of tools/event_clusters.py on synthetic events whose clusters are known.

Two identical runs of 1000 unit spheres on a simple cubic lattice (L = 10),
each with a series.h5, a summary.toml (phi_J 0.64) and one after_event
snapshot per event, the participants moved by 0.5 <d> and the rest by 0.01:

  - a 3x3x3 block (27 participants): one cluster;
  - two such blocks 5 apart: two clusters;
  - a block straddling the periodic face x = 0: one cluster, by the
    minimum image only;
  - two lone participants: no cluster of three;
  - a truncated event and one before phi_J: left out;

and a third run without summary.toml, which --finished leaves out.

So at participant fractions 1-10% two events in three are one cluster and
the mean is 4/3 clusters; below 1%, no cluster. A directory without runs
is refused with exit status 2.

    tests/check_event_clusters.py SOURCE_DIR
"""
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import h5py
import numpy as np

L = 10
GRID = np.array([(x, y, z) for x in range(L) for y in range(L) for z in range(L)], float) + 0.5


def block(corner):
    """Indices of the 3x3x3 block of lattice sites from `corner` on (periodic)."""
    cells = {tuple((np.array(corner) + (i, j, k)) % L) for i in range(3) for j in range(3) for k in range(3)}
    return [n for n, site in enumerate(GRID - 0.5) if tuple(site.astype(int)) in cells]


EVENTS = [  # (participants, phi_start, truncated)
    (block((1, 1, 1)), 0.650, 0),
    (block((1, 1, 1)) + block((6, 1, 1)), 0.655, 0),
    (block((9, 4, 4)), 0.660, 0),
    ([0, 555], 0.665, 0),
    (block((4, 4, 4)), 0.670, 1),
    (block((4, 4, 4)), 0.630, 0),
]


def write_run(d, summary=True):
    (d / "snapshots").mkdir(parents=True)
    with h5py.File(d / "series.h5", "w") as f:
        f.attrs["profile"] = b"[scene]\nmean_diameter = 1.0\n\n[events]\ndisplacement = 0.1\n"
        f.attrs["rate_label"], f.attrs["particles"], f.attrs["driving"] = b"A", len(GRID), b"strain"
        f.create_group("series")["leg"] = np.zeros(3, np.int64)
        e = f.create_group("events")
        e["phi_start"] = np.array([x[1] for x in EVENTS])
        e["truncated"] = np.array([x[2] for x in EVENTS])
        e["leg"] = np.zeros(len(EVENTS), np.int64)
        e["participants"] = np.array([len(x[0]) for x in EVENTS])
        e["participant_fraction"] = e["participants"][:] / len(GRID)
        e["snapshot_after"] = np.arange(len(EVENTS))
    for k, (moved, _, _) in enumerate(EVENTS):
        u = np.full((len(GRID), 3), 0.01 / np.sqrt(3))
        u[moved] = 0.5 / np.sqrt(3)
        with h5py.File(d / "snapshots" / f"snapshot-{k:06d}.h5", "w") as s:
            s["position"], s["diameter"], s["nonaffine_displacement"] = GRID, np.ones(len(GRID)), u
            s.attrs["box_length"] = float(L)
    if summary:
        (d / "summary.toml").write_text("[jamming]\nphi_J = 0.64\n")


def main(source):
    tool = Path(source) / "tools" / "event_clusters.py"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for seed in (1, 2):
            write_run(tmp / "camp" / "runs" / f"seed-{seed}")
        write_run(tmp / "camp" / "runs" / "seed-3", summary=False)  # still running: --finished leaves it out
        r = subprocess.run([sys.executable, tool, tmp / "camp", "--finished", "--bootstrap", "50", "--out", tmp / "out"],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        group = tomllib.loads((tmp / "out" / "summary.toml").read_text())["group"]
        assert len(group) == 1 and group[0]["rate"] == "A" and group[0]["runs"] == 2, group
        g = group[0]
        assert g["events with participants"][0] == 8, g  # four events a run
        assert np.allclose(g["one cluster, participants 1-10%"], 2 / 3), g
        assert np.allclose(g["clusters (mean), participants 1-10%"], 4 / 3), g
        assert np.allclose(g["one cluster, participants < 1%"], 0), g
        assert np.allclose(g["clusters (mean), participants < 1%"], 0), g
        r = subprocess.run([sys.executable, tool, tmp / "out"], capture_output=True, text=True)
        assert r.returncode == 2 and "neither a run directory" in r.stderr, r.stderr
    print("check_event_clusters: all checks passed")


if __name__ == "__main__":
    main(sys.argv[1])
