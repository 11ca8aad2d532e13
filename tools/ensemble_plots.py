"""Ensemble figures of a jamdem campaign (tools/plot.py CAMPAIGN draws them).

From CAMPAIGN/ensemble.toml (`jamdem campaign analyze`) and each member run's
series.h5, into CAMPAIGN/plots/ (or --out):

- ensemble.png, ensemble_zoom.png: per ensemble (runs that differ only by
  seed), p <d>/k_n, K = E_k/E_p with K_a, C* and B <d>/k_n against phi: the
  mean over seeds (for K, K_a and B the mean of log10) with a band of one
  standard error, from each seed's median in 200 phi bins; the zoom is around the mean phi_J;
- ensemble_events.png: the pooled distributions of event size (participant
  fraction), waiting strain (phi between events, with the exponential of the
  same mean that a memoryless process would give) and pressure drop;
- ensemble_observables.png: phi_J, C* at phi_J, the first state line's p0
  and events per unit phi, each seed's value and the mean with its standard
  error, per ensemble.

Several campaigns go into one set of figures (ensembles_of), each ensemble
named by its rate and size, so that one rate can be followed across sizes.
"""
import tomllib
import warnings
from pathlib import Path

import numpy as np

BINS = 200  # phi bins of the mean curves


def load_ensembles(campaign):
    path = Path(campaign) / "ensemble.toml"
    if not path.is_file():
        raise SystemExit(f"error: {path} not found: run `jamdem campaign analyze {campaign}` first")
    ensembles = tomllib.loads(path.read_text())["ensemble"]
    # Fastest rate first, whatever the campaign's order (one that gained
    # rates with `campaign run --add` lists them last); others as they come.
    return sorted(ensembles, key=lambda e: rate_rank(e["name"].split("_")[0].removeprefix("rate-")))


RATES = ["S", "XS", "XXS", "XXXS", "XXXXS"]


def rate_rank(label):
    return RATES.index(label) if label in RATES else len(RATES)


def ensembles_of(campaigns, identity, rate=None):
    """The ensembles with a finished run of several campaigns, fastest rate and
    smallest N first, each named "RATE, N = n" (identity(run_dir) gives a run's
    rate label and N); with `rate`, only those at that rate."""
    chosen, rates = [], set()
    for campaign in campaigns:
        for e in load_ensembles(campaign):
            if not e["runs"]:
                continue
            label, n = identity(e["runs"][0])
            rates.add(label)
            if rate is None or label == rate:
                chosen.append(((rate_rank(label), n), dict(e, name=f"{label}, N = {n}")))
    if rate is not None and not chosen:
        raise SystemExit(f"error: no ensemble at rate {rate} has a finished run in {', '.join(map(str, campaigns))}; "
                         f"theirs: {', '.join(sorted(rates, key=rate_rank)) or 'none'}")
    return [e for _, e in sorted(chosen, key=lambda c: c[0])]


