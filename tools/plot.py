#!/usr/bin/python3
"""Plot jamdem runs: pressure, energy ratio, coordination and bulk modulus against phi.

    tools/plot.py RUN [RUN ...] [--out DIR] [--zoom PHI_MIN PHI_MAX] [--event K] [--dpi DPI] [--dump-data]
    tools/plot.py CAMPAIGN [CAMPAIGN ...] [--rate LABEL] [--out DIR] [--dpi DPI]

A CAMPAIGN (a directory of `jamdem campaign run`, holding campaign.toml)
gets its ensemble figures instead (tools/ensemble_plots.py), in CAMPAIGN/plots.
Several campaigns share one set of figures (in --out, default ./plots), each
ensemble named by its rate and N; --rate keeps those at one rate, for
example the sizes of XXS: tools/plot.py N1000 N3375 LARGE --rate XXS.

Each RUN is a directory holding the engine's series.h5 (possibly still being
written in SWMR mode). Every figure shows the full phi range and, when a zoom
window is known, a zoomed copy: the window is --zoom, or else phi_J-0.01 ..
phi_J+0.03 around the first phi where K = E_k/E_p drops below 1.

The events of the catalogue (/events, absent from older files) are shaded in
the pressure and energy-ratio panels, and summarised in events.png. Where the
run kept snapshots around its events (RUN/snapshots/), event_field.png (or
event_field_<run>.png for several runs) shows the non-affine displacement
field of the largest event, or of --event K: a slab through the event's
centre and the projection of the whole box.

A run of several protocol legs (series/leg) also gets cycles.png: p and C*
against phi as loops, each leg in its own colour (loading solid, unloading
dashed, holds as dots), with phi_J of each loading leg marked.

--dump-data also writes NAME.json beside each run figure: every panel's
title, axes limits and plotted lines, so that a test can check the figures
against the series (tests/check_outputs.py).
"""
import json
import argparse
import sys
import tomllib
from pathlib import Path

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (after the backend is chosen)
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import ensemble_plots  # noqa: E402 (beside this script)
from analysis_io import rate_group, text  # noqa: E402

FIELDS = ("phi", "pressure", "energy_ratio", "affine_energy_ratio",
          "coordination", "coordination_nonrattler", "bulk_modulus")
EVENT_FIELDS = ("phi_start", "phi_end", "pressure_before", "pressure_after",
                "participant_fraction", "radius_of_gyration", "participants")
SNAPSHOT_FIELDS = ("snapshot_before", "snapshot_after")
K0_DEFAULT = 4e-7
REDUCED = r"\,\langle d\rangle/k_n$"  # suffix of the reduced-unit labels
DUMP_DATA = False  # --dump-data


def open_series(path):
    """Open series.h5 for reading, in SWMR mode if the file allows it."""
    try:
        return h5py.File(path, "r", swmr=True)
    except (OSError, ValueError):
        return h5py.File(path, "r")


def read_table(f, name, fields):
    """The fields of group name as float arrays (empty where the group is absent)."""
    group = f.get(name)
    data = {k: group[k][()] if group is not None else np.empty(0) for k in fields}
    # A live writer appends the datasets one after another: keep whole rows.
    rows = min(len(v) for v in data.values())
    return {k: v[:rows].astype(float) for k, v in data.items()}


def displacement_threshold(attrs):
    """The events' participant threshold in length units, from the resolved profile."""
    try:
        profile = tomllib.loads(text(attrs.get("profile", "")))
        return profile["events"]["displacement"] * profile["scene"]["mean_diameter"]
    except (tomllib.TOMLDecodeError, KeyError):
        return None


