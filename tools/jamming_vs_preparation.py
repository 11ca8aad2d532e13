#!/usr/bin/python3
"""First jamming against the preparation rate, over seeds (issue 19, point 2).

    tools/jamming_vs_preparation.py CAMPAIGN_DIR [--out DIR] [--target 0.641] [--tolerance 0.001]

Reads every finished run of the campaign (CAMPAIGN_DIR/runs/<name>/ with a
summary.toml; plans/preparation-rates.toml makes one), groups the runs by
protocol.prepare_rate and scene.particles (from each run's resolved
profile.toml) and gives, per group, the mean and standard error over the
seeds of three jamming points of the first leg:

- phi_J (K): where K = E_k/E_p first falls through 1 (summary.toml's
  [jamming] phi_J, as `jamdem analyze` takes it);
- phi_J (p): from where the pressure stays above `--pressure` (1e-4) in
  p <d>/k_n to the end of the leg (the first row after the last one at or
  below it);
- phi (C* = 6): where the non-rattlers first become isostatic
  (summary.toml's phi_isostatic).

Writes OUT/jamming-vs-preparation.md (the table, and which preparation
rates put phi_J (K) within --tolerance of --target, the paper's
0.641 +- 0.001, at every N) and OUT/jamming-vs-preparation.png (default OUT:
CAMPAIGN_DIR/jamming-vs-preparation/).
"""
import argparse
import math
import sys
import tomllib
from pathlib import Path

import h5py
import numpy as np

CRITERIA = ("phi_J (K)", "phi_J (p)", "phi (C* = 6)")


def pressure_jamming(phi, p_reduced, threshold):
    """The first phi from which p stays above threshold to the end (NaN if it never does)."""
    low = np.nonzero(~(p_reduced > threshold))[0]
    if len(low) == 0:
        return float(phi[0])
    return float(phi[low[-1] + 1]) if low[-1] + 1 < len(phi) else math.nan


def load_run(run, threshold):
    """(prepare_rate, N, {criterion: phi}) of a finished run, or None."""
    summary_path = run / "summary.toml"
    if not summary_path.is_file():
        return None
    jamming = tomllib.loads(summary_path.read_text()).get("jamming", {})
    profile = tomllib.loads((run / "profile.toml").read_text())
    with h5py.File(run / "series.h5", "r") as f:
        s = f["series"]
        reduced = float(f.attrs["mean_diameter"]) / float(f.attrs["stiffness"])
        first = s["leg"][:] == 0 if "leg" in s else slice(None)
        phi, p = s["phi"][:][first], s["pressure"][:][first] * reduced
    values = {"phi_J (K)": float(jamming.get("phi_J", math.nan)),
              "phi_J (p)": pressure_jamming(phi, p, threshold),
              "phi (C* = 6)": float(jamming.get("phi_isostatic", math.nan))}
    return float(profile["protocol"]["prepare_rate"]), int(profile["scene"]["particles"]), values


def mean_se(x):
    x = np.array([v for v in x if math.isfinite(v)])
    if len(x) == 0:
        return math.nan, math.nan, 0
    return float(np.mean(x)), float(np.std(x, ddof=1) / math.sqrt(len(x))) if len(x) > 1 else math.nan, len(x)


def groups_of(campaign, threshold):
    runs = sorted(p for p in (campaign / "runs").iterdir() if p.is_dir()) if (campaign / "runs").is_dir() else []
    groups, skipped = {}, 0
    for run in runs:
        r = load_run(run, threshold)
        if r is None:
            skipped += 1
            continue
        rate, n, values = r
        groups.setdefault((rate, n), []).append(values)
    if not groups:
        raise SystemExit(f"error: {campaign} holds no finished run (runs/<name>/summary.toml): "
                         "run or continue the campaign first")
    return groups, skipped


def table(groups, skipped, target, tolerance):
    out = ["| prepare_rate | N | seeds | " + " | ".join(f"{c} (mean ± se)" for c in CRITERIA) + " |",
           "|---:|---:|---:|" + "---:|" * len(CRITERIA)]
    stats = {}
    for (rate, n) in sorted(groups, key=lambda k: (-abs(k[0]), k[1])):
        row = stats[(rate, n)] = {c: mean_se([v[c] for v in groups[(rate, n)]]) for c in CRITERIA}
        cells = [f"{m:.5f} ± {se:.5f}" if math.isfinite(se) else f"{m:.5f}" for m, se, _ in row.values()]
        out.append(f"| {rate:g} | {n} | {len(groups[(rate, n)])} | " + " | ".join(cells) + " |")
    sizes = sorted({n for _, n in groups})
    matching = [rate for rate in sorted({r for r, _ in groups}, key=abs)
                if all((rate, n) in stats and abs(stats[(rate, n)]["phi_J (K)"][0] - target) <= tolerance
                       for n in sizes)]
    out += ["", f"Preparation rates whose phi_J (K) is within {tolerance:g} of {target:g} at every N "
            f"({', '.join(map(str, sizes))}): " + (", ".join(f"{r:g}" for r in matching) if matching else "none"),
            f"({skipped} runs not finished, left out.)"]
    return "\n".join(out) + "\n", stats


def draw(stats, target, tolerance, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.5))
    markers = dict(zip(CRITERIA, "osD"))
    for k, n in enumerate(sorted({n for _, n in stats})):
        rates = sorted((r for r, m in stats if m == n), key=abs)
        for c in CRITERIA:
            y = np.array([stats[(r, n)][c][0] for r in rates])
            e = np.array([stats[(r, n)][c][1] for r in rates])
            ax.errorbar(np.abs(rates), y, yerr=np.nan_to_num(e), marker=markers[c], color=f"C{k}", capsize=3,
                        ls="-" if c == CRITERIA[0] else ":", label=f"N = {n}, {c}")
    ax.axhspan(target - tolerance, target + tolerance, color="0.8", label=f"paper: {target:g} ± {tolerance:g}")
    ax.set_xscale("log")
    ax.set_xlabel(r"preparation rate $|\dot\varepsilon_v|$ (profile units)")
    ax.set_ylabel(r"$\phi$")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("First jamming against the preparation rate (mean ± se over seeds)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("campaign", type=Path)
    ap.add_argument("--out", type=Path)
    ap.add_argument("--target", type=float, default=0.641)
    ap.add_argument("--tolerance", type=float, default=0.001)
    ap.add_argument("--pressure", type=float, default=1e-4, help="p <d>/k_n threshold of phi_J (p)")
    a = ap.parse_args(argv)
    groups, skipped = groups_of(a.campaign, a.pressure)
    text, stats = table(groups, skipped, a.target, a.tolerance)
    out = a.out or a.campaign / "jamming-vs-preparation"
    out.mkdir(parents=True, exist_ok=True)
    (out / "jamming-vs-preparation.md").write_text(text)
    draw(stats, a.target, a.tolerance, out / "jamming-vs-preparation.png")
    print(text + f"wrote {out}/jamming-vs-preparation.md and .png")


if __name__ == "__main__":
    sys.exit(main())
