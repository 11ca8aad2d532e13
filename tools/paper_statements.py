#!/usr/bin/python3
"""The paper's statements on the state line and its events, rate by rate, over seeds.

    tools/paper_statements.py DIR [DIR ...] [--min-rows 20] [--out DIR]

Each DIR is a campaign directory (its runs/*/) or a run directory; only runs
with a summary.toml (`jamdem analyze`, written when a run finishes) count.
Runs are grouped by rate label (AQS for quasi-static runs) and N. Per group, the mean ± standard error
over the runs of each run's value (and the runs' values) of:

  K baseline       median K and K/K_a of the elastic rows 1e-2 <= phi - phi_J < 1e-1
                   (summary.toml [[K_baseline]]), and of the rows of the last
                   0.01 in phi outside every event (where K has decayed
                   furthest); the paper: K about 1e-10 at XXS and 1e-12 at
                   XXXS, about 20% below K_a, N-independent;
  B defined from   phi - phi_J at the first row after phi_J where K < K0 (the
                   attribute K0), from which on B exists; the paper: much closer
                   to phi_J at XXXS than at XXS;
  in events        the share of the compression after phi_J spent inside events
                   (phi_end - phi_start summed), and the share of events that
                   start at most one row after the previous one ended (merged
                   rather than separated); the paper: perfectly separated at XXXS;
  drops            the share of events with a pressure drop (p after < p before)
                   and with a C* drop; the paper: both drop at events (the
                   compression across an event raises p on its own: the drop
                   below the elastic line is phi_J's rise, next);
  phi_J rises      the share of events whose state line after lies at a higher
                   phi_J than before ([[event_phi_J]] shift > 0) and the median
                   shift; the paper: phi_J rises at each event;
  p0 constant      over the state-line stretches of at least --min-rows rows
                   after the first: the coefficient of variation of p0 <d>/k_n
                   and the ratio of the last stretch's p0 to the first's; the
                   paper: p0 nearly constant along the state line.

Events are the first leg's, from phi_J on, truncated ones left out. Writes
summary.md and summary.toml into --out (default paper-statements/).
"""
import argparse
import math
import sys
import tomllib
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from analysis_io import rate_group, run_dirs, toml_number, write_summaries  # noqa: E402 (beside this script)


class StatementError(Exception):
    """Input the tool cannot say anything about."""


def finished_runs(paths):
    try:
        done = run_dirs(paths, only_finished=True)
    except ValueError as e:
        raise StatementError(str(e)) from None
    if not done:
        raise StatementError("no finished run (a run directory with summary.toml) among " + " ".join(map(str, paths)))
    return done


def share(mask):
    return float(np.mean(mask)) if len(mask) else math.nan


def statements(d, min_rows):
    summary = tomllib.loads((d / "summary.toml").read_text())
    phi_J = summary.get("jamming", {}).get("phi_J", math.nan)
    with h5py.File(d / "series.h5", "r", swmr=True) as f:
        a = f.attrs
        s = f["series"]
        leg0 = s["leg"][0]
        first = s["leg"][:] == leg0
        phi, K = s["phi"][:][first], s["energy_ratio"][:][first]
        K_a = s["affine_energy_ratio"][:][first] if "affine_energy_ratio" in s else np.full(len(phi), np.nan)
        out = {"rate": rate_group(a), "N": int(a["particles"]), "run": d.name}
        ev = {}
        quiet = phi >= phi[-1] - 0.01  # the top rows outside every event of the leg, truncated ones too
        if "events" in f and len(f["events"]["phi_start"]):
            e = f["events"]
            this_leg = e["leg"][:] == leg0
            for start, end in zip(e["phi_start"][:][this_leg], e["phi_end"][:][this_leg]):
                quiet &= (phi < start) | (phi > end)
            keep = (e["truncated"][:] == 0) & this_leg & (e["phi_start"][:] >= phi_J)
            ev = {k: e[k][:][keep] for k in ("phi_start", "phi_end", "pressure_before", "pressure_after",
                                             "coordination_before", "coordination_after")}
        K0 = float(a["K0"])
    baseline = [b for b in summary.get("K_baseline", []) if b["phi_minus_phi_J_decade"] == -2]
    out["K"] = baseline[0]["median_K"] if baseline else math.nan
    out["K_over_K_a"] = baseline[0]["median_K_over_K_a"] if baseline else math.nan
    out["K_top"] = float(np.median(K[quiet])) if quiet.any() else math.nan
    out["K_top_over_K_a"] = float(np.median(K[quiet] / K_a[quiet])) if quiet.any() else math.nan
    after = (phi >= phi_J) & (K < K0)
    out["B_from"] = float(phi[after][0] - phi_J) if after.any() else math.nan
    n = len(ev.get("phi_start", []))
    out["events"] = n
    if n and np.isfinite(phi_J):
        row = float(np.median(np.diff(phi)))
        out["in_events"] = float(np.sum(ev["phi_end"] - ev["phi_start"]) / (phi[-1] - phi_J))
        out["merged"] = share(ev["phi_start"][1:] - ev["phi_end"][:-1] <= 1.5 * row) if n > 1 else math.nan
        out["p_drops"] = share(ev["pressure_after"] < ev["pressure_before"])
        out["C_drops"] = share(ev["coordination_after"] < ev["coordination_before"])
    else:
        out.update(in_events=math.nan, merged=math.nan, p_drops=math.nan, C_drops=math.nan)
    shifts = np.array([x["shift"] for x in summary.get("event_phi_J", [])])
    out["phi_J_rises"] = share(shifts > 0)
    out["phi_J_shift"] = float(np.median(shifts)) if len(shifts) else math.nan
    lines = [x for x in summary.get("state_line", []) if x["rows"] >= min_rows][1:]  # the first: before any event
    p0 = np.array([x["p0_reduced"] for x in lines])
    out["stretches"] = len(p0)
    out["p0_cv"] = float(np.std(p0) / np.mean(p0)) if len(p0) > 1 else math.nan
    out["p0_last_over_first"] = float(p0[-1] / p0[0]) if len(p0) > 1 else math.nan
    return out


