#!/usr/bin/python3
"""Event statistics over the seeds of jamdem campaigns: sizes, waiting strains, triggering.

    tools/event_stats.py DIR [DIR ...] [--group-by KEY ...] [--window LO HI]
                         [--out DIR] [--bootstrap 2000] [--seed 1] [--keep-truncated] [--finished]

Reads every run of each DIR, a campaign directory (its runs/<name>/series.h5)
or a run directory (series.h5), read-only, also while the
campaign runs (with --finished only the runs with a summary.toml), and groups the runs by rate label and N (root attributes
rate_label and particles; AQS for a quasi-static run), or by --group-by keys: a profile key such as
protocol.rate (from the run's resolved profile.toml) or a root attribute of
series.h5. Runs of several campaign directories in one group are pooled.

Which events. Those of the first leg (the first loading, as `jamdem analyze`)
that start at or after the run's first jamming phi_J: [jamming] phi_J of
RUN/summary.toml where it is there and finite, else where K = E_k/E_p first
falls through 1, interpolated in log K (src/analysis.cpp, first_jamming).
Truncated events (still in progress when the leg ended) are left out unless
--keep-truncated. With --window, only the events that start in [LO, HI),
and each run's strain from phi_J is counted within it (to compare runs
that cover different ranges, such as a branch over a window). Per group,
with 95% bootstrap intervals that resample the runs (seeds) with replacement:

0. the rate: events per unit phi after phi_J, all of them and those with
   at least 1% and 10% of the particles taking part. The detector's K
   threshold stands out further above a slower rate's quiet K, so it flags
   smaller contact changes there; a size class above them is what compares
   across rates;
1. sizes: participant fraction, pressure drop (before - after) in p <d>/k_n
   and relative to the pressure before, C* drop, contacts broken and made
   (where the catalogue measured them) and the share of events that changed
   no contact (a kinetic burst that rearranged nothing); and against
   phi - phi_J;
2. waiting strain, phi_start of one event to phi_start of the next in the
   same run: mean, coefficient of variation (1 for a memoryless process)
   and the Kolmogorov-Smirnov distance to the exponential of the same mean,
   with a parametric-bootstrap p value (the mean is fitted: Lilliefors);
   and the same for the quiet strain, phi_end of one event to phi_start of
   the next (no event can start during one: from the start, the event's
   duration is a dead time that makes even a Poisson process look regular);
3. triggering, from the start and from the end: of the events with at
   least dphi of run left after them, the number whose next event starts
   within dphi, over the number a Poisson process of each run's own rate
   (its waiting strains' count over their sum) would give, for dphi a few
   fractions of the mean waiting strain. And the distance between the centres of consecutive events (minimum image, as a
   fraction of the box), against all pairs of event centres of the same run,
   uniform random points, and the events' radii of gyration.

Writes summary.toml, summary.md and per group <group>-distributions.png,
<group>-waiting.png and <group>-distances.png into --out (default
DIR/event-stats/ of the first directory).
"""
import argparse
import math
import re
import sys
import tomllib
from functools import partial
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from analysis_io import rate_group, run_dirs  # noqa: E402 (beside this script)

WINDOWS = (0.1, 0.25, 0.5, 1.0)  # triggering windows, in units of the group's mean waiting strain
SIZE_CLASSES = (0.0, 0.01, 0.1)  # least participant fraction of the events a rate counts
DEFAULT_GROUP = ("rate_label", "particles")
SERIES_FIELDS = ("step", "phi", "box_length", "energy_ratio", "leg")
EVENT_FIELDS = ("start_step", "end_step", "phi_start", "phi_end", "pressure_before", "pressure_after",
                "coordination_before", "coordination_after", "participants", "participant_fraction",
                "radius_of_gyration", "center", "truncated", "leg", "contacts_broken", "contacts_made")
