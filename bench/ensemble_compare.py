"""Ensembles of jamdem runs compared observable by observable: the statistics
that bench/speed-accuracy-ensemble and bench/strain-vs-growth share.

A campaign's finished runs (their summary.toml, series.h5 and log.txt) become
observables per run (observables_of); compare() groups the runs by a key of
their profile and sets each group's ensemble against a reference group's:
Welch's t (two ensembles) and the paired t (seed by seed), each as a
two-sided Student's p and the normal z of that p, and a two-sample
Kolmogorov-Smirnov test of the pooled event sizes.
"""
import math
import re
import tomllib
from pathlib import Path
from statistics import NormalDist

import h5py
import numpy as np


def interpolate_at(phi, values, level):
    """The value at phi = level, linearly between the rows around it (NaN outside)."""
    if len(phi) < 2 or level < phi[0] or level > phi[-1]:
        return math.nan
    return float(np.interp(level, phi, values))


def observables_of(run, levels):
    """One run's observables (dict name -> float), its event sizes and its speed."""
    profile = tomllib.loads((run / "profile.toml").read_text())
    summary = tomllib.loads((run / "summary.toml").read_text())
    d = profile["scene"]["mean_diameter"]
    k = profile["contact"]["stiffness"]
    with h5py.File(run / "series.h5", "r") as f:
        s = f["series"]
        phi = s["phi"][:]
        p = s["pressure"][:] * d / k
        c = s["coordination_nonrattler"][:]
        rattlers = s["rattler_fraction"][:]
        contact_time = float(f.attrs["contact_time"])
        ev = f["events"]
        ev_start = ev["phi_start"][:]
        sizes, truncated = ev["participant_fraction"][:], ev["truncated"][:]
    J = summary.get("jamming", {}).get("phi_J", math.nan)
    out = {}
    for level in levels["pressure"]:
        out[f"p at phi={level:g}"] = interpolate_at(phi, p, level)
    for level in levels["coordination"]:
        out[f"C* at phi={level:g}"] = interpolate_at(phi, c, level)
    out["phi_J (K=1)"] = J
    out["phi_J (C*=6)"] = summary.get("jamming", {}).get("phi_isostatic", math.nan)
    lines = summary.get("state_line", [])
    out["first state line p0"] = lines[0]["p0_reduced"] if lines else math.nan
    # B and the quiet K/K_a baseline as `jamdem analyze` gives them: medians
    # over the elastic rows of a decade of phi - phi_J (both depend on it).
    decades = {d["phi_minus_phi_J_decade"]: d for d in summary.get("K_baseline", [])}
    for decade in (-3, -2):
        d = decades.get(decade, {})
        K_over_Ka = d.get("median_K_over_K_a", math.nan)
        out[f"log10 quiet K/K_a, phi-phi_J in 1e{decade}"] = math.log10(K_over_Ka) if K_over_Ka > 0 else math.nan
    out["B (median, elastic rows, phi-phi_J in 1e-2)"] = decades.get(-2, {}).get("median_B_reduced", math.nan)
    complete = truncated == 0
    span = phi[-1] - J
    out["events per unit phi"] = float(np.sum(complete & (ev_start > J))) / span if span > 0 else math.nan
    out[f"rattler fraction at phi={levels['rattlers']:g}"] = interpolate_at(phi, rattlers, levels["rattlers"])
    log = (run / "log.txt").read_text()
    speeds = [float(x) for x in re.findall(r"done: .* ([0-9.e+]+) particle-steps/s", log)]
    return {
        "dt_over_tc": profile["numerics"]["dt_over_tc"],
        "driving": profile["protocol"].get("driving", "strain"),
        "contact_time": contact_time,
        "seed": profile["scene"]["seed"],
        "observables": out,
        "event_sizes": sizes[complete].tolist(),
        "particle_steps_per_s": speeds[-1] if speeds else math.nan,
    }


def student_t_sf(t, dof):
    """P(T > t) for Student's t with `dof` degrees of freedom (t >= 0), by
    the regularized incomplete beta function I_x(dof/2, 1/2)/2."""
    if t == 0:
        return 0.5
    x = dof / (dof + t * t)
    if x >= 1:  # t so small that t^2 vanishes against dof: P = 1/2 to rounding
        return 0.5
    if x <= 0:  # t so large that dof vanishes against t^2
        return 0.0
    a, b = dof / 2, 0.5
    # Lentz's continued fraction for I_x(a, b) (x < (a+1)/(a+b+2) here, or swap).
    def betacf(a, b, x):
        c, d = 1.0, 1 - (a + b) * x / (a + 1)
        d = 1 / (d if abs(d) > 1e-300 else 1e-300)
        h = d
        for m in range(1, 300):
            for num in (m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
                        -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))):
                d = 1 + num * d
                d = 1 / (d if abs(d) > 1e-300 else 1e-300)
                c = 1 + num / c
                c = c if abs(c) > 1e-300 else 1e-300
                h *= d * c
        return h
    front = math.exp(math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x))
    if x < (a + 1) / (a + b + 2):
        ix = front * betacf(a, b, x) / a
    else:
        ix = 1 - front * betacf(b, a, 1 - x) / b
    return ix / 2


def two_sided(t, dof):
    """Two-sided p of a t statistic, and the normal z of the same p (signed)."""
    if not (math.isfinite(t) and dof > 0):
        return math.nan, math.nan
    p = min(1.0, 2 * student_t_sf(abs(t), dof))
    z = -NormalDist().inv_cdf(max(p, 1e-300) / 2) if p < 1 else 0.0  # the lower tail: 1 - p/2 rounds to 1
    return p, math.copysign(z, t)


