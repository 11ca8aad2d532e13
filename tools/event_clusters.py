#!/usr/bin/python3
"""Are large events one rearrangement, or several small ones at once? Events split into spatial clusters.

    tools/event_clusters.py DIR [DIR ...] [--link 1.5] [--min-cluster 3] [--min-participants 2]
                            [--bootstrap 2000] [--seed 1] [--finished] [--out DIR]

Each DIR is a run or a campaign directory (its runs/*/), read-only (with
--finished only the runs that have finished: a summary.toml). For
every catalogued event of a run that kept its snapshots (the first leg,
from phi_J on, not truncated, with at least --min-participants
participants), the participants are the particles whose non-affine
displacement over the event (the after_event snapshot) exceeds the
profile's events.displacement <d>, as the catalogue has them. Two
participants are linked when their centres lie closer than --link times
their contact distance (d_i + d_j) / 2 (minimum image); the clusters are
the linked groups of at least --min-cluster particles (a lone participant,
often a rattler that the burst shook, is no rearrangement of its own). A
single avalanche is one cluster; a superposition of separate local events
in one burst is several.

Per group (rate label and N): the share of events that are one cluster, by
size class of the participant fraction (below 1%, 1-10%, above 10%), the
mean number of clusters and the largest cluster's share of the
participants, with 95% bootstrap intervals over the runs (seeds). And the
null for the number of clusters: as many particles as the event moved,
drawn at random from the same configuration, clustered alike (the median
over 20 draws), against which "several clusters" means "no more
connected than random". Writes summary.md and summary.toml into --out
(default event-clusters/).
"""
import argparse
import math
import sys
import tomllib
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from analysis_io import rate_group, run_dirs, text, toml_number, write_summaries  # noqa: E402 (beside this script)

CLASSES = ((0.0, 0.01, "< 1%"), (0.01, 0.1, "1-10%"), (0.1, 1.01, "> 10%"))
NULL_DRAWS = 20


class ClusterError(Exception):
    """Input the tool cannot say anything about."""


def clusters(position, diameter, L, link, smallest):
    """Sizes of the linked groups of at least `smallest` of the given particles, largest first (minimum image)."""
    n = len(position)
    d = position[:, None, :] - position[None, :, :]
    d -= L * np.round(d / L)
    r2 = np.einsum("ijk,ijk->ij", d, d)
    reach = link * 0.5 * (diameter[:, None] + diameter[None, :])
    linked = r2 < reach * reach
    label = np.full(n, -1)
    sizes = []
    for start in range(n):
        if label[start] >= 0:
            continue
        label[start] = len(sizes)
        front, size = [start], 1
        while front:
            new = np.flatnonzero(linked[front].any(axis=0) & (label < 0))
            label[new] = len(sizes)
            size += len(new)
            front = list(new)
        sizes.append(size)
    return sorted((x for x in sizes if x >= smallest), reverse=True)


def phi_J_of(d):
    summary = d / "summary.toml"
    if summary.is_file():
        return tomllib.loads(summary.read_text()).get("jamming", {}).get("phi_J", math.nan)
    return math.nan


def run_events(d, link, smallest, min_participants, rng):
    with h5py.File(d / "series.h5", "r", swmr=True) as f:
        a = f.attrs
        profile = tomllib.loads(text(a["profile"]))
        threshold = profile["events"]["displacement"] * profile["scene"]["mean_diameter"]
        key = (rate_group(a), int(a["particles"]))
        if "events" not in f or "snapshot_after" not in f["events"] or len(f["events"]["phi_start"]) == 0:
            return key, []
        e = {k: f["events"][k][:] for k in ("phi_start", "truncated", "leg", "participants",
                                            "participant_fraction", "snapshot_after")}
        leg0 = f["series"]["leg"][0]
    phi_J = phi_J_of(d)
    keep = ((e["truncated"] == 0) & (e["leg"] == leg0) & (e["snapshot_after"] >= 0)
            & (e["participants"] >= min_participants) & ~(e["phi_start"] < phi_J))
    out = []
    for k in np.flatnonzero(keep):
        path = d / "snapshots" / f"snapshot-{int(e['snapshot_after'][k]):06d}.h5"
        if not path.is_file():
            continue  # pruned
        with h5py.File(path, "r") as s:
            x, dia, u, L = s["position"][:], s["diameter"][:], s["nonaffine_displacement"][:], s.attrs["box_length"]
        moved = np.linalg.norm(u, axis=1) > threshold
        if moved.sum() < min_participants:
            continue
        sizes = clusters(x[moved], dia[moved], L, link, smallest) or [0]
        null = [len(clusters(x[idx], dia[idx], L, link, smallest))
                for idx in (rng.choice(len(x), moved.sum(), replace=False) for _ in range(NULL_DRAWS))]
        out.append({"fraction": float(e["participant_fraction"][k]), "count": len(sizes) - (sizes[0] == 0),
                    "largest_share": sizes[0] / moved.sum(), "null_count": float(np.median(null))})
    return key, out