# Columns older catalogues lack, and what they read as: "not measured" for
# the contact counts (-1, as the writer records it), zero otherwise.
MISSING = {"contacts_broken": -1, "contacts_made": -1}


class StatsError(Exception):
    """A campaign this tool cannot say anything about (no runs, no events)."""


# ---------------------------------------------------------------- reading


def first_jamming(phi, K):
    """Where K first falls through 1 (the copy of src/analysis.cpp's first_jamming)."""
    for i in range(1, len(K)):
        if K[i] < 1 and K[i - 1] >= 1:
            if not math.isfinite(K[i - 1]):
                return phi[i]
            t = math.log(K[i - 1]) / (math.log(K[i - 1]) - math.log(K[i]))
            return phi[i - 1] + t * (phi[i] - phi[i - 1])
    return math.nan


def summary_phi_J(run_dir):
    """[jamming] phi_J of RUN/summary.toml, or None where absent or NaN."""
    path = run_dir / "summary.toml"
    if not path.is_file():
        return None
    value = tomllib.loads(path.read_text()).get("jamming", {}).get("phi_J")
    return value if isinstance(value, float) and math.isfinite(value) else None


def read_table(group, names):
    """The table's columns of these names (those it has), cut to the shortest: a writer
    appends them one at a time."""
    columns = {name: group[name][:] for name in names if name in group}
    rows = min((len(c) for c in columns.values()), default=0)
    return {name: c[:rows] for name, c in columns.items()}, rows


def attribute(value):
    return value.decode() if isinstance(value, bytes) else value.item() if hasattr(value, "item") else value


def load_run(run_dir, keep_truncated, window=(-math.inf, math.inf)):
    """One run's first-leg series, phi_J and the events that count (those starting in the window), or
    None without rows."""
    with h5py.File(run_dir / "series.h5", "r", swmr=True) as f:
        attrs = {k: attribute(v) for k, v in f.attrs.items()}
        series, rows = read_table(f["series"], SERIES_FIELDS)
        events, n_events = read_table(f["events"], EVENT_FIELDS)
    for name in EVENT_FIELDS:  # a column older files lack (see MISSING)
        events.setdefault(name, np.full((n_events, 3) if name == "center" else n_events, MISSING.get(name, 0)))
    if rows == 0:
        return None
    first = series["leg"] == 0 if "leg" in series else np.ones(rows, bool)
    phi, K = series["phi"][first], series["energy_ratio"][first]
    phi_J, source = summary_phi_J(run_dir), "summary.toml"
    if phi_J is None:
        phi_J, source = first_jamming(phi, K), "series"
    keep = events["leg"] == 0
    keep &= events["phi_start"] >= phi_J  # NaN phi_J (never jammed): none
    keep &= (events["phi_start"] >= window[0]) & (events["phi_start"] < window[1])
    truncated = keep & (events["truncated"] == 1)
    if not keep_truncated:
        keep &= ~truncated
    order = np.argsort(events["phi_start"][keep], kind="stable")
    return {
        "name": run_dir.name, "dir": run_dir, "attrs": attrs, "phi_J": phi_J, "phi_J_source": source,
        "phi_from": max(phi_J, window[0]), "phi_end": min(phi[-1], window[1]),  # the strain the events count over
        "scale": attrs["mean_diameter"] / attrs["stiffness"],  # p -> p <d>/k_n
        "step": series["step"], "box_length": series["box_length"],
        "events": {name: events[name][keep][order] for name in EVENT_FIELDS},
        "truncated_skipped": 0 if keep_truncated else int(truncated.sum()),
    }