FIELDS = [("K", "K at phi - phi_J in [1e-2, 1e-1)", ".2e"), ("K_over_K_a", "K / K_a there", ".3g"),
          ("K_top", "K over the last 0.01 in phi, outside events", ".2e"), ("K_top_over_K_a", "K / K_a there", ".3g"),
          ("B_from", "B defined from phi - phi_J", ".2e"), ("events", "events after phi_J", ".0f"),
          ("in_events", "share of the strain after phi_J inside events", ".3f"),
          ("merged", "share of events starting within a row of the previous end", ".3f"),
          ("p_drops", "share of events with a pressure drop", ".3f"),
          ("C_drops", "share of events with a C* drop", ".3f"),
          ("phi_J_rises", "share of events after which phi_J is higher", ".3f"),
          ("phi_J_shift", "median phi_J shift at an event", ".2e"),
          ("stretches", "state-line stretches (after the first)", ".0f"),
          ("p0_cv", "CV of p0 <d>/k_n over the stretches", ".3f"),
          ("p0_last_over_first", "p0 of the last stretch / the first", ".3f")]


def summarise(values):
    v = np.array([x for x in values if np.isfinite(x)])
    if len(v) == 0:
        return math.nan, math.nan
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else math.nan


def cell(values, spec):
    mean, se = summarise(values)
    if not np.isfinite(mean):
        return "-"
    each = ", ".join("-" if not np.isfinite(x) else format(x, spec) for x in values)
    return f"{mean:{spec}}" + (f" ± {se:{spec}}" if np.isfinite(se) else "") + f" ({each})"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--min-rows", type=int, default=20, help="rows a state-line stretch needs to count (default 20)")
    ap.add_argument("--out", default="paper-statements")
    args = ap.parse_args(argv)
    try:
        runs = [statements(d, args.min_rows) for d in finished_runs(args.dirs)]
    except StatementError as e:
        print(f"paper_statements: {e}", file=sys.stderr)
        return 2
    groups = {}
    for r in runs:
        groups.setdefault((r["N"], r["rate"]), []).append(r)
    keys = sorted(groups)
    head = "| statement | " + " | ".join(f"{rate}, N = {N} ({len(groups[(N, rate)])} run{'s' * (len(groups[(N, rate)]) != 1)})" for N, rate in keys) + " |"
    lines = [head, "|---|" + "---|" * len(keys)]
    for field, label, spec in FIELDS:
        lines.append(f"| {label} | " + " | ".join(cell([r[field] for r in groups[k]], spec) for k in keys) + " |")
    table = "\n".join(lines) + "\n\nMean ± standard error over the runs, each run's value in brackets.\n"
    toml = ["[[run]]\n" + "".join(f"{k} = \"{v}\"\n" if isinstance(v, str) else f"{k} = {toml_number(v)}\n"
                                    for k, v in r.items()) for r in runs]
    write_summaries(args.out, table, "\n".join(toml))
    return 0


if __name__ == "__main__":
    sys.exit(main())
