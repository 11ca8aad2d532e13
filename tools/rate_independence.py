#!/usr/bin/python3
"""Is the compression rate-independent? The same state compressed at two rates, against two states.

    tools/rate_independence.py DIR [DIR ...] [--window LO HI] [--tolerance 5e-5]
                               [--p-floor 1e-4] [--finished] [--out DIR]

Each DIR is a run directory (with series.h5) or a campaign directory (its
runs/*/series.h5); read-only, also while they run (--finished: only the
runs with a summary.toml, written at a run's end). Runs are keyed by N
(root attribute particles), seed (seed) and rate (rate_label, ordered by the
attribute rate). Two runs at two rates start from the same state when they
share N and seed and neither is a branch (the same preparation: pass only
runs whose profiles prepare alike), when one is a branch of the other
(`jamdem run --from RUN:phi=...`: root attribute branch_of), or when both
are branches of one parent at one step. If the evolution is
rate-independent (the paper: "slow enough, the evolution becomes
rate-independent, with events after a certain strain step"), such a pair
follows one path: the same pressures, the same contacts, the same events
at the same phi. The null is a pair of the same two rates from different
states (another seed): what the comparison gives when the trajectories have
nothing in common.

For each pair, over the phi both runs cover (within --window), on a grid of
the coarser run's row spacing, where the mean pressure p <d>/k_n of the two
exceeds --p-floor (jammed):

  dp      the median of |p_a - p_b| / ((p_a + p_b) / 2);
  dC      the median of |C*_a - C*_b| (C* without rattlers);
  agree   the share of the window's jammed rows where dp < 5%;
  matched the share of the slower run's events (started in the window, not
          truncated) with an event of the faster run starting within
          --tolerance in phi;
  parted  the first jammed phi where the two differ by dp >= 5% (none: they
          never do).

A branch and its parent at one rate make a control pair (the rates column
reads the rate against itself): the same state and the same rate, so what
they differ by is what the branch's restart alone changes (a branch from
a snapshot starts a fresh cell sort and neighbour list at another step, so
its forces are summed in another order: rounding), and how far the path
amplifies it.

Per rate pair it prints the same-state pairs and, for each, the
different-state pairs of its slower run with every run at the faster rate
from another state, over the same window, with their medians, and writes summary.md, summary.toml and
rate-independence.png (|p_a - p_b| / p against phi: same-state pairs in
colour, different-state pairs grey) into --out (default
rate-independence/ in the current directory).
"""
import argparse
import sys
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from analysis_io import run_dirs, text  # noqa: E402 (beside this script)

AGREE = 0.05  # relative pressure difference under which two rows "agree"


class RateError(Exception):
    """Input this tool cannot compare (no runs, no two rates of one seed)."""


def runs_of(paths, only_finished):
    try:
        out = run_dirs(paths, only_finished)
    except ValueError as e:
        raise RateError(str(e)) from None
    if not out:
        raise RateError("no runs given")
    return out


def load_run(d):
    with h5py.File(d / "series.h5", "r", swmr=True) as f:  # also while the run writes it
        a = f.attrs
        s = f["series"]
        leg = s["leg"][:]
        first = leg == leg[0]  # the first leg: the compression (a later leg may unload)
        scale = float(a["mean_diameter"]) / float(a["stiffness"])
        run = {"dir": str(d.resolve()), "N": int(a["particles"]), "seed": int(a["seed"]),
               "rate": text(a["rate_label"]), "speed": abs(float(a["rate"])),
               "parent": str(Path(text(a["branch_of"])).resolve()) if "branch_of" in a else None,
               "branch_step": int(a["branch_step"]) if "branch_step" in a else None,
               "phi": s["phi"][:][first], "p": s["pressure"][:][first] * scale,
               "C": s["coordination_nonrattler"][:][first], "events": np.zeros(0)}
        if "events" in f and len(f["events"]["phi_start"]) > 0:
            e = f["events"]
            keep = (e["truncated"][:] == 0) & (e["leg"][:] == leg[0])
            run["events"] = np.sort(e["phi_start"][:][keep])
    if len(run["phi"]) < 2:
        raise RateError(f"{d}: fewer than two series rows")
    return run