def profile_value(run_dir, key):
    """A dotted key of the run's resolved profile (RUN/profile.toml), or None."""
    path = run_dir / "profile.toml"
    if not path.is_file():
        return None
    node = tomllib.loads(path.read_text())
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def group_of(run, keys):
    """The run's value of each grouping key: a profile key, else a root attribute."""
    values = []
    for key in keys:
        value = profile_value(run["dir"], key) if "." in key else None
        if key == "rate_label":
            value = rate_group(run["attrs"])  # AQS for a quasi-static run, whose rate_label is the profile's unused rate
        if value is None:
            value = run["attrs"].get(key)
        if value is None:
            raise StatsError(f"{run['dir']}: no profile key or series attribute '{key}' to group by")
        values.append((key, value))
    return tuple(values)


def find_runs(campaigns):
    """The runs of each campaign or run directory (analysis_io.run_dirs); a clear error where there is none."""
    found = []
    for campaign in campaigns:
        try:
            runs = run_dirs([campaign])
        except ValueError:
            runs = []
        if not runs:
            raise StatsError(f"{campaign} holds no runs (no {campaign}/series.h5, no {campaign}/runs/<name>/series.h5)")
        found += runs
    return found


# ---------------------------------------------------------------- statistics


def bootstrap_ci(runs, statistic, draws, rng):
    """The statistic of the runs, and the 95% percentile interval over resamplings of the runs."""
    value = statistic(runs)
    samples = [statistic([runs[i] for i in rng.integers(0, len(runs), len(runs))]) for _ in range(draws)]
    samples = np.array([s for s in samples if np.isfinite(s)])
    if len(samples) == 0:
        return value, math.nan, math.nan
    lo, hi = np.percentile(samples, [2.5, 97.5])
    return value, float(lo), float(hi)


def pooled(runs, of):
    return np.concatenate([of(r) for r in runs]) if runs else np.array([])


def mean_or_nan(x):
    return float(np.mean(x)) if len(x) else math.nan


def mean_of(of):
    return lambda runs: mean_or_nan(pooled(runs, of))


def size_measures():
    """Per-event sizes: name -> function of a run's events (pressures reduced)."""
    return {
        "participant_fraction": lambda r: r["events"]["participant_fraction"],
        "pressure_drop": lambda r: (r["events"]["pressure_before"] - r["events"]["pressure_after"]) * r["scale"],
        "relative_pressure_drop": lambda r: 1 - r["events"]["pressure_after"] / r["events"]["pressure_before"],
        "coordination_drop": lambda r: finite(r["events"]["coordination_before"] - r["events"]["coordination_after"]),
        # Contacts broken and made across the event, where measured (-1 where not).
        "contacts_broken": lambda r: measured(r["events"]["contacts_broken"]),
        "contacts_made": lambda r: measured(r["events"]["contacts_made"]),
        "changed_no_contact": lambda r: measured_pairs(r, lambda b, m: (b + m == 0).astype(float)),
    }


def finite(x):
    return x[np.isfinite(x)]  # C* is NaN where every particle is a rattler


def measured(counts):
    return counts[counts >= 0].astype(float)


def measured_pairs(run, f):
    b, m = run["events"]["contacts_broken"], run["events"]["contacts_made"]
    keep = (b >= 0) & (m >= 0)
    return f(b[keep], m[keep])


# Waiting strains are measured from an event's start (its last elastic row) or
# from its end to the next start. An event lasts a while (K decays over a
# strain that grows with the rate), and no other can start meanwhile: from
# the start, that dead time thins out short waits even for a memoryless process.
SINCE = ("start", "end")


def origins(run, since):
    return run["events"]["phi_start" if since == "start" else "phi_end"]


def waiting_strains(run, since="start"):
    return run["events"]["phi_start"][1:] - origins(run, since)[:-1]


def coefficient_of_variation(x):
    return float(np.std(x, ddof=1) / np.mean(x)) if len(x) > 1 and np.mean(x) > 0 else math.nan


def ks_exponential(x):
    """Kolmogorov-Smirnov distance of a sample to the exponential of its own mean."""
    x = np.sort(x)
    n = len(x)
    F = 1 - np.exp(-x / np.mean(x))
    return float(max(np.max(np.arange(1, n + 1) / n - F), np.max(F - np.arange(n) / n)))