def mean_band(curves, log):
    """Mean and standard error over seeds, bin by bin (NaNs left out)."""
    a = np.array(curves, dtype=float)
    if log:
        a = np.where(a > 0, np.log10(np.where(a > 0, a, 1.0)), np.nan)
    n = np.sum(np.isfinite(a), axis=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # bins where no seed, or one, has a value
        mean = np.nanmean(a, axis=0)
        sem = np.where(n > 1, np.nanstd(a, axis=0, ddof=1) / np.sqrt(np.maximum(n, 1)), 0.0)
    if log:
        return 10 ** mean, 10 ** (mean - sem), 10 ** (mean + sem)
    return mean, mean - sem, mean + sem


def binned(ensemble, load_run, quantities, window):
    """Each member's quantities as medians in phi bins common to all members
    (B and C* are undefined on many rows, so bins rather than interpolation)."""
    runs = [load_run(r) for r in ensemble["runs"]]
    runs = [r for r in runs if r["rows"] >= 2]
    if not runs:
        return None, {}
    lo = max(r["phi"].min() for r in runs)
    hi = min(r["phi"].max() for r in runs)
    if window is not None:
        lo, hi = max(lo, window[0]), min(hi, window[1])
    edges = np.linspace(lo, hi, BINS + 1)
    out = {}
    for name, of in quantities.items():
        out[name] = []
        for r in runs:
            values, which = of(r), np.digitize(r["phi"], edges) - 1
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # empty or all-NaN bins
                out[name].append([np.nanmedian(values[which == b]) if np.any(which == b) else np.nan
                                  for b in range(BINS)])
    return 0.5 * (edges[1:] + edges[:-1]), out


def draw_ensembles(plt, ensembles, load_run, out, window=None, name="ensemble.png"):
    quantities = {
        "p": lambda r: r["pressure"] * r["d"] / r["k_n"],
        "K": lambda r: r["energy_ratio"],
        "K_a": lambda r: r["affine_energy_ratio"],
        "C*": lambda r: r["coordination_nonrattler"],
        "B": lambda r: np.where(np.isfinite(r["bulk_modulus"]), r["bulk_modulus"] * r["d"] / r["k_n"], np.nan),
    }
    fig, axes = plt.subplots(2, 2, figsize=(11, 8), sharex=True)
    panels = [("p", axes[0, 0], False, r"$p\,\langle d\rangle/k_n$"), ("K", axes[0, 1], True, r"$K = E_k/E_p$"),
              ("C*", axes[1, 0], False, r"$C^*$"), ("B", axes[1, 1], True, r"$B\,\langle d\rangle/k_n$")]
    for k, e in enumerate(ensembles):
        grid, curves = binned(e, load_run, quantities, window)
        if grid is None:
            continue
        keep = slice(None)
        color = f"C{k % 10}"
        label = f"{e['name']} ({len(e['runs'])} seed{'s' * (len(e['runs']) != 1)})"
        for q, ax, log, ylabel in panels:
            mean, low, high = mean_band(curves[q], log)
            ax.plot(grid[keep], mean[keep], color=color, label=label)
            ax.fill_between(grid[keep], low[keep], high[keep], color=color, alpha=0.25, lw=0)
            ax.set_ylabel(ylabel)
            if log:
                ax.set_yscale("log")
        mean_Ka, _, _ = mean_band(curves["K_a"], True)
        axes[0, 1].plot(grid[keep], mean_Ka[keep], color=color, ls="--", lw=0.8)
    axes[0, 1].plot([], [], color="k", ls="--", lw=0.8, label=r"$K_a$ (affine)")
    for ax in axes[1]:
        ax.set_xlabel(r"$\phi$")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    axes[0, 1].legend(fontsize=8)
    fig.suptitle("mean over seeds, band: one standard error" + ("" if window is None else " (zoom)"))
    fig.tight_layout()
    fig.savefig(Path(out) / name)
    plt.close(fig)


def log_bins(values):
    v = np.asarray(values, dtype=float)
    v = v[v > 0]
    if v.size == 0:
        return None
    lo, hi = v.min(), v.max()
    count = int(np.clip(2 * np.sqrt(v.size), 5, 30))  # edges: fewer for a small pool
    return np.logspace(np.log10(lo) - 0.05, np.log10(hi) + 0.05, count) if hi > lo else np.array([lo / 1.1, hi * 1.1])


def draw_event_distributions(plt, ensembles, out):
    if not any(len(e["pooled"][key]) for e in ensembles for key in e["pooled"]):
        return False
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    titles = [("participant_fraction", "event size (participant fraction)"),
              ("waiting_strain", r"waiting strain $\Delta\phi$ between events"),
              ("pressure_drop_reduced", r"pressure drop $\Delta p\,\langle d\rangle/k_n$")]
    for k, e in enumerate(ensembles):
        color = f"C{k % 10}"
        for ax, (key, title) in zip(axes, titles):
            values = np.asarray(e["pooled"][key], dtype=float)
            bins = log_bins(values)
            if bins is None:
                continue
            density, edges = np.histogram(values[values > 0], bins=bins, density=True)
            centres = np.sqrt(edges[1:] * edges[:-1])
            ax.step(centres, density, where="mid", color=color, label=f"{e['name']} ({values.size})")
            if key == "waiting_strain" and values.size > 1:
                mean = values[values > 0].mean()
                ax.plot(centres, np.exp(-centres / mean) / mean, color=color, ls=":", lw=1)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_title(title, fontsize=10)
            ax.set_ylabel("probability density")
    axes[1].plot([], [], color="k", ls=":", label="exponential, same mean")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("pooled over seeds")
    fig.tight_layout()
    fig.savefig(Path(out) / "ensemble_events.png")
    plt.close(fig)
    return True


def draw_observables(plt, ensembles, out):
    keys = [("phi_J", r"$\phi_J$ ($K$ falls through 1)"), ("coordination_nonrattler_at_phi_J", r"$C^*$ at $\phi_J$"),
            ("p0_reduced", r"first state line $p_0\,\langle d\rangle/k_n$"),
            ("events_per_unit_phi", r"events per unit $\phi$")]
    fig, axes = plt.subplots(1, len(keys), figsize=(4 * len(keys), 4))
    x = np.arange(len(ensembles))
    for ax, (key, title) in zip(axes, keys):
        for k, e in enumerate(ensembles):
            s = e[key]
            values = np.asarray(s["values"], dtype=float)
            ax.plot(np.full(values.size, k), values, "o", color=f"C{k % 10}", alpha=0.4, ms=4)
            ax.errorbar([k], [s["mean"]], yerr=[s["sem"] if np.isfinite(s["sem"]) else 0], fmt="s",
                        color=f"C{k % 10}", capsize=4)
        ax.set_xticks(x, [e["name"] for e in ensembles], rotation=30, ha="right", fontsize=7)
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    fig.suptitle("per seed (dots), mean and standard error (squares)")
    fig.tight_layout()
    fig.savefig(Path(out) / "ensemble_observables.png")
    plt.close(fig)


def plot_ensembles(plt, ensembles, load_run, out):
    """Every ensemble figure of `ensembles` (those with a finished run) into `out`; returns their names."""
    Path(out).mkdir(parents=True, exist_ok=True)
    names = ["ensemble.png", "ensemble_observables.png"]
    draw_ensembles(plt, ensembles, load_run, out)
    phi_J = [e["phi_J"]["mean"] for e in ensembles if np.isfinite(e["phi_J"]["mean"])]
    if phi_J:
        draw_ensembles(plt, ensembles, load_run, out, (min(phi_J) - 0.01, max(phi_J) + 0.03), "ensemble_zoom.png")
        names.append("ensemble_zoom.png")
    if draw_event_distributions(plt, ensembles, out):
        names.append("ensemble_events.png")
    draw_observables(plt, ensembles, out)
    return names