def ks_two_sample(a, b):
    """Kolmogorov-Smirnov statistic and asymptotic p-value of two samples."""
    a, b = np.sort(a), np.sort(b)
    if a.size == 0 or b.size == 0:
        return math.nan, math.nan
    grid = np.concatenate([a, b])
    D = np.max(np.abs(np.searchsorted(a, grid, "right") / a.size - np.searchsorted(b, grid, "right") / b.size))
    n = a.size * b.size / (a.size + b.size)
    lam = (math.sqrt(n) + 0.12 + 0.11 / math.sqrt(n)) * D
    if lam < 0.3:  # the series below does not converge there; Q(lam) = 1 to 1e-8
        return float(D), 1.0
    p = 2 * sum((-1) ** (j - 1) * math.exp(-2 * j * j * lam * lam) for j in range(1, 101))
    return float(D), float(min(1.0, max(0.0, p)))


def compare(runs, key="dt_over_tc", reference=None):
    """Per value of `key` (an ensemble over seeds): per observable mean, se,
    scatter, z (unpaired and paired) and shift against the ensemble of
    `reference` (default: the smallest value)."""
    by_dt = {}
    for r in runs:
        by_dt.setdefault(r[key], {})[r["seed"]] = r
    ref_dt = min(by_dt) if reference is None else reference
    ref = by_dt[ref_dt]
    names = list(next(iter(ref.values()))["observables"])
    rows = []
    for dt in sorted(by_dt, reverse=True):
        members = by_dt[dt]
        row = {key: dt, "seeds": len(members), "observables": {}}
        for name in names:
            x = np.array([members[s]["observables"][name] for s in sorted(members)])
            x0 = np.array([ref[s]["observables"][name] for s in sorted(ref)])
            x, x0 = x[np.isfinite(x)], x0[np.isfinite(x0)]
            paired = np.array([members[s]["observables"][name] - ref[s]["observables"][name]
                               for s in sorted(members) if s in ref])
            paired = paired[np.isfinite(paired)]
            se = x.std(ddof=1) / math.sqrt(x.size) if x.size > 1 else math.nan
            se0 = x0.std(ddof=1) / math.sqrt(x0.size) if x0.size > 1 else math.nan
            combined = math.hypot(se, se0)
            sep = paired.std(ddof=1) / math.sqrt(paired.size) if paired.size > 1 else math.nan
            welch_dof = combined ** 4 / (se ** 4 / (x.size - 1) + se0 ** 4 / (x0.size - 1)) if combined > 0 else 0
            p_unpaired, z = two_sided((x.mean() - x0.mean()) / combined, welch_dof) if combined > 0 else (1.0, 0.0)
            p_paired, z_paired = two_sided(paired.mean() / sep, paired.size - 1) if sep > 0 else (1.0, 0.0)
            if name.startswith("log10"):  # shifts and scatter of the quantity itself, a factor
                shift = 10 ** (x.mean() - x0.mean()) - 1 if x.size and x0.size else math.nan
                scatter = 10 ** x.std(ddof=1) - 1 if x.size > 1 else math.nan
            else:
                shift = x.mean() / x0.mean() - 1 if x.size and x0.size and x0.mean() != 0 else math.nan
                scatter = x.std(ddof=1) / abs(x.mean()) if x.size > 1 else math.nan
            row["observables"][name] = {
                "mean": float(x.mean()) if x.size else math.nan,
                "se": se,
                "scatter": float(x.std(ddof=1)) if x.size > 1 else math.nan,
                "z": float(z), "p": float(p_unpaired),
                "z_paired": float(z_paired), "p_paired": float(p_paired),
                "relative_shift": float(shift),
                "relative_scatter": float(scatter),
            }
        pool = np.concatenate([np.array(m["event_sizes"]) for m in members.values()])
        pool0 = np.concatenate([np.array(m["event_sizes"]) for m in ref.values()])
        row["event_sizes_ks"] = dict(zip(("D", "p"), ks_two_sample(pool, pool0)))
        row["events_pooled"] = int(pool.size)
        for statistic, kind in (("p", "worst"), ("p_paired", "worst_paired")):
            ps = {n: o[statistic] for n, o in row["observables"].items() if math.isfinite(o[statistic])}
            worst = min(ps, key=ps.get)
            row[kind] = {"observable": worst, "p": ps[worst],
                         "z": row["observables"][worst]["z" if statistic == "p" else "z_paired"]}
        row["bonferroni"] = 0.05 / len(names)
        row["passes"] = bool(row["worst"]["p"] >= row["bonferroni"] and row["worst_paired"]["p"] >= row["bonferroni"]
                             and not row["event_sizes_ks"]["p"] < row["bonferroni"])
        speeds = [m["particle_steps_per_s"] for m in members.values() if math.isfinite(m["particle_steps_per_s"])]
        row["campaign_particle_steps_per_s"] = float(np.median(speeds)) if speeds else math.nan
        row["contact_time"] = next(iter(members.values()))["contact_time"]  # the projection's scene has the same
        rows.append(row)
    return rows


def load_campaign(path, levels):
    runs = sorted(p for p in (Path(path) / "runs").iterdir() if (p / "summary.toml").is_file())
    if not runs:
        raise SystemExit(f"error: no finished run (with summary.toml) in {path}/runs: run the campaign first")
    return [observables_of(r, levels) for r in runs]