def load_run(run_dir):
    """Read the plotted series, events and the attributes they need from RUN/series.h5."""
    path = Path(run_dir) / "series.h5"
    if not path.is_file():
        sys.exit(f"error: {path} not found")
    with open_series(path) as f:
        run = read_table(f, "series", FIELDS)
        attrs = f.attrs
        events = read_table(f, "events", EVENT_FIELDS)
        if "events" in f and all(k in f["events"] for k in SNAPSHOT_FIELDS):
            events.update(read_table(f, "events", SNAPSHOT_FIELDS))
        legs = f["series"]["leg"][()] if "series" in f and "leg" in f["series"] else np.zeros(0)
        run["leg"] = legs[:len(run["phi"])] if len(legs) >= len(run["phi"]) else np.zeros(len(run["phi"]))
        run["strain_rate"] = f["series"]["strain_rate"][()][:len(run["phi"])] if "series" in f else np.zeros(0)
        run.update(rows=len(run["phi"]),
                   events=events,
                   dir=Path(run_dir),
                   displacement_threshold=displacement_threshold(attrs),
                   k_n=float(attrs["stiffness"]),
                   d=float(attrs["mean_diameter"]),
                   K0=float(attrs.get("K0", K0_DEFAULT)))
        name = Path(run_dir).resolve().name
        # a quasi-static run has no rate: it is the rate -> 0 limit
        run["label"] = " ".join(filter(None, [name, rate_group(attrs), f"N={int(attrs['particles'])}"]))
    return run


def run_identity(run_dir):
    """A run's rate label and N, from its series.h5 attributes."""
    with open_series(Path(run_dir) / "series.h5") as f:
        return rate_group(f.attrs), int(f.attrs["particles"])


def event_count(run):
    return len(run["events"]["phi_start"])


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


def shade_events(ax, run):
    """Shade each event's [phi_start, phi_end] lightly in the run's colour."""
    events = run["events"]
    for lo, hi in zip(events["phi_start"], events["phi_end"]):
        ax.axvspan(lo, hi, color=run["color"], alpha=0.15, lw=0)


def draw_pressure(ax, runs, window):
    """Reduced pressure p <d>/k_n against phi, events shaded."""
    for run in runs:
        shade_events(ax, run)
        s = in_window(run, window)
        ax.plot(s["phi"], s["pressure"] * run["d"] / run["k_n"],
                color=run["color"], label=run["label"])
    ax.set_ylabel(r"$p" + REDUCED)


def draw_energy_ratio(ax, runs, window):
    """K (solid) and K_a (dashed) against phi, log scale, with reference lines at 1 and K0,
    events shaded."""
    for run in runs:
        shade_events(ax, run)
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


def leg_count(run):
    return int(run["leg"].max()) + 1 if len(run["leg"]) else 1


def save_cycles_figure(path, run):
    """p and C* against phi, a line per leg: the loops of a cyclic protocol."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), squeeze=False)
    colours = plt.get_cmap("viridis")
    n = leg_count(run)
    for ax, key, scale, label in ((axes[0][0], "pressure", run["d"] / run["k_n"], r"$p" + REDUCED),
                                  (axes[0][1], "coordination_nonrattler", 1.0, r"$C^*$")):
        for leg in range(n):
            rows = run["leg"] == leg
            if not rows.any():
                continue
            rate = run["strain_rate"][rows][0]
            kind = "loading" if rate < 0 else "unloading" if rate > 0 else "hold"
            style = {"loading": "-", "unloading": "--", "hold": "o"}[kind]
            ax.plot(run["phi"][rows], run[key][rows] * scale, style, ms=3,
                    color=colours(leg / max(n - 1, 1)), label=f"leg {leg} ({kind})")
            phi_J = jamming_phi({"energy_ratio": run["energy_ratio"][rows], "phi": run["phi"][rows]})
            if kind == "loading" and phi_J is not None:
                ax.axvline(phi_J, color=colours(leg / max(n - 1, 1)), ls=":", lw=0.8)
        ax.set_xlabel(r"packing fraction $\phi$")
        ax.set_ylabel(label)
        ax.set_title(f"{run['label']}: {n} legs (dotted: phi_J of each loading)", fontsize="medium")
        decorate(ax)
    write_figure(fig, path)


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
        decorate(ax)
    write_figure(fig, path)


def decorate(ax):
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize="small")


def figure_data(fig):
    """What each panel of fig shows: title, limits, and its lines' data (masked values as NaN)."""
    def values(a):
        return [float(v) for v in np.ma.filled(np.ma.asarray(a, dtype=float), np.nan)]
    return {"axes": [{"title": ax.get_title(), "xlim": list(ax.get_xlim()), "ylim": list(ax.get_ylim()),
                      "lines": [{"label": line.get_label(), "x": values(line.get_xdata()),
                                 "y": values(line.get_ydata())} for line in ax.get_lines()]}
                     for ax in fig.axes if ax.get_label() != "<colorbar>"]}