def ks_p_value(distance, n, draws, rng):
    """How often an exponential sample of size n, its mean fitted, lies as far (Lilliefors)."""
    far = sum(ks_exponential(rng.exponential(1.0, n)) >= distance for _ in range(draws))
    return (far + 1) / (draws + 1)


def strain(run):
    span = run["phi_end"] - run["phi_from"]
    return span if span > 0 else 0.0  # nan phi_J (never jammed): no strain


def rate(run):
    """Events per unit phi between phi_J and the run's last row (within the window)."""
    return len(run["events"]["phi_start"]) / strain(run) if strain(run) > 0 else math.nan


def count_at_least(runs, least_fraction):
    """The runs' events with at least that participant fraction."""
    return sum(int(np.sum(r["events"]["participant_fraction"] >= least_fraction)) for r in runs)


def pooled_rate(least_fraction):
    """The runs' events of at least that participant fraction over their strain."""
    def of(runs):
        total = sum(strain(r) for r in runs)
        return count_at_least(runs, least_fraction) / total if total > 0 else math.nan
    return of


def rate_between(run, since):
    """The run's Poisson rate from its own waiting strains, (n - 1) over their sum: not from
    phi_J on, because the first event comes long after jamming (in the demo a third of the
    span), which would make the rate low and every triggering ratio high."""
    w = waiting_strains(run, since)
    return len(w) / np.sum(w) if len(w) and np.sum(w) > 0 else math.nan


def triggering_counts(run, dphi, since="start"):
    """(observed, expected): events whose next one starts within dphi of their start (or end),
    and what a Poisson process of the run's rate would give, over the events with dphi of
    run after them."""
    t = origins(run, since)
    if len(t) < 2:
        return 0.0, 0.0  # no waiting strain: no rate
    gap = np.append(waiting_strains(run, since), np.inf)
    seen = (gap <= dphi) | (run["phi_end"] - t >= dphi)  # the rest: censored by the run's end
    observed = float(np.sum(gap[seen] <= dphi))
    return observed, float(np.sum(seen)) * (1 - math.exp(-rate_between(run, since) * dphi))


def triggering_ratio(dphi, since):
    def ratio(runs):
        observed, expected = np.sum([triggering_counts(r, dphi, since) for r in runs], axis=0)
        return observed / expected if expected > 0 else math.nan
    return ratio


def minimum_image(s):
    return s - np.round(s)


def box_at(run, steps):
    return np.interp(steps, run["step"], run["box_length"])


def centres(run):
    """Fractional centres (n x 3) and radii of gyration over L of the events with participants.
    The detector measured a centre in the box of the event's last row (src/events.cpp), so
    that row's L makes it fractional; the box changes by far less than a part in 1e3 over an event."""
    e = run["events"]
    moved = e["participants"] > 0
    L = box_at(run, e["end_step"][moved])
    return e["center"][moved] / L[:, None], e["radius_of_gyration"][moved] / L


def pair_distances(s, i, j):
    return np.linalg.norm(minimum_image(s[j] - s[i]), axis=1)


def consecutive_pairs(run):
    n = len(centres(run)[0])
    return np.arange(n - 1), np.arange(1, n)


def all_pairs(run):
    return np.triu_indices(len(centres(run)[0]), k=1)


def distances(run, pairs):
    s, _ = centres(run)
    return pair_distances(s, *pairs(run))


def overlapping(run, pairs):
    """1 where two events lie closer than the sum of their radii of gyration."""
    s, rg = centres(run)
    i, j = pairs(run)
    return (pair_distances(s, i, j) < rg[i] + rg[j]).astype(float)


def uniform_distances(rng, n=200000):
    """Minimum-image distances, over L, of pairs of uniform random points in a periodic box."""
    return np.linalg.norm(minimum_image(rng.random((n, 3)) - rng.random((n, 3))), axis=1)