def compare(a, b, window, tolerance, p_floor):
    """Pair metrics of runs a (faster) and b (slower) over their common phi within window."""
    lo = max(a["phi"][0], b["phi"][0], window[0])
    hi = min(a["phi"][-1], b["phi"][-1], window[1])
    if hi <= lo:
        return None
    step = max(np.median(np.diff(a["phi"])), np.median(np.diff(b["phi"])))
    grid = np.arange(lo, hi, step)
    pa, pb = np.interp(grid, a["phi"], a["p"]), np.interp(grid, b["phi"], b["p"])
    Ca, Cb = np.interp(grid, a["phi"], a["C"]), np.interp(grid, b["phi"], b["C"])
    mean = 0.5 * (pa + pb)
    jammed = mean > p_floor
    rel = np.full(len(grid), np.nan)
    rel[jammed] = np.abs(pa - pb)[jammed] / mean[jammed]
    ev_a = a["events"][(a["events"] >= lo) & (a["events"] <= hi)]
    ev_b = b["events"][(b["events"] >= lo) & (b["events"] <= hi)]
    if len(ev_b) and len(ev_a):
        nearest = np.min(np.abs(ev_b[:, None] - ev_a[None, :]), axis=1)
        matched = float(np.mean(nearest <= tolerance))
    else:
        matched = float("nan")
    some = jammed.any()
    apart = np.flatnonzero(jammed & (rel >= AGREE))
    return {"lo": float(lo), "hi": float(hi), "jammed_rows": int(jammed.sum()),
            "parted": float(grid[apart[0]]) if len(apart) else float("nan"),
            "dp": float(np.median(rel[jammed])) if some else float("nan"),
            "dC": float(np.nanmedian(np.abs(Ca - Cb)[jammed])) if some else float("nan"),  # C* is nan without contacts
            "agree": float(np.mean(rel[jammed] < AGREE)) if some else float("nan"),
            "matched": matched, "events_fast": len(ev_a), "events_slow": len(ev_b),
            "grid": grid, "rel": rel}


def same_state(a, b):
    """Whether runs a and b start from one state (see the module's doc)."""
    if a["N"] != b["N"]:
        return False
    if a["parent"] is None and b["parent"] is None:
        return a["seed"] == b["seed"]
    if b["parent"] == a["dir"] or a["parent"] == b["dir"]:
        return True
    return a["parent"] is not None and (a["parent"], a["branch_step"]) == (b["parent"], b["branch_step"])


def analyse(runs, window, tolerance, p_floor):
    """Same-state pairs and their different-state nulls, by N and (faster, slower) rate."""
    groups = {}
    at_rate = {(r["dir"], r["rate"]) for r in runs}
    # a branch at its parent's rate (a control) repeats its parent's path: no null of its own
    repeats = {r["dir"] for r in runs if (r["parent"], r["rate"]) in at_rate}
    for a in runs:
        for b in runs:
            if a["speed"] < b["speed"] or a["dir"] == b["dir"] or not same_state(a, b):
                continue
            if a["speed"] == b["speed"] and a["parent"] != b["dir"]:
                continue  # at one rate only a branch against its parent, the control
            m = compare(a, b, window, tolerance, p_floor)
            if m is None or (m["jammed_rows"] == 0 and m["events_slow"] == 0):
                continue  # no common window, or nothing in it to compare (both unjammed, no events)
            g = groups.setdefault((a["N"], a["rate"], b["rate"]), {"same": [], "other": []})
            g["same"].append(dict(m, seeds=(a["seed"], b["seed"])))
            for c in runs:  # the null: the faster rate from another seed's state, over the same window
                if c["rate"] == a["rate"] and c["N"] == a["N"] and c["seed"] != b["seed"] and c["dir"] not in repeats:
                    n = compare(c, b, (m["lo"], m["hi"]), tolerance, p_floor)
                    if n is not None and (n["jammed_rows"] > 0 or n["events_slow"] > 0):
                        g["other"].append(dict(n, seeds=(c["seed"], b["seed"])))
    if not groups:
        raise RateError("no two runs at two rates start from one state over a common phi window: nothing to compare")
    speed = {r["rate"]: r["speed"] for r in runs}
    return [{"N": k[0], "fast": k[1], "slow": k[2], **groups[k]}
            for k in sorted(groups, key=lambda k: (k[0], -speed[k[1]], -speed[k[2]]))]


def median(pairs, key):
    values = [p[key] for p in pairs if np.isfinite(p[key])]
    return float(np.median(values)) if values else float("nan")


def fmt(x, digits=3):
    return "-" if not np.isfinite(x) else f"{x:.{digits}g}"