def bootstrap(per_run, stat, rng, draws):
    """stat over the pooled events of the runs, and its 95% interval resampling the runs."""
    pooled = [ev for run in per_run for ev in run]
    value = stat(pooled)
    if not np.isfinite(value) or len(per_run) < 2:
        return value, math.nan, math.nan
    samples = []
    for _ in range(draws):
        pick = rng.integers(len(per_run), size=len(per_run))
        samples.append(stat([ev for i in pick for ev in per_run[i]]))
    samples = np.array([s for s in samples if np.isfinite(s)])
    return value, float(np.percentile(samples, 2.5)), float(np.percentile(samples, 97.5))


def share_one(lo, hi):
    def stat(events):
        chosen = [ev for ev in events if lo <= ev["fraction"] < hi]
        return float(np.mean([ev["count"] == 1 for ev in chosen])) if chosen else math.nan
    return stat


def mean_of(field, lo=0.0, hi=1.01):
    def stat(events):
        chosen = [ev[field] for ev in events if lo <= ev["fraction"] < hi]
        return float(np.mean(chosen)) if chosen else math.nan
    return stat


def fmt(v):
    value, lo, hi = v
    if not np.isfinite(value):
        return "-"
    return f"{value:.3g}" + (f" [{lo:.3g}, {hi:.3g}]" if np.isfinite(lo) else "")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--link", type=float, default=1.5, help="link distance in contact distances (default 1.5)")
    ap.add_argument("--min-cluster", type=int, default=3, help="particles a cluster needs (default 3)")
    ap.add_argument("--min-participants", type=int, default=2)
    ap.add_argument("--bootstrap", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--finished", action="store_true",
                    help="only the runs that have finished (with a summary.toml), not those still running")
    ap.add_argument("--out", default="event-clusters")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    try:
        dirs = run_dirs(args.dirs, args.finished)
    except ValueError as e:
        print(f"event_clusters: {e}", file=sys.stderr)
        return 2
    groups = {}
    for d in dirs:
        key, events = run_events(d, args.link, args.min_cluster, args.min_participants, rng)
        groups.setdefault(key, []).append(events)
    groups = {k: v for k, v in groups.items() if any(v)}
    if not groups:
        print("event_clusters: no event with participants and its snapshots in " + " ".join(args.dirs),
              file=sys.stderr)
        return 2
    rows = [("events with participants", lambda runs: (sum(map(len, runs)), math.nan, math.nan))]
    for lo, hi, name in CLASSES:
        rows.append((f"one cluster, participants {name}", lambda runs, lo=lo, hi=hi: bootstrap(
            runs, share_one(lo, hi), rng, args.bootstrap)))
    for lo, hi, name in CLASSES:
        rows.append((f"clusters (mean), participants {name}", lambda runs, lo=lo, hi=hi: bootstrap(
            runs, mean_of("count", lo, hi), rng, args.bootstrap)))
        rows.append((f"  random particles as many (mean clusters), {name}", lambda runs, lo=lo, hi=hi: bootstrap(
            runs, mean_of("null_count", lo, hi), rng, args.bootstrap)))
    rows.append(("largest cluster's share of the participants (mean)",
                 lambda runs: bootstrap(runs, mean_of("largest_share"), rng, args.bootstrap)))
    keys = sorted(groups)
    lines = ["| | " + " | ".join(f"{r}, N = {n} ({len(groups[(r, n)])} runs)" for r, n in keys) + " |",
             "|---|" + "---|" * len(keys)]
    results = {}
    for label, stat in rows:
        values = [stat(groups[k]) for k in keys]
        results[label] = values
        lines.append(f"| {label} | " + " | ".join(
            str(v[0]) if label.startswith("events") else fmt(v) for v in values) + " |")
    table = "\n".join(lines) + (f"\n\nLinked within {args.link:g} contact distances, clusters of at least "
                                f"{args.min_cluster}; 95% intervals resample the "
                                f"runs ({args.bootstrap} draws).\n")
    toml = []
    for i, (r, n) in enumerate(keys):
        toml.append(f"[[group]]\nrate = \"{r}\"\nN = {n}\nruns = {len(groups[(r, n)])}\n" + "".join(
            f"\"{label.strip()}\" = [{', '.join(toml_number(x) for x in values[i])}]\n"
            for label, values in results.items()))
    write_summaries(args.out, table, "\n".join(toml))
    return 0


if __name__ == "__main__":
    sys.exit(main())