# ---------------------------------------------------------------- one group


def with_ci(runs, statistic, args, rng):
    value, lo, hi = bootstrap_ci(runs, statistic, args.bootstrap, rng)
    return {"value": value, "ci_low": lo, "ci_high": hi}


def size_stats(runs, args, rng):
    out = {}
    for name, of in size_measures().items():
        values = pooled(runs, of)
        out[name] = with_ci(runs, mean_of(of), args, rng) | {"median": float(np.median(values)) if len(values) else math.nan}
    return out


def by_decade(runs):
    """Events and their mean participant fraction per decade of phi - phi_J."""
    x = pooled(runs, lambda r: r["events"]["phi_start"] - r["phi_J"])
    fraction = pooled(runs, lambda r: r["events"]["participant_fraction"])
    decade = np.floor(np.log10(np.maximum(x, 1e-300)))
    return [{"phi_minus_phi_J_decade": int(k), "events": int(np.sum(decade == k)),
             "mean_participant_fraction": float(np.mean(fraction[decade == k]))}
            for k in np.unique(decade[x > 0])]


def waiting_stats(runs, since, args, rng):
    of = partial(waiting_strains, since=since)
    w = pooled(runs, of)
    if len(w) < 2 or np.mean(w) <= 0:
        return {"intervals": len(w)}
    ks = ks_exponential(w)
    return {"intervals": len(w), "mean": float(np.mean(w)),
            "cv": with_ci(runs, lambda rs: coefficient_of_variation(pooled(rs, of)), args, rng),
            "ks_distance": ks, "ks_p_value": ks_p_value(ks, len(w), min(args.bootstrap, 1000), rng)}


def triggering_stats(runs, mean_wait, since, args, rng):
    rows = []
    for fraction in WINDOWS:
        dphi = fraction * mean_wait
        observed, expected = np.sum([triggering_counts(r, dphi, since) for r in runs], axis=0)
        rows.append({"window_over_mean_wait": fraction, "dphi": dphi, "observed": int(observed),
                     "expected": float(expected)} | with_ci(runs, triggering_ratio(dphi, since), args, rng))
    return rows


def distance_stats(runs, args, rng):
    consecutive = pooled(runs, lambda r: distances(r, consecutive_pairs))
    if len(consecutive) == 0:
        return {"pairs": 0}

    def ratio(rs):
        random = mean_or_nan(pooled(rs, lambda r: distances(r, all_pairs)))
        return mean_or_nan(pooled(rs, lambda r: distances(r, consecutive_pairs))) / random
    return {
        "pairs": len(consecutive),
        "mean_consecutive_over_L": float(np.mean(consecutive)),
        "mean_random_pair_over_L": float(np.mean(pooled(runs, lambda r: distances(r, all_pairs)))),
        "mean_uniform_over_L": float(np.mean(uniform_distances(rng))),
        "consecutive_over_random": with_ci(runs, ratio, args, rng),
        "consecutive_within_rg_sum": float(np.mean(pooled(runs, lambda r: overlapping(r, consecutive_pairs)))),
        "random_pair_within_rg_sum": float(np.mean(pooled(runs, lambda r: overlapping(r, all_pairs)))),
    }


def group_stats(key, runs, args, rng):
    events = sum(len(r["events"]["phi_start"]) for r in runs)
    out = {"group": {k: v for k, v in key}, "runs": [r["name"] for r in runs], "events": events,
           "truncated_skipped": sum(r["truncated_skipped"] for r in runs),
           "phi_J": [r["phi_J"] for r in runs], "phi_J_source": [r["phi_J_source"] for r in runs],
           "events_per_unit_phi": [rate(r) for r in runs]}
    out["rate_by_size"] = [{"least_participant_fraction": f, "events": count_at_least(runs, f)}
                           | with_ci(runs, pooled_rate(f), args, rng) for f in SIZE_CLASSES]
    if events == 0:
        return out
    out["sizes"] = size_stats(runs, args, rng)
    out["by_decade"] = by_decade(runs)
    # "waiting"/"triggering" from each event's start, "quiet_"... from its end.
    for since, prefix in zip(SINCE, ("", "quiet_")):
        waiting = out[prefix + "waiting"] = waiting_stats(runs, since, args, rng)
        if "mean" in waiting:
            out[prefix + "triggering"] = triggering_stats(runs, waiting["mean"], since, args, rng)
    out["distance"] = distance_stats(runs, args, rng)
    return out


