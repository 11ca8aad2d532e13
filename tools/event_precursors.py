#!/usr/bin/python3
"""Is an event announced? The packing's elastic response at both ends of each wait.

    tools/event_precursors.py DIR [DIR ...] [--out OUT] [--finished] [--modes-max-n 1000] [--jobs 1]

A wait is the strain between the end of one event and the start of the
next, in one run. The engine writes a snapshot at both ends (snapshots.events,
on by default): "after_event" at the row that ends an event, "before_event"
at the last elastic row before the next one starts (RUN/snapshots/; the
catalogue's snapshot_after and snapshot_before). If events come from a
saddle-node instability, where the packing's elastic path ends in a fold,
the response softens across the wait: the lowest eigenvalue lambda of the
Hessian H falls towards zero (as the square root of the strain left), the
non-affinity sum m |du/deps|^2 / (M L^2 / 4) of tools/linear_response.py
(H du/deps = Xi) grows (as one over it), and the event starts along the
softest mode.

For each wait whose two snapshots exist (DIR: a run, or a campaign's runs),
on the backbone (rattlers removed as for C*), at the wait's start (A) and
end (B):
  NA        the non-affinity, K_pred / K_a (linear_response.nonaffine_response);
  lambda    the lowest eigenvalue of H other than the three translations, in
            units of k_n (shift-invert Lanczos on a sparse LU of H: about 1 s
            at N = 1000, 30 s at 3375, so only up to --modes-max-n);
  overlap   |cos| between the next event's non-affine displacement field
            (its after_event snapshot's, which is relative to B) and the
            softest mode at B, and at A; a random direction gives about
            1 / sqrt(3 n).

Writes OUT/waits.md (every wait), OUT/summary.md and summary.toml (per rate
and N: the waits; the median of NA_B / NA_A with its 95% interval over 1000
resamplings of the runs, and the share above 1 with its sign-test p value;
the medians of lambda at A and B and the share of B past the fold, lambda <
0; the median overlaps at B and at A against the random one, over all events
and over those with at least 1% of the particles taking part), and
OUT/event-precursors.png (NA_B against NA_A; lambda_B against lambda_A).
"""
import argparse
import multiprocessing
import sys
from math import comb
from pathlib import Path

import h5py
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from scipy.stats import spearmanr

sys.path.insert(0, str(Path(__file__).resolve().parent))
from analysis_io import rate_group, run_dirs, text, toml_number, write_summaries  # noqa: E402 (beside this script)
from linear_response import backbone_response, backbone_system, by_size, contacts, nonaffine_response  # noqa: E402

LARGE = 0.01  # participant fraction from which an event counts as large


def softest_mode(H, k, bound):
    """The lowest eigenvalue of the symmetric H other than its three
    translations (exact zero modes of a periodic packing), and its unit
    eigenvector. Below sigma = -bound H has no eigenvalue (contact_bound()),
    so H - sigma I is positive definite: its inverse (a sparse LU), with the
    translations projected out, has as its largest eigenvalue
    1 / (lambda - sigma), lambda the lowest, also where it is negative (past
    a fold); by Lanczos."""
    shift = -1.01 * bound - 1e-9 * k
    lu = sla.splu((H - shift * sp.identity(H.shape[0], format="csc")).tocsc(), permc_spec="MMD_AT_PLUS_A",
                  options=dict(SymmetricMode=True))
    translations = np.zeros((H.shape[0], 3))
    for a in range(3):
        translations[a::3, a] = 1 / np.sqrt(H.shape[0] / 3)
    project = lambda v: v - translations @ (translations.T @ v)  # noqa: E731
    inverse = sla.LinearOperator(H.shape, matvec=lambda v: project(lu.solve(project(np.ravel(v)))), dtype=float)
    value, vector = sla.eigsh(inverse, k=1, which="LA", tol=1e-10)
    return float(shift + 1 / value[0]), vector[:, 0]


