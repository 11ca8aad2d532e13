#!/usr/bin/python3
"""Plot jamdem runs: pressure, energy ratio, coordination and bulk modulus against phi.

    tools/plot.py RUN [RUN ...] [--out DIR] [--zoom PHI_MIN PHI_MAX]

Each RUN is a directory holding the engine's series.h5 (possibly still being
written in SWMR mode). Every figure shows the full phi range and, when a zoom
window is known, a zoomed copy: the window is --zoom, or else phi_J-0.01 ..
phi_J+0.03 around the first phi where K = E_k/E_p drops below 1.
"""
import argparse
import sys
from pathlib import Path

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (after the backend is chosen)
import numpy as np  # noqa: E402

FIELDS = ("phi", "pressure", "energy_ratio", "affine_energy_ratio",
          "coordination", "coordination_nonrattler", "bulk_modulus")
K0_DEFAULT = 4e-7
REDUCED = r"\,\langle d\rangle/k_n$"  # suffix of the reduced-unit labels


def text_attr(attrs, name):
    """A string attribute as str ('' if absent); h5py may hand back bytes."""
    value = attrs.get(name, "")
    return value.decode() if isinstance(value, bytes) else str(value)


def open_series(path):
    """Open series.h5 for reading, in SWMR mode if the file allows it."""
    try:
        return h5py.File(path, "r", swmr=True)
    except (OSError, ValueError):
        return h5py.File(path, "r")


def load_run(run_dir):
    """Read the plotted series and the attributes they need from RUN/series.h5."""
    path = Path(run_dir) / "series.h5"
    if not path.is_file():
        sys.exit(f"error: {path} not found")
    with open_series(path) as f:
        group = f.get("series")
        data = {k: group[k][()] if group is not None else np.empty(0) for k in FIELDS}
        # A live writer appends the datasets one after another: keep whole rows.
        rows = min(len(v) for v in data.values())
        run = {k: v[:rows].astype(float) for k, v in data.items()}
        attrs = f.attrs
        run.update(rows=rows,
                   k_n=float(attrs["stiffness"]),
                   d=float(attrs["mean_diameter"]),
                   K0=float(attrs.get("K0", K0_DEFAULT)))
        name = Path(run_dir).resolve().name
        rate = text_attr(attrs, "rate_label")
        run["label"] = " ".join(filter(None, [name, rate, f"N={int(attrs['particles'])}"]))
    return run


def jamming_phi(run):
    """phi at the first row where K drops below 1 (None if it never does)."""
    K = run["energy_ratio"]
    drops = np.flatnonzero((K[:-1] >= 1) & (K[1:] < 1))
    return run["phi"][drops[0] + 1] if drops.size else None


def in_window(run, window):
    """The run's series restricted to phi in window (all rows if window is None)."""
    phi = run["phi"]
    keep = slice(None) if window is None else (phi >= window[0]) & (phi <= window[1])
    return {k: run[k][keep] for k in FIELDS}


def draw_pressure(ax, runs, window):
    """Reduced pressure p <d>/k_n against phi."""
    for run in runs:
        s = in_window(run, window)
        ax.plot(s["phi"], s["pressure"] * run["d"] / run["k_n"],
                color=run["color"], label=run["label"])
    ax.set_ylabel(r"$p" + REDUCED)


def draw_energy_ratio(ax, runs, window):
    """K (solid) and K_a (dashed) against phi, log scale, with reference lines at 1 and K0."""
    for run in runs:
        s = in_window(run, window)
        for key, style, label in (("energy_ratio", "-", run["label"]),
                                  ("affine_energy_ratio", "--", None)):
            K = s[key]
            K = np.where(np.isfinite(K) & (K > 0), K, np.nan)  # inf where E_p = 0
            ax.plot(s["phi"], K, style, color=run["color"], label=label)
    ax.axhline(1, color="k", ls=":", lw=0.8, label="K = 1")
    for K0 in sorted({run["K0"] for run in runs}):
        ax.axhline(K0, color="gray", ls="-.", lw=0.8, label=f"K0 = {K0:g}")
    ax.set_yscale("log")
    ax.set_ylabel(r"$K = E_k/E_p$ (solid), $K_a$ (dashed)")


def draw_coordination(ax, runs, window):
    """Non-rattler coordination C* (thick) and all-particle C (thin) against phi."""
    for run in runs:
        s = in_window(run, window)
        ax.plot(s["phi"], s["coordination_nonrattler"], color=run["color"], label=run["label"])
        ax.plot(s["phi"], s["coordination"], color=run["color"], lw=0.7, alpha=0.4)
    for z in (4, 5, 6):
        ax.axhline(z, color="gray", ls=":", lw=0.8)
    ax.set_ylabel(r"$C^*$ (thick), $C$ (thin)")


def draw_bulk_modulus(ax, runs, window):
    """Reduced bulk modulus B <d>/k_n against phi, as points where it was measured."""
    for run in runs:
        s = in_window(run, window)
        known = np.isfinite(s["bulk_modulus"])
        ax.plot(s["phi"][known], s["bulk_modulus"][known] * run["d"] / run["k_n"],
                "o", ms=3, color=run["color"], label=run["label"])
    ax.set_ylabel(r"$B" + REDUCED)


def save_figure(path, runs, panels, ncols):
    """Draw panels, a list of (draw function, phi window or None), in a grid."""
    nrows = -(-len(panels) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(5.5 * ncols, 4.2 * nrows), squeeze=False)
    for ax, (draw, window) in zip(axes.flat, panels):
        draw(ax, runs, window)
        ax.set_xlabel(r"packing fraction $\phi$")
        if window is not None:
            ax.set_xlim(window)
            ax.set_title(rf"zoom: $\phi \in [{window[0]:.3f}, {window[1]:.3f}]$", fontsize="medium")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)
    print(path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", metavar="RUN", help="run directory with series.h5")
    parser.add_argument("--out", help="output directory (default RUN/plots for one run, else ./plots)")
    parser.add_argument("--zoom", nargs=2, type=float, metavar=("PHI_MIN", "PHI_MAX"),
                        help="phi window of the zoomed views (default: around the first K < 1)")
    args = parser.parse_args()

    runs = []
    for run_dir in args.runs:
        run = load_run(run_dir)
        if run["rows"] < 2:
            print(f"note: {run_dir}: {run['rows']} row(s) in series.h5, nothing to plot yet")
            continue
        run["color"] = f"C{len(runs) % 10}"
        runs.append(run)
    if not runs:
        return

    if args.zoom:
        zoom = tuple(args.zoom)
    else:
        phi_J = [p for p in map(jamming_phi, runs) if p is not None]
        zoom = (min(phi_J) - 0.01, max(phi_J) + 0.03) if phi_J else None
        if zoom is None:
            print("note: K never drops below 1, no zoomed views")

    out = Path(args.out or (Path(args.runs[0]) / "plots" if len(args.runs) == 1 else "plots"))
    out.mkdir(parents=True, exist_ok=True)
    windows = [None] if zoom is None else [None, zoom]
    draws = {"pressure": draw_pressure, "energy_ratio": draw_energy_ratio,
             "coordination": draw_coordination, "bulk_modulus": draw_bulk_modulus}
    for name, draw in draws.items():
        save_figure(out / f"{name}.png", runs, [(draw, w) for w in windows], ncols=len(windows))
    # The main plot: the four quantities together, full range and zoomed.
    for window, name in zip(windows, ("overview", "overview_zoom")):
        save_figure(out / f"{name}.png", runs, [(d, window) for d in draws.values()], ncols=2)


if __name__ == "__main__":
    main()