# ---------------------------------------------------------------- output


def toml_value(v):
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, float) or isinstance(v, np.floating):
        v = float(v)
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    return str(int(v))


def toml_key(k):
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else toml_value(k)  # protocol.rate: one key, quoted


def toml_table(path, table, lines):
    """Scalars and arrays first, then sub-tables and arrays of tables (TOML's order)."""
    nested = {k: v for k, v in table.items() if isinstance(v, dict) or (isinstance(v, list) and v and isinstance(v[0], dict))}
    lines += [f"{toml_key(k)} = {toml_value(v)}" for k, v in table.items() if k not in nested]
    for k, v in nested.items():
        for item in v if isinstance(v, list) else [v]:
            lines += ["", f"[[{path}.{k}]]" if isinstance(v, list) else f"[{path}.{k}]"]
            toml_table(f"{path}.{k}", item, lines)


def write_toml(groups, path, notes):
    lines = [f"# tools/event_stats.py: {notes}"]
    for g in groups:
        lines += ["", "[[group]]"]
        toml_table("group", g, lines)
    path.write_text("\n".join(lines) + "\n")


def ci_text(s, spec=".3g"):
    return f"{s['value']:{spec}} [{s['ci_low']:{spec}}, {s['ci_high']:{spec}}]"


def rate_table(g):
    def name(f):
        return "all" if f == 0 else f"at least {f:.0%} of the particles"
    out = ["| events | per unit phi after phi_J [95% CI over seeds] | count |", "|---|---|---|"]
    return out + [f"| {name(r['least_participant_fraction'])} | {ci_text(r, '.4g')} | {r['events']} |"
                  for r in g["rate_by_size"]]


def size_table(g):
    out = ["| size | mean [95% CI over seeds] | median |", "|---|---|---|"]
    return out + [f"| {k} | {ci_text(s)} | {s['median']:.3g} |" for k, s in g["sizes"].items()]


def waiting_table(g):
    w, q = g["waiting"], g["quiet_waiting"]
    if "cv" not in w or "cv" not in q:
        return [f"{w['intervals']} waiting strains: too few for statistics"]

    def row(name, f):
        return f"| {name} | {f(w)} | {f(q)} |"
    out = ["| waiting strain | start to next start | end to next start (quiet) |", "|---|---|---|",
           row("intervals", lambda x: x["intervals"]), row("mean", lambda x: f"{x['mean']:.4g}"),
           row("CV [95% CI] (exponential: 1)", lambda x: ci_text(x["cv"])),
           row("KS distance to exponential (p)", lambda x: f"{x['ks_distance']:.3g} ({x['ks_p_value']:.3g})")]
    out += ["", "| dphi / mean wait | next within dphi of the start | Poisson expects | ratio [95% CI] "
            "| ratio from the end [95% CI] |", "|---|---|---|---|---|"]
    return out + [f"| {t['window_over_mean_wait']} | {t['observed']} | {t['expected']:.1f} | {ci_text(t)} | "
                  f"{ci_text(e)} |" for t, e in zip(g["triggering"], g["quiet_triggering"])]