def report(results, tolerance):
    lines = ["| N | rates | pair | seeds | phi window | dp | dC | agree | matched events | parted at phi |",
             "|---:|---|---|---|---|---:|---:|---:|---:|---:|"]
    for r in results:
        for kind in ("same", "other"):
            pairs = r[kind]
            for p in pairs:
                lines.append(f"| {r['N']} | {r['fast']}/{r['slow']} | {'same state' if kind == 'same' else 'other state'} "
                             f"| {p['seeds'][0]}/{p['seeds'][1]} | {p['lo']:.4f}-{p['hi']:.4f} | {fmt(p['dp'])} "
                             f"| {fmt(p['dC'])} | {fmt(p['agree'], 2)} "
                             f"| {fmt(p['matched'], 2)} ({p['events_slow']} / {p['events_fast']}) "
                             f"| {'never' if not np.isfinite(p['parted']) else format(p['parted'], '.5f')} |")
            if pairs:
                lines.append(f"| {r['N']} | {r['fast']}/{r['slow']} | **{kind} state, median** | {len(pairs)} pair{'s' * (len(pairs) != 1)} | "
                             f"| **{fmt(median(pairs, 'dp'))}** | **{fmt(median(pairs, 'dC'))}** "
                             f"| **{fmt(median(pairs, 'agree'), 2)}** | **{fmt(median(pairs, 'matched'), 2)}** | |")
    lines.append(f"\ndp, dC: medians over the jammed rows; agree: share of rows with dp < {AGREE:g}; "
                 f"matched: share of the slower run's events with one of the faster run's within {tolerance:g} in phi "
                 f"(in brackets: the slower run's events / the faster run's); parted: the first jammed phi with "
                 f"dp >= {AGREE:g}. A rate against itself: a branch against its parent (the control).")
    return "\n".join(lines)


def write_toml(results, path):
    out = []
    for r in results:
        for kind in ("same", "other"):
            for p in r[kind]:
                out.append(f"[[pair]]\nN = {r['N']}\nfast = \"{r['fast']}\"\nslow = \"{r['slow']}\"\n"
                           f"state = \"{kind}\"\nseeds = [{p['seeds'][0]}, {p['seeds'][1]}]\n"
                           f"window = [{p['lo']:.6f}, {p['hi']:.6f}]\njammed_rows = {p['jammed_rows']}\n"
                           + "".join(f"{k} = {p[k]:.6g}\n" if np.isfinite(p[k]) else f"{k} = nan\n"
                                     for k in ("dp", "dC", "agree", "matched", "parted"))
                           + f"events_fast = {p['events_fast']}\nevents_slow = {p['events_slow']}\n")
    path.write_text("\n".join(out))


def plot(results, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(results), figsize=(5 * len(results), 3.8), squeeze=False)
    for ax, r in zip(axes[0], results):
        for p in r["other"]:
            ax.semilogy(p["grid"], p["rel"], color="0.7", lw=0.6)
        for k, p in enumerate(r["same"]):
            ax.semilogy(p["grid"], p["rel"], color=f"C{k}", lw=0.9, label=f"seed {p['seeds'][0]}, same state")
        ax.axhline(AGREE, color="k", ls=":", lw=0.8)
        ax.set_title(f"N = {r['N']}: {r['fast']} against {r['slow']}")
        ax.set_xlabel("phi")
        ax.set_ylabel("|p_a - p_b| / p")
        ax.legend(fontsize=7, title="grey: different states", title_fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--window", nargs=2, type=float, default=(0.0, 1.0), metavar=("LO", "HI"))
    ap.add_argument("--tolerance", type=float, default=5e-5, help="events within this phi match (default 5e-5)")
    ap.add_argument("--p-floor", type=float, default=1e-4, help="jammed where p <d>/k_n exceeds this (default 1e-4)")
    ap.add_argument("--finished", action="store_true",
                    help="only the runs that have finished (with a summary.toml), not those still running")
    ap.add_argument("--out", default="rate-independence")
    args = ap.parse_args(argv)
    if not args.window[0] < args.window[1]:
        ap.error(f"--window {args.window[0]:g} {args.window[1]:g}: LO must lie below HI (as in --window 0.65 0.652)")
    try:
        results = analyse([load_run(d) for d in runs_of(args.dirs, args.finished)], args.window, args.tolerance, args.p_floor)
    except RateError as e:
        print(f"rate_independence: {e}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table = report(results, args.tolerance)
    print(table)
    (out / "summary.md").write_text(table + "\n")
    write_toml(results, out / "summary.toml")
    plot(results, out / "rate-independence.png")
    print(f"written: {out}/summary.md, summary.toml, rate-independence.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