def write_figure(fig, path):
    fig.tight_layout()
    fig.savefig(path)  # at --dpi (matplotlib's savefig.dpi)
    if DUMP_DATA:
        Path(path).with_suffix(".json").write_text(json.dumps(figure_data(fig)))
    plt.close(fig)
    print(path)


def event_values(run):
    """What events.png shows of one run's catalogue, in reduced units."""
    events = run["events"]
    return {"fraction": events["participant_fraction"],
            # The engine appends events as they end, one at a time: k+1 follows k.
            "gap": events["phi_start"][1:] - events["phi_end"][:-1],
            "drop": (events["pressure_after"] - events["pressure_before"]) * run["d"] / run["k_n"],
            "gyration": events["radius_of_gyration"] / run["d"]}


def spans_decades(x):
    """Whether the positive values of x span more than a decade."""
    positive = x[x > 0]
    return positive.size > 0 and positive.max() > 10 * positive.min()


def for_each_run(ax, runs, samples, draw):
    """draw(run, sample) for each run with a non-empty sample; the others get a note."""
    for run, sample in zip(runs, samples):
        if len(sample):
            draw(run, sample)
        else:
            note = "no events" if event_count(run) == 0 else "one event, no interval"
            # A legend entry without a marker, so that loc="best" keeps it off the data too.
            ax.plot([], [], ls="none", label=f"{run['label']}: {note}")


def histogram_bins(x, log):
    """numpy's 'auto' bins for x, on log10(x > 0) if log. A single distinct value gets one
    bin 20% wide instead of numpy's +-0.5, which would dwarf a phi interval."""
    if log:
        return 10 ** histogram_bins(np.log10(x[x > 0]), log=False)
    if len(np.unique(x)) != 1:
        return np.histogram_bin_edges(x, "auto")
    half = 0.1 * abs(x[0]) or 0.5
    return x[0] + np.array([-half, half])


def draw_histogram(ax, runs, samples, log):
    """Step histograms of samples (one per run) on shared bins, log-spaced if log."""
    bins = histogram_bins(np.concatenate(samples), log)
    if log:
        ax.set_xscale("log")
    for_each_run(ax, runs, samples, lambda run, sample: ax.hist(
        sample, bins=bins, histtype="step", color=run["color"], label=run["label"]))
    ax.set_ylim(0, 1.4 * ax.get_ylim()[1])  # headroom for the legend
    ax.set_ylabel("events")


def draw_against_fraction(ax, runs, values, key, log):
    """values[key] against the participant fraction, one marker per event."""
    pairs = [np.column_stack((v["fraction"], v[key])) for v in values]
    for_each_run(ax, runs, pairs, lambda run, xy: ax.plot(
        *xy.T, "o", ms=4, color=run["color"], label=run["label"]))
    if log:
        ax.set_xscale("log", nonpositive="mask")
    ax.set_xlabel("participant fraction")