def distance_table(d):
    return ["| centre distance / L | value |", "|---|---|",
            f"| consecutive events (mean) | {d['mean_consecutive_over_L']:.3f} |",
            f"| random pairs of the same run | {d['mean_random_pair_over_L']:.3f} |",
            f"| uniform random points | {d['mean_uniform_over_L']:.3f} |",
            f"| consecutive / random pairs [95% CI] | {ci_text(d['consecutive_over_random'])} |",
            f"| closer than Rg_i + Rg_j: consecutive, random pairs | "
            f"{d['consecutive_within_rg_sum']:.2f}, {d['random_pair_within_rg_sum']:.2f} |"]


def markdown(groups, notes):
    out = ["# Event statistics", "", notes, ""]
    for g in groups:
        name = ", ".join(f"{k} = {v}" for k, v in g["group"].items())
        out += [f"## {name}", "", f"{len(g['runs'])} runs, {g['events']} events after phi_J "
                f"({g['truncated_skipped']} truncated left out); phi_J "
                + ", ".join(f"{p:.5f}" for p in g["phi_J"]) + "; events per unit phi "
                + ", ".join(f"{x:.4g}" for x in g["events_per_unit_phi"]), ""]
        if g["events"] == 0:
            continue
        out += rate_table(g) + [""] + size_table(g) + [""] + waiting_table(g) + [""]
        if g["distance"]["pairs"]:
            out += distance_table(g["distance"]) + [""]
    return "\n".join(out)


def slug(group):
    return "_".join(f"{k.split('.')[-1]}-{v}" for k, v in group)


def draw_distributions(plt, runs, path):
    measures = size_measures()
    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    for ax, (name, of) in zip(axes.flat, measures.items()):
        ax.hist(pooled(runs, of), bins=30, color="C0")
        ax.set_xlabel(name.replace("_", " ") + (" (p <d>/k_n)" if name == "pressure_drop" else ""))
        ax.set_ylabel("events")
    x = pooled(runs, lambda r: r["events"]["phi_start"] - r["phi_J"])
    for ax, name in zip(axes.flat[4:], ("participant_fraction", "relative_pressure_drop")):
        y = pooled(runs, measures[name])
        ax.scatter(np.maximum(x, 1e-12), y, s=8)
        ax.set_xscale("log")
        ax.set_xlabel("phi - phi_J at the event's start")
        ax.set_ylabel(name.replace("_", " "))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def draw_waiting(plt, runs, stats, path):
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.5))
    for since, colour in zip(SINCE, ("C0", "C1")):
        w = np.sort(pooled(runs, partial(waiting_strains, since=since)))
        if len(w) == 0 or np.mean(w) <= 0:
            continue
        a.step(w, 1 - np.arange(len(w)) / len(w), where="post", color=colour, label=f"from each event's {since}")
        x = np.linspace(0, w[-1], 100)
        a.plot(x, np.exp(-x / np.mean(w)), "--", color=colour, label="exponential, same mean")
    a.set_yscale("log")
    a.set_xlabel("waiting strain to the next start (phi)")
    a.set_ylabel("fraction longer (CCDF)")
    a.legend()
    for key, label in (("triggering", "from the start"), ("quiet_triggering", "from the end")):
        t = stats.get(key, [])
        b.errorbar([r["window_over_mean_wait"] for r in t], [r["value"] for r in t], capsize=3, marker="o",
                   yerr=[[r["value"] - r["ci_low"] for r in t], [r["ci_high"] - r["value"] for r in t]],
                   label=label)
    b.axhline(1, color="k", ls="--", lw=1)
    b.set_xscale("log")
    b.set_xlabel("window dphi / mean waiting strain")
    b.set_ylabel("next event within dphi: observed / Poisson")
    b.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def draw_distances(plt, runs, rng, path):
    fig, ax = plt.subplots(figsize=(6, 4.5))
    bins = np.linspace(0, math.sqrt(3) / 2, 30)
    ax.hist(pooled(runs, lambda r: distances(r, consecutive_pairs)), bins=bins, density=True,
            alpha=0.6, label="consecutive events")
    ax.hist(pooled(runs, lambda r: distances(r, all_pairs)), bins=bins, density=True, histtype="step",
            lw=2, label="all pairs, same run")
    ax.hist(uniform_distances(rng), bins=bins, density=True, histtype="step", color="k", label="uniform points")
    ax.set_xlabel("distance between event centres / L (minimum image)")
    ax.set_ylabel("density")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def draw(groups, by_key, out, rng):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    for g, (key, runs) in zip(groups, by_key.items()):
        if g["events"] == 0:
            continue
        draw_distributions(plt, runs, out / f"{slug(key)}-distributions.png")
        if "triggering" in g:
            draw_waiting(plt, runs, g, out / f"{slug(key)}-waiting.png")
        if g["distance"]["pairs"]:
            draw_distances(plt, runs, rng, out / f"{slug(key)}-distances.png")


