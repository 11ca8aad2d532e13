#!/usr/bin/python3
"""Check of tools/rate_independence.py on synthetic runs whose answers are known.

Runs of N = 100 at three rates, written here as series.h5 files:

  - rate A (fastest) and B, seeds 1-3, each a prepared run: at one seed, A
    and B follow one path (B's pressure is A's times 1.01, its events
    those of A moved by 1e-6 in phi): dp 0.01, every event matched, every
    row agreeing. Seeds differ in their jamming point, pressure and events (Poisson,
    independent): dp and matching are far worse between seeds;
  - rate C (slowest), a branch of B's seed 1 at phi 0.65 that goes on as B
    does: the same state as B seed 1 only, so C pairs with B (dp 0.01 from
    0.65 on) and not with A, whose seed-1 run shares C's seed but not its
    state;
  - a control: a branch of B's seed 1 at phi 0.64, at rate B, that follows
    its parent to 1e-7 and parts from it at phi 0.66 (pressure x1.3 from
    there): a pair of its own (B against B) that parts at 0.66, while the
    one-state pairs above never part. It shares no state with C (branched
    at another step). A second control, of B's seed 2, never parts; being
    a repeat of its parent, neither control serves as another state's null.

A directory without runs is refused with exit status 2.

    tests/check_rate_independence.py SOURCE_DIR
"""
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import h5py
import numpy as np

N, ROW = 100, 1e-5
RATES = {"A": -1e-4, "B": -1e-5, "C": -1e-6}


def write_run(d, rate, seed, phi, p, events, branch_of=None, branch_step=123):
    d.mkdir(parents=True)
    with h5py.File(d / "series.h5", "w") as f:
        a = f.attrs
        a["particles"], a["seed"], a["rate_label"], a["rate"] = N, seed, rate.encode(), RATES[rate]
        a["mean_diameter"], a["stiffness"] = 1.0, 1.0
        if branch_of is not None:
            a["branch_of"], a["branch_step"] = str(branch_of).encode(), branch_step
        s = f.create_group("series")
        s["phi"], s["pressure"] = phi, p
        s["coordination_nonrattler"] = np.where(p > 0, 6 + 100 * p, np.nan)
        s["leg"] = np.zeros(len(phi), np.int64)
        e = f.create_group("events")
        e["phi_start"] = events
        e["truncated"] = np.zeros(len(events), np.int64)
        e["leg"] = np.zeros(len(events), np.int64)


def seed_path(rng, seed, phi):
    """A seed's pressure (its own jamming point and wiggles) and Poisson events."""
    phi_J = 0.63 + 0.007 * seed
    p = np.clip(phi - phi_J, 0, None) * 0.5 * (1 + 0.3 * np.sin(300 * phi + 2 * seed))
    return p, np.sort(rng.uniform(phi_J, 0.70, rng.poisson(1000 * (0.70 - phi_J))))


def main(source):
    tool = Path(source) / "tools" / "rate_independence.py"
    rng = np.random.default_rng(3)
    phi = 0.60 + ROW * np.arange(10001)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for seed in (1, 2, 3):
            p, events = seed_path(rng, seed, phi)
            write_run(tmp / "camp" / "runs" / f"A-{seed}", "A", seed, phi, p, events)
            write_run(tmp / "camp" / "runs" / f"B-{seed}", "B", seed, phi, 1.01 * p, events + 1e-6)
            if seed == 1:
                late = phi >= 0.65
                write_run(tmp / "branch", "C", seed, phi[late], 1.01 * p[late], events[events >= 0.65] + 1e-6,
                          branch_of=tmp / "camp" / "runs" / "B-1")
                late = phi >= 0.64
                write_run(tmp / "control", "B", seed, phi[late], 1.01 * p[late] * np.where(phi[late] >= 0.66, 1.3, 1 + 1e-7),
                          events[events >= 0.64], branch_of=tmp / "camp" / "runs" / "B-1", branch_step=456)
            if seed == 2:
                late = phi >= 0.64
                write_run(tmp / "control-2", "B", seed, phi[late], 1.01 * p[late] * (1 + 1e-7), events[events >= 0.64],
                          branch_of=tmp / "camp" / "runs" / "B-2", branch_step=789)
        out = tmp / "out"
        r = subprocess.run([sys.executable, tool, tmp / "camp", tmp / "branch", tmp / "control", tmp / "control-2", "--out", out],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        pairs = tomllib.loads((out / "summary.toml").read_text())["pair"]
        assert (out / "rate-independence.png").stat().st_size > 1000

        def select(fast, slow, state):
            return [p for p in pairs if (p["fast"], p["slow"], p["state"]) == (fast, slow, state)]

        same = select("A", "B", "same")
        assert [p["seeds"] for p in same] == [[1, 1], [2, 2], [3, 3]], same
        for p in same:
            assert abs(p["dp"] - 0.01 / 1.005) < 1e-6, p
            assert p["matched"] == 1.0 and p["agree"] == 1.0 and p["parted"] != p["parted"], p  # never parts: nan
        other = select("A", "B", "other")
        assert len(other) == 6, other  # each B run against the two other seeds' A runs
        assert min(p["dp"] for p in other) > 0.05, other
        assert max(p["matched"] for p in other) < 0.5, other
        assert all(p["parted"] < 0.65 for p in other), other
        bc = select("B", "C", "same")
        assert len(bc) == 1 and bc[0]["seeds"] == [1, 1], bc
        assert abs(bc[0]["window"][0] - 0.65) < 1e-9 and abs(bc[0]["dp"] - 0) < 1e-12, bc
        assert not select("A", "C", "same"), "a branch of B shares no state with A"
        assert len(select("B", "C", "other")) == 2  # B seeds 2 and 3 against the branch, not control-2
        control = select("B", "B", "same")
        assert [p["seeds"] for p in control] == [[1, 1], [2, 2]], control
        assert abs(control[0]["window"][0] - 0.64) < 1e-9 and abs(control[0]["parted"] - 0.66) <= ROW, control
        assert control[1]["parted"] != control[1]["parted"] and control[1]["dp"] < 1e-6, control
        assert len(select("B", "B", "other")) == 4  # each parent against the two other seeds' parents
        assert "never" in r.stdout and "0.66000" in r.stdout, r.stdout

        r = subprocess.run([sys.executable, tool, tmp / "camp", "--finished"], capture_output=True, text=True)
        assert r.returncode == 2 and "no runs given" in r.stderr, r.stderr  # none has a summary.toml

        r = subprocess.run([sys.executable, tool, tmp / "camp", "--window", "0.66", "0.65"], capture_output=True, text=True)
        assert r.returncode == 2 and "LO must lie below HI" in r.stderr, r.stderr

        (tmp / "empty").mkdir()
        r = subprocess.run([sys.executable, tool, tmp / "empty"], capture_output=True, text=True)
        assert r.returncode == 2 and "neither a run directory" in r.stderr, r.stderr
    print("check_rate_independence: all checks passed")


if __name__ == "__main__":
    main(sys.argv[1])