def contact_bound(n, i, j, r, sigma, k):
    """A bound below which H has no eigenvalue: only the contacts' tension
    terms -(f / r)(I - n n^T) are indefinite, and by Gershgorin over the
    particles they reach no lower than -2 max_i sum_{c at i} f_c / r_c."""
    load = k * (sigma - r) / r
    return 2 * float((np.bincount(i, load, n) + np.bincount(j, load, n)).max())


def response(snapshot, k, density, modes):
    """NA at a snapshot, its backbone mask, and (with modes) lambda / k and the softest mode as an N x 3 field."""
    with h5py.File(snapshot, "r") as f:
        x, d, L = f["position"][()], f["diameter"][()].reshape(-1), float(f.attrs["box_length"])
    n, m = len(d), density * np.pi / 6 * d ** 3
    touching = contacts(x, d, L)
    system = backbone_system(n, touching, k)
    du, alive, _ = nonaffine_response(n, touching, k, system)
    du_b = backbone_response(du, alive, m) if alive.any() else np.zeros((0, 3))
    out = {"NA": (m[alive][:, None] * du_b ** 2).sum() / (m.sum() * L ** 2 / 4), "alive": alive,
           "lambda": np.nan, "mode": None}
    if modes and alive.sum() > 4:
        _, (i, j, _, r, sigma), dofs, H, _ = system
        lam, vector = softest_mode(H, k, contact_bound(n, i, j, r, sigma, k))
        mode = np.zeros(3 * n)
        mode[dofs] = vector
        out.update({"lambda": lam / k, "mode": mode.reshape(n, 3)})
    return out


def overlap(field, mode, alive):
    """|cos| between a displacement field and a mode, on the backbone."""
    if mode is None:
        return np.nan
    f = field[alive].reshape(-1)
    norm = np.linalg.norm(f)
    return float(abs(f @ mode[alive].reshape(-1)) / norm) if norm > 0 else np.nan


def snapshot_index(run):
    """Each snapshot of a run by index: its kind, step and phi."""
    out = {}
    for path in (run / "snapshots").glob("snapshot-*.h5"):
        with h5py.File(path, "r") as f:
            out[int(f.attrs["index"])] = {"path": path, "kind": text(f.attrs["kind"]), "step": int(f.attrs["step"]),
                                          "phi": float(f.attrs["phi"]), "previous_step": int(f.attrs["previous_step"])}
    return out


def run_waits(run, modes_max_n):
    """Every wait of a run with its two snapshots: NA, lambda and overlaps at
    A and B, and NA and lambda at the phi snapshots between them ("mid": s,
    the share of the wait's phi gone by, with NA / NA_A and lambda / lambda_A)."""
    with h5py.File(run / "series.h5", "r", swmr=True) as f:  # also while the run writes it
        a = f.attrs
        N, k, density = int(a["particles"]), float(a["stiffness"]), float(a["density"])
        key = (rate_group(a), N)
        if "events" not in f or len(f["events/phi_start"]) < 2:
            return key, []
        e = {name: f["events"][name][()] for name in ("leg", "truncated", "snapshot_before", "snapshot_after",
                                                      "participant_fraction")}
    snapshots = snapshot_index(run)
    modes = N <= modes_max_n
    waits = []
    for c in range(1, len(e["leg"])):
        p = c - 1
        ends = [int(e["snapshot_after"][p]), int(e["snapshot_before"][c]), int(e["snapshot_after"][c])]
        if e["leg"][c] != e["leg"][p] or e["truncated"][c] or not all(i in snapshots for i in ends):
            continue  # another leg, an event still in progress, or snapshots not (or no longer) there
        if ends[0] == ends[1]:
            continue  # back to back: the next event starts at the row that ends this one, no wait between
        a_snap, b_snap, event_snap = (snapshots[i] for i in ends)
        A, B = (response(s["path"], k, density, modes) for s in (a_snap, b_snap))
        with h5py.File(event_snap["path"], "r") as f:
            event_field = f["nonaffine_displacement"][()]
        relative_to_B = event_snap["previous_step"] == b_snap["step"]
        mid = []
        for s in sorted((s for s in snapshots.values() if s["kind"] == "phi" and a_snap["step"] < s["step"] < b_snap["step"]),
                        key=lambda s: s["step"]):
            M = response(s["path"], k, density, modes)
            with np.errstate(invalid="ignore", divide="ignore"):  # 0/0 from an unjammed start, which from_jammed drops
                mid.append({"s": (s["phi"] - a_snap["phi"]) / (b_snap["phi"] - a_snap["phi"]), "NA": M["NA"] / A["NA"],
                            "lambda": M["lambda"] / A["lambda"]})
        waits.append({
            "run": run.name, "event": c, "phi_A": a_snap["phi"], "phi_B": b_snap["phi"],
            "size": float(e["participant_fraction"][c]), "NA_A": A["NA"], "NA_B": B["NA"],
            "lambda_A": A["lambda"], "lambda_B": B["lambda"],
            "overlap_B": overlap(event_field, B["mode"], B["alive"]) if relative_to_B else np.nan,
            "overlap_A": overlap(event_field, A["mode"], B["alive"]) if relative_to_B else np.nan,
            "overlap_random": 1 / np.sqrt(3 * B["alive"].sum()) if B["alive"].any() else np.nan, "mid": mid})
    return key, waits