# ---------------------------------------------------------------- main


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("campaigns", nargs="+", metavar="DIR", help="campaign or run directories")
    parser.add_argument("--group-by", action="append", metavar="KEY",
                        help="profile key (protocol.rate) or series.h5 attribute; repeat for several "
                             "(default: rate_label and particles)")
    parser.add_argument("--out", type=Path, help="output directory (default DIR/event-stats of the first DIR)")
    parser.add_argument("--bootstrap", type=int, default=2000, help="bootstrap resamplings (default 2000)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the bootstrap (default 1)")
    parser.add_argument("--keep-truncated", action="store_true", help="count truncated events too")
    parser.add_argument("--window", nargs=2, type=float, default=(-math.inf, math.inf), metavar=("LO", "HI"),
                        help="only the events starting in [LO, HI), over the strain within it")
    parser.add_argument("--no-figures", action="store_true", help="write the summaries only")
    parser.add_argument("--finished", action="store_true",
                        help="only the runs that have finished (a summary.toml): a running one would count as a "
                             "seed with the events it has so far")
    args = parser.parse_args(argv)
    if not args.window[0] < args.window[1]:
        parser.error(f"--window {args.window[0]:g} {args.window[1]:g}: LO must lie below HI (as in --window 0.645 0.66)")
    try:
        dirs = [d for d in find_runs(args.campaigns) if not args.finished or (d / "summary.toml").is_file()]
        runs = [r for r in (load_run(d, args.keep_truncated, args.window) for d in dirs) if r]
        if not runs:
            raise StatsError("no run has a row of series yet")
        by_key = {}
        for r in runs:
            by_key.setdefault(group_of(r, args.group_by or DEFAULT_GROUP), []).append(r)
        if not any(len(r["events"]["phi_start"]) for r in runs):
            raise StatsError("no events after first jamming in any run of " + ", ".join(args.campaigns)
                             + ("" if args.keep_truncated else " (truncated ones left out: --keep-truncated)"))
    except StatsError as e:
        sys.exit(f"error: {e}")
    rng = np.random.default_rng(args.seed)
    groups = [group_stats(key, rs, args, rng) for key, rs in by_key.items()]
    out = args.out or Path(args.campaigns[0]) / "event-stats"
    out.mkdir(parents=True, exist_ok=True)
    window = "" if args.window[0] == -math.inf and args.window[1] == math.inf else \
        f" starting in phi [{args.window[0]:g}, {args.window[1]:g})"
    notes = (f"first-leg events from phi_J on{window}, {'with' if args.keep_truncated else 'without'} truncated ones; "
             f"95% intervals from {args.bootstrap} resamplings of the runs (seed {args.seed})")
    write_toml(groups, out / "summary.toml", notes)
    (out / "summary.md").write_text(markdown(groups, notes))
    if not args.no_figures:
        draw(groups, by_key, out, rng)
    print(markdown(groups, notes))
    print(f"wrote {out}/summary.toml, summary.md" + ("" if args.no_figures else " and figures"))


if __name__ == "__main__":
    main()