def save_events_figure(path, runs):
    """events.png: histograms of the participant fraction and of the phi interval between
    consecutive events; pressure drop and radius of gyration against the fraction."""
    values = [event_values(run) for run in runs]
    fractions = [v["fraction"] for v in values]
    log = spans_decades(np.concatenate(fractions))
    if log and any(np.any(f <= 0) for f in fractions):
        print("note: events with participant fraction 0 are off the log axes of events.png")
    fig, axes = plt.subplots(2, 2, figsize=(11, 8.4))
    (ax_fraction, ax_gap), (ax_drop, ax_gyration) = axes
    draw_histogram(ax_fraction, runs, fractions, log)
    ax_fraction.set_xlabel("participant fraction")
    draw_histogram(ax_gap, runs, [v["gap"] for v in values], log=False)
    ax_gap.set_xlabel(r"$\phi$ interval between consecutive events")
    draw_against_fraction(ax_drop, runs, values, "drop", log)
    ax_drop.set_ylabel(r"$(p_\mathrm{after} - p_\mathrm{before})" + REDUCED)
    draw_against_fraction(ax_gyration, runs, values, "gyration", log)
    ax_gyration.set_ylabel(r"radius of gyration / $\langle d\rangle$")
    for ax in axes.flat:
        decorate(ax)
    write_figure(fig, path)


def read_snapshot(run, index):
    """The arrays and attributes of snapshot `index` of a run."""
    path = run["dir"] / "snapshots" / f"snapshot-{int(index):06d}.h5"
    with h5py.File(path, "r") as f:
        snap = {k: f[k][()] for k in ("position", "diameter", "nonaffine_displacement")}
        snap.update({k: f.attrs[k] for k in ("phi", "box_length", "step")})
    return snap


def chosen_event(run, wanted):
    """Index of the event to draw: `wanted`, else the one with most participants
    (None where the run kept no snapshots around its events)."""
    events = run["events"]
    if event_count(run) == 0 or "snapshot_after" not in events:
        return None
    if wanted is not None:
        if not 0 <= wanted < event_count(run):
            sys.exit(f"error: --event {wanted}: {run['dir']} has events 0 to {event_count(run) - 1}")
        k = wanted
    else:
        k = int(np.argmax(events["participants"]))
    return k if events["snapshot_after"][k] >= 0 else None


def draw_field(ax, snap, centre, d, threshold, slab):
    """Non-affine displacement, projected on (x, y), of the particles within slab/2 of
    the centre in z (all of them for slab None), the box shifted so the centre sits in
    the middle. Particles coloured by |u|; arrows are the in-plane components."""
    L = snap["box_length"]
    x = np.mod(snap["position"] - centre + L / 2, L)
    u = snap["nonaffine_displacement"]
    keep = np.ones(len(x), bool) if slab is None else np.abs(x[:, 2] - L / 2) < slab / 2
    magnitude = np.linalg.norm(u, axis=1) / d
    vmax = max(magnitude.max(), 1e-12)
    if slab is None:
        drawn = ax.scatter(x[keep, 0] / d, x[keep, 1] / d, c=magnitude[keep], s=6, cmap="viridis",
                           vmin=0, vmax=vmax)
    else:
        circles = [Circle((px / d, py / d), r / (2 * d)) for px, py, r in
                   zip(x[keep, 0], x[keep, 1], snap["diameter"][keep])]
        drawn = ax.add_collection(PatchCollection(circles, cmap="viridis", alpha=0.8))
        drawn.set_array(magnitude[keep])
        drawn.set_clim(0, vmax)
        ax.set_xlim(0, L / d)
        ax.set_ylim(0, L / d)
    # Arrows: the largest is two mean diameters long; the key states the scale.
    scale = 2 / vmax
    moved = keep & (magnitude > threshold / d)
    ax.quiver(x[moved, 0] / d, x[moved, 1] / d, u[moved, 0] / d, u[moved, 1] / d, angles="xy",
              scale_units="xy", scale=1 / scale, width=0.003, color="crimson")
    ax.set_aspect("equal")
    ax.set_xlabel(r"$x / \langle d\rangle$ (centred on the event)")
    ax.set_ylabel(r"$y / \langle d\rangle$")
    plt.colorbar(drawn, ax=ax, label=r"$|u_\mathrm{na}| / \langle d\rangle$")
    ax.plot([], [], ls="none", label=f"arrows: {scale:.3g} x |u| (in-plane), |u| > {threshold / d:.2g} <d>")