def sign_test(above, total):
    """Two-sided binomial p value of `above` of `total` under one half."""
    if total == 0:
        return np.nan
    tail = sum(comb(total, i) for i in range(min(above, total - above) + 1)) / 2 ** total
    return min(1.0, 2 * tail)


def bootstrap_median_ratio(waits, resamples=1000, seed=1):
    """95% interval of the median NA_B / NA_A over resamplings of the runs."""
    runs = sorted({w["run"] for w in waits})
    ratios = {r: [w["NA_B"] / w["NA_A"] for w in waits if w["run"] == r] for r in runs}
    rng = np.random.default_rng(seed)
    values = [np.median(np.concatenate([ratios[runs[i]] for i in rng.integers(len(runs), size=len(runs))]))
              for _ in range(resamples)]
    return tuple(np.percentile(values, [2.5, 97.5]))


def median(values):
    values = np.asarray([v for v in values if np.isfinite(v)])
    return float(np.median(values)) if len(values) else np.nan


def fmt(x, spec):
    return format(x, spec) if np.isfinite(x) else "–"


def inside_wait(waits):
    """The phi snapshots inside the waits, against the wait's start: a
    softening that builds up across the wait, not only at its last row.
    The medians of NA / NA_A and (where the start is stable) lambda /
    lambda_A in the first and the second half of the wait, and Spearman's
    rank correlation of NA / NA_A with s (nan under 8 snapshots)."""
    mid = [dict(m, stable=w["lambda_A"] > 0) for w in waits for m in w["mid"] if np.isfinite(m["NA"])]
    half = lambda key, first: median(m[key] for m in mid if (m["s"] < 0.5) == first  # noqa: E731
                                     and (key == "NA" or m["stable"]))
    rho, p_value = spearmanr([m["s"] for m in mid], [m["NA"] for m in mid]) if len(mid) >= 8 else (np.nan, np.nan)
    return {"count": len(mid), "NA_first": half("NA", True), "NA_second": half("NA", False),
            "lambda_first": half("lambda", True), "lambda_second": half("lambda", False),
            "spearman": float(rho), "spearman_p": float(p_value)}


def from_jammed(waits):
    """The waits whose start has a backbone (NA_A > 0): an unjammed start has no elastic response to compare."""
    return [w for w in waits if w["NA_A"] > 0 and np.isfinite(w["NA_B"])]


def summarise(groups):
    head = ("| rate | N | runs | waits (left out: from an unjammed state) | NA_B / NA_A median [95% over runs] "
            "| share NA_B > NA_A (p) | NA_A, NA_B medians | lambda_A / k, lambda_B / k medians | share lambda_B < 0 "
            "| overlap of the event with B's softest mode, A's, random (medians) | the same, events >= 1% of N "
            "| phi snapshots inside the waits | their NA / NA_A, first half of the wait / second (medians) "
            "| their lambda / lambda_A, the same | rank corr. of NA / NA_A with the share of the wait gone by (p) |\n"
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n")
    lines, toml = [], []
    for (rate, N), every in by_size(groups):
        waits = from_jammed(every)
        if not waits:
            continue
        ratio = np.array([w["NA_B"] / w["NA_A"] for w in waits])
        low, high = bootstrap_median_ratio(waits)
        above = int((ratio > 1).sum())
        p_value = sign_test(above, len(ratio))
        lam_A, lam_B = median(w["lambda_A"] for w in waits), median(w["lambda_B"] for w in waits)
        measured = [w for w in waits if np.isfinite(w["lambda_B"])]
        past_fold = float(np.mean([w["lambda_B"] < 0 for w in measured])) if measured else np.nan
        large = [w for w in waits if w["size"] >= LARGE]
        ov = {kind: (median(w[f"overlap_{kind}"] for w in waits), median(w[f"overlap_{kind}"] for w in large))
              for kind in ("B", "A", "random")}
        runs = len({w["run"] for w in waits})
        mid = inside_wait(waits)
        lines.append(f"| {rate} | {N} | {runs} | {len(waits)} ({len(every) - len(waits)}) | {np.median(ratio):.3g} "
                     f"[{low:.3g}, {high:.3g}] | {above / len(ratio):.2f} ({p_value:.1g}) | "
                     f"{median(w['NA_A'] for w in waits):.3g}, {median(w['NA_B'] for w in waits):.3g} | "
                     f"{fmt(lam_A, '.2e')}, {fmt(lam_B, '.2e')} | {fmt(past_fold, '.2f')} | "
                     f"{fmt(ov['B'][0], '.3f')}, {fmt(ov['A'][0], '.3f')}, {ov['random'][0]:.3f} | "
                     f"{fmt(ov['B'][1], '.3f')}, {fmt(ov['A'][1], '.3f')}, {ov['random'][1]:.3f} ({len(large)}) | "
                     f"{mid['count']} | {fmt(mid['NA_first'], '.3g')} / {fmt(mid['NA_second'], '.3g')} | "
                     f"{fmt(mid['lambda_first'], '.3g')} / {fmt(mid['lambda_second'], '.3g')} | "
                     f"{fmt(mid['spearman'], '.2f')} ({fmt(mid['spearman_p'], '.1g')}) |")
        toml.append(f'[[group]]\nrate = "{rate}"\nN = {N}\nruns = {runs}\nwaits = {len(waits)}\n'
                    f"waits_from_unjammed = {len(every) - len(waits)}\n"
                    f"NA_ratio_median = {toml_number(float(np.median(ratio)))}\n"
                    f"NA_ratio_interval = [{toml_number(low)}, {toml_number(high)}]\n"
                    f"share_NA_rises = {toml_number(above / len(ratio))}\nsign_test_p = {toml_number(p_value)}\n"
                    f"lambda_A = {toml_number(lam_A)}\nlambda_B = {toml_number(lam_B)}\n"
                    f"share_past_fold = {toml_number(past_fold)}\n"
                    f"overlap_B = {toml_number(ov['B'][0])}\noverlap_A = {toml_number(ov['A'][0])}\n"
                    f"overlap_random = {toml_number(ov['random'][0])}\nlarge_events = {len(large)}\n"
                    f"overlap_B_large = {toml_number(ov['B'][1])}\noverlap_A_large = {toml_number(ov['A'][1])}\n"
                    + "".join(f"inside_{k} = {toml_number(v) if isinstance(v, float) else v}\n" for k, v in mid.items()))
    return head + "\n".join(lines) + "\n", "\n".join(toml)


def wait_table(groups):
    out = ["| rate | N | run | event | phi_A | phi_B | size | NA_A | NA_B | lambda_A / k | lambda_B / k | overlap B | "
           "overlap A | random | inside: s (NA / NA_A, lambda / lambda_A) |",
           "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for (rate, N), waits in by_size(groups):
        for w in waits:
            out.append(f"| {rate} | {N} | {w['run']} | {w['event']} | {w['phi_A']:.5f} | {w['phi_B']:.5f} | "
                       f"{w['size']:.3f} | {w['NA_A']:.3g} | {w['NA_B']:.3g} | {w['lambda_A']:.2e} | "
                       f"{w['lambda_B']:.2e} | {w['overlap_B']:.3f} | {w['overlap_A']:.3f} | "
                       f"{w['overlap_random']:.3f} | "
                       + ", ".join(f"{m['s']:.2f} ({m['NA']:.3g}, {m['lambda']:.3g})" for m in w["mid"]) + " |")
    return "\n".join(out) + "\n"


def figure(groups, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.8))
    for c, ((rate, N), waits) in enumerate(by_size(groups)):
        waits = from_jammed(waits)  # as the summary counts them
        if not waits:
            continue
        label = f"{rate}, N = {N} ({len(waits)})"
        left.loglog([w["NA_A"] for w in waits], [w["NA_B"] for w in waits], "o", ms=3, alpha=0.5, color=f"C{c}",
                    label=label)
        measured = [w for w in waits if np.isfinite(w["lambda_B"])]
        if measured:
            right.plot([w["lambda_A"] for w in measured], [w["lambda_B"] for w in measured], "o", ms=3, alpha=0.5,
                       color=f"C{c}", label=label)
    for ax in (left, right):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    lo, hi = left.get_xlim()
    left.plot([lo, hi], [lo, hi], "k--", lw=0.8)
    right.set_xscale("symlog", linthresh=1e-6)  # lambda < 0 where a state is past its fold
    right.set_yscale("symlog", linthresh=1e-6)
    right.axhline(0, color="k", lw=0.6)
    right.axvline(0, color="k", lw=0.6)
    hi = max(right.get_xlim()[1], right.get_ylim()[1])
    right.plot([1e-6, hi], [1e-6, hi], "k--", lw=0.8)
    left.set_xlabel("non-affinity at the wait's start (after the previous event), NA_A")
    left.set_ylabel("at its end (the last elastic row before the event), NA_B")
    right.set_xlabel(r"$\lambda_A / k_n$ (lowest eigenvalue of H at the start)")
    right.set_ylabel(r"$\lambda_B / k_n$ (at the end; below 0: past the fold)")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dirs", nargs="+", metavar="DIR", help="run or campaign directory")
    parser.add_argument("--out", default="event-precursors", help="output directory (default ./event-precursors)")
    parser.add_argument("--finished", action="store_true", help="only runs that have finished (summary.toml)")
    parser.add_argument("--modes-max-n", type=int, default=1000,
                        help="the softest modes (a sparse LU each) only for runs of at most this N (default 1000)")
    parser.add_argument("--jobs", type=int, default=1, help="runs analysed at once, one process each (default 1)")
    args = parser.parse_args()
    try:
        runs = run_dirs(args.dirs, args.finished)
    except ValueError as e:
        sys.exit(f"error: {e}")
    groups = {}
    with multiprocessing.Pool(args.jobs) as pool:  # a run a process: the LUs are single-threaded
        for key, waits in pool.starmap(run_waits, [(run, args.modes_max_n) for run in runs], chunksize=1):
            groups.setdefault(key, []).extend(waits)
    if not any(groups.values()):
        sys.exit("error: no wait with snapshots at both ends in " + ", ".join(args.dirs)
                 + " (the runs need events and snapshots.events = true)")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "waits.md").write_text(wait_table(groups))
    figure(groups, out / "event-precursors.png")
    table, toml = summarise(groups)
    write_summaries(out, table, toml)


if __name__ == "__main__":
    main()