def save_field_figure(path, run, k):
    """event_field.png: the displacement field of event k, from its snapshots."""
    events = run["events"]
    snap = read_snapshot(run, events["snapshot_after"][k])
    d = run["d"]
    threshold = run["displacement_threshold"] or 0.1 * d
    L = snap["box_length"]
    moved = np.linalg.norm(snap["nonaffine_displacement"], axis=1) > threshold
    # The participants' centre by circular means, as the engine's catalogue has it.
    angles = 2 * np.pi * snap["position"][moved if moved.any() else slice(None)] / L
    centre = np.mod(np.arctan2(np.sin(angles).mean(0), np.cos(angles).mean(0)) * L / (2 * np.pi), L)
    fig, axes = plt.subplots(1, 2, figsize=(13, 6))
    draw_field(axes[0], snap, centre, d, threshold, slab=2 * d)
    axes[0].set_title(rf"slab $|z - z_c| < \langle d\rangle$", fontsize="medium")
    draw_field(axes[1], snap, centre, d, threshold, slab=None)
    axes[1].set_title("projection of the whole box", fontsize="medium")
    fig.suptitle(f"{run['label']}: event {k}, phi {events['phi_start'][k]:.5f} -> {events['phi_end'][k]:.5f}, "
                 f"{int(events['participants'][k])} particles "
                 f"({100 * events['participant_fraction'][k]:.1f}%) moved more than {threshold / d:.2g} <d>")
    for ax in axes:
        decorate(ax)
    write_figure(fig, path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", metavar="RUN", help="run directory with series.h5")
    parser.add_argument("--out", help="output directory (default RUN/plots for one run, else ./plots)")
    parser.add_argument("--zoom", nargs=2, type=float, metavar=("PHI_MIN", "PHI_MAX"),
                        help="phi window of the zoomed views (default: around the first K < 1)")
    parser.add_argument("--event", type=int, metavar="K",
                        help="event whose displacement field to draw (default: the largest)")
    parser.add_argument("--rate", metavar="LABEL", help="campaigns: only the ensembles at this rate (XXS, AQS, ...)")
    parser.add_argument("--dpi", type=int, default=150, help="resolution of the PNGs (default 150)")
    parser.add_argument("--dump-data", action="store_true",
                        help="also write each run figure's limits and plotted data as NAME.json")
    args = parser.parse_args()
    matplotlib.rcParams["savefig.dpi"] = args.dpi
    global DUMP_DATA
    DUMP_DATA = args.dump_data

    campaigns = [(Path(r) / "campaign.toml").is_file() for r in args.runs]
    if any(campaigns) and not all(campaigns):
        sys.exit("error: give either run directories or campaign directories, not both")
    if args.rate and not all(campaigns):
        sys.exit("error: --rate chooses among a campaign's ensembles: give campaign directories")
    if all(campaigns):
        if len(args.runs) == 1 and args.rate is None:
            ensembles = [e for e in ensemble_plots.load_ensembles(args.runs[0]) if e["runs"]]
        else:
            ensembles = ensemble_plots.ensembles_of(args.runs, run_identity, args.rate)
        if not ensembles:
            print(f"note: {', '.join(args.runs)}: no finished run yet, no ensemble figures")
            return
        out = Path(args.out or (Path(args.runs[0]) / "plots" if len(args.runs) == 1 else "plots"))
        for name in ensemble_plots.plot_ensembles(plt, ensembles, load_run, out):
            print(f"wrote {out / name}")
        return

    runs = []
    for run_dir in args.runs:
        run = load_run(run_dir)
        print(f"{run_dir}: {event_count(run)} event(s)")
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
    for run in runs:
        if leg_count(run) > 1:
            name = "cycles.png" if len(runs) == 1 else f"cycles_{run['dir'].resolve().name}.png"
            save_cycles_figure(out / name, run)
    if any(map(event_count, runs)):
        save_events_figure(out / "events.png", runs)
    else:
        print("note: no events in any run, no events.png")
    for run in runs:
        k = chosen_event(run, args.event)
        if k is not None:
            name = "event_field.png" if len(runs) == 1 else f"event_field_{run['dir'].resolve().name}.png"
            save_field_figure(out / name, run, k)


if __name__ == "__main__":
    main()
