#!/usr/bin/python3
"""The quiet K baseline against the packing's linear elastic response.

    tools/linear_response.py DIR [DIR ...] [--out OUT] [--finished]

Under slow compression a packing between events follows its quasi-static
path: at per-axis strain eps (L = L0 exp(eps)) the particles sit at
x_i = e^eps X_i + u_i(eps), and their non-affine velocity is edot du/deps,
edot = edot_v / 3. The non-affine response du/deps solves

    H du/deps = Xi,

H the Hessian of the contact energy (harmonic normal springs, k_n) and Xi
the change, per unit strain, of the forces of an affine strain (for a
contact of force f = k_n overlap along n: -k_n r n). So the velocity field,
and K = E_k/E_p with it, is predicted from the positions alone:
K_pred = edot^2 sum m_i |du_i/deps|^2 / (2 E_p). The ratio K_pred / K_a =
sum m_i |du_i/deps|^2 / (M L^2 / 4) is the packing's non-affinity: how much
of the affine field's mass moment the non-affine motion carries.

For every snapshot of kind "phi" (RUN/snapshots/, every 0.005 in phi) of
each run (DIR: a run, or a campaign's runs): contacts by brute-force
geometry (a periodic k-d tree), rattlers removed as for C* (fewer than 4
contacts, repeatedly), H and Xi on the rest, du/deps by MINRES (the three
translations are a null space Xi is orthogonal to). Against the snapshot's
own non-affine velocities: K, K_pred, their ratio, and the mass-weighted
cosine between the measured and predicted fields on the backbone (1: the
same field). Snapshots inside an event (the series' catalogue) are listed but kept
out of the summary; where K is above K0 (not yet quasi-static) only K is.

Writes OUT/snapshots.md (every snapshot), OUT/summary.md and summary.toml
(per rate and N, pooled over the runs: the share of the quiet snapshots
that follow the linear response, K within 10% of K_pred and a cosine above
0.99; the median and range of K/K_pred, of the cosine and of K_pred/K_a;
and the rank correlation of K_pred/K_a with the strain to the next event,
partial given phi, with its 95% interval over 1000 resamplings of the
runs: a response that softens as an event nears, as at the fold of a
saddle-node instability, makes it negative; and over the last 0.01 in
phi, the median K_pred/K_a and mass-weighted mean |du/deps|^2 / <d>^2),
and OUT/linear-response.png (K against K_pred, and K_pred/K_a against phi).
"""
import argparse
import sys
from pathlib import Path

import h5py
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from scipy.spatial import cKDTree
from scipy.stats import rankdata
from scipy.stats import t as student_t

sys.path.insert(0, str(Path(__file__).resolve().parent))
from analysis_io import rate_group, run_dirs, text, toml_number, write_summaries  # noqa: E402 (beside this script)

K0_DEFAULT = 4e-7


def contacts(x, d, L):
    """Touching pairs i < j of positions x (in [0, L)^3), diameters d: i, j, the
    minimum-image vector r_ij = x_i - x_j, its length and the sum of radii."""
    pairs = cKDTree(x, boxsize=L).query_pairs(d.max(), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    rij = x[i] - x[j]
    rij -= L * np.rint(rij / L)
    r = np.sqrt((rij ** 2).sum(1))
    sigma = 0.5 * (d[i] + d[j])
    touching = r < sigma
    return i[touching], j[touching], rij[touching], r[touching], sigma[touching]


def backbone(n, i, j):
    """Particles left when those with fewer than 4 contacts are removed, repeatedly (C*'s rattlers)."""
    alive = np.ones(n, bool)
    while True:
        keep = alive[i] & alive[j]
        z = np.bincount(i[keep], minlength=n) + np.bincount(j[keep], minlength=n)
        still = alive & (z >= 4)
        if (still == alive).all():
            return alive
        alive = still


def hessian(n, i, j, rij, r, sigma, k):
    """The 3n x 3n Hessian of sum_c k/2 (sigma - r)^2: per contact the block
    k n n^T - (f/r)(I - n n^T), f = k (sigma - r), on (i,i), (j,j) and minus it on (i,j), (j,i)."""
    nn = (rij / r[:, None])[:, :, None] * (rij / r[:, None])[:, None, :]
    block = k * nn - (k * (sigma - r) / r)[:, None, None] * (np.eye(3)[None] - nn)
    rows, cols, vals = [], [], []
    for a, b, sign in ((i, i, 1), (j, j, 1), (i, j, -1), (j, i, -1)):
        for p in range(3):
            for q in range(3):
                rows.append(3 * a + p)
                cols.append(3 * b + q)
                vals.append(sign * block[:, p, q])
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(3 * n, 3 * n))


def contact_forces(n, i, j, rij, r, sigma, k):
    """Each particle's contact force: f n_ij on i, its opposite on j (what
    hessian() and affine_forces() differentiate: tests/check_linear_response.py)."""
    fc = (k * (sigma - r) / r)[:, None] * rij
    F = np.zeros((n, 3))
    np.add.at(F, i, fc)
    np.add.at(F, j, -fc)
    return F


def affine_forces(n, i, j, rij, r, k):
    """Xi: the change of each particle's contact force per unit affine strain
    (r_ij -> (1 + eps) r_ij: n fixed, f changes by -k r)."""
    dF = -k * rij  # (-k r) n_ij
    Xi = np.zeros((n, 3))
    np.add.at(Xi, i, dF)
    np.add.at(Xi, j, -dF)
    return Xi


def backbone_system(n, touching, k):
    """The packing without rattlers, from contacts() of n particles: the
    backbone mask, the backbone's contacts (i, j, r_ij, r, sigma), its degrees
    of freedom (3 per particle, in particle order) and H and Xi on them."""
    i, j, rij, r, sigma = touching
    alive = backbone(n, i, j)
    keep = alive[i] & alive[j]
    on = (i[keep], j[keep], rij[keep], r[keep], sigma[keep])
    dofs = np.flatnonzero(np.repeat(alive, 3))
    H = hessian(n, *on, k)[dofs][:, dofs]
    Xi = affine_forces(n, *on[:4], k).reshape(-1)[dofs]
    return alive, on, dofs, H, Xi


def nonaffine_response(n, touching, k, system=None):
    """du/deps on the backbone (zero elsewhere) of n particles with contacts
    `touching` (contacts()'s), the backbone mask and MINRES's relative
    residual; `system`: backbone_system()'s, where the caller has it."""
    alive, _, dofs, H, Xi = system if system is not None else backbone_system(n, touching, k)
    solution = sla.minres(H, Xi, tol=1e-12, maxiter=50 * len(dofs))[0]
    du = np.zeros(3 * n)
    du[dofs] = solution
    residual = np.linalg.norm(H @ solution - Xi) / np.linalg.norm(Xi) if len(dofs) else np.nan
    return du.reshape(n, 3), alive, residual


def backbone_response(du, alive, m):
    """du/deps on the backbone less its mass-weighted mean: no net translation, as the run has none."""
    mb = m[alive]
    return du[alive] - (mb[:, None] * du[alive]).sum(0) / mb.sum()


def compare(snapshot, k, density, edot_v, K_max=np.inf):
    """The snapshot's measured K against the linear response's (solved only where K < K_max)."""
    with h5py.File(snapshot, "r") as f:
        x, d = f["position"][()], f["diameter"][()].reshape(-1)
        v, L, phi = f["nonaffine_velocity"][()], float(f.attrs["box_length"]), float(f.attrs["phi"])
    m = density * np.pi / 6 * d ** 3
    touching = contacts(x, d, L)
    r, sigma = touching[3], touching[4]
    Ep = 0.5 * k * ((sigma - r) ** 2).sum()
    K = 0.5 * (m[:, None] * v ** 2).sum() / Ep if Ep > 0 else np.nan
    out = {"phi": phi, "backbone": 0, "residual": np.nan, "K": K, "K_pred": np.nan, "K_a": np.nan, "cosine": np.nan,
           "du2_over_d2": np.nan}
    if not K < K_max:
        return out
    du, alive, residual = nonaffine_response(len(d), touching, k)
    out.update(backbone=int(alive.sum()), residual=residual)
    if not alive.any():
        return out
    mb, du_b = m[alive], backbone_response(du, alive, m)
    v_pred = (edot_v / 3) * du_b
    v_b = v[alive]
    weighted = lambda a, b: (mb[:, None] * a * b).sum()  # noqa: E731
    out.update(du2_over_d2=weighted(du_b, du_b) / mb.sum() / d.mean() ** 2,
               K_pred=0.5 * weighted(v_pred, v_pred) / Ep,
               K_a=m.sum() * (edot_v / 3) ** 2 * L ** 2 / 8 / Ep,
               cosine=weighted(v_b, v_pred) / np.sqrt(weighted(v_b, v_b) * weighted(v_pred, v_pred)))
    return out


def strain_to_next_event(phi, starts):
    """phi from a snapshot to the start of the next event (nan if none follows)."""
    later = [start - phi for start in starts if start > phi]
    return min(later) if later else np.nan


def run_rows(run):
    """compare() for every phi snapshot of a run, each marked quiet or not."""
    with h5py.File(run / "series.h5", "r", swmr=True) as f:  # also while the run writes it
        a = f.attrs
        key = (rate_group(a), int(a["particles"]))
        k, density, K0 = float(a["stiffness"]), float(a["density"]), float(a.get("K0", K0_DEFAULT))
        series_phi, series_rate = f["series/phi"][()], f["series/strain_rate"][()]
        events = [(s, e) for s, e in zip(f["events/phi_start"][()], f["events/phi_end"][()])] if "events" in f else []
    rows = []
    for path in sorted((run / "snapshots").glob("snapshot-*.h5")):
        with h5py.File(path, "r") as f:
            kind = f.attrs["kind"]
            phi = float(f.attrs["phi"])
        if text(kind) != "phi":
            continue
        edot_v = float(series_rate[np.argmin(np.abs(series_phi - phi))])
        if edot_v == 0:
            continue  # a hold: no driven response to compare with
        row = compare(path, k, density, edot_v, K0)
        in_event = any(min(s, e) <= phi <= max(s, e) for s, e in events)
        row.update(run=run.name, snapshot=path.name, in_event=in_event,
                   to_next_event=strain_to_next_event(phi, [s for s, _ in events]),
                   quiet=not in_event and np.isfinite(row["K"]) and row["K"] < K0)
        rows.append(row)
    return key, rows


def by_size(groups):
    """The (rate, N) groups, smallest N first."""
    return sorted(groups.items(), key=lambda g: (g[0][1], g[0][0]))


def follows(row):
    """A quiet snapshot whose K is the linear response's to 10%, in a field of cosine above 0.99."""
    return abs(row["K"] / row["K_pred"] - 1) < 0.1 and row["cosine"] > 0.99


def precursor_correlation(rows):
    """Spearman's rank correlation of K_pred/K_a with the strain to the next
    event, partial given phi (both ranks less their linear fit on phi's rank:
    both change along the compression), and its two-sided p value. Negative
    where the response softens as an event nears; nan under 8 snapshots."""
    rows = [r for r in rows if np.isfinite(r["to_next_event"])]
    if len(rows) < 8:
        return np.nan, np.nan
    phi = rankdata([r["phi"] for r in rows])
    def residual(values):
        y = rankdata(values)
        return y - np.polyval(np.polyfit(phi, y, 1), phi)
    rho = float(np.corrcoef(residual([r["K_pred"] / r["K_a"] for r in rows]),
                            residual([r["to_next_event"] for r in rows]))[0, 1])
    dof = len(rows) - 3  # one variable controlled for
    t = rho * np.sqrt(dof / max(1 - rho ** 2, 1e-300))
    return rho, float(2 * student_t.sf(abs(t), dof))


def bootstrap_over_runs(rows, resamples=1000, seed=1):
    """95% interval of precursor_correlation() over resamplings of the runs
    (snapshots of one run share its packing's history)."""
    runs = sorted({r["run"] for r in rows})
    by_run = {name: [r for r in rows if r["run"] == name] for name in runs}
    rng = np.random.default_rng(seed)
    values = []
    for _ in range(resamples):
        picked = [row for k in rng.integers(len(runs), size=len(runs)) for row in by_run[runs[k]]]
        rho = precursor_correlation(picked)[0]
        if np.isfinite(rho):
            values.append(rho)
    return tuple(np.percentile(values, [2.5, 97.5])) if len(values) > resamples // 2 else (np.nan, np.nan)


def summarise(groups):
    head = ("| rate | N | runs | quiet snapshots | following it | K / K_pred (median, range) | cosine (median, min) "
            "| K_pred / K_a (median, range) | K_pred / K_a against the strain to the next event: partial Spearman given phi "
            "[95% over the runs] (p) | last 0.01 in phi: K_pred / K_a, <|du/deps|^2> / <d>^2 (medians) |\n"
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n")
    lines, toml = [], []
    for (rate, N), rows in by_size(groups):
        quiet = [r for r in rows if r["quiet"]]
        ratio = np.array([r["K"] / r["K_pred"] for r in quiet])
        cosine = np.array([r["cosine"] for r in quiet])
        nonaffinity = np.array([r["K_pred"] / r["K_a"] for r in quiet])
        runs = len({r["run"] for r in rows})
        if not quiet:
            lines.append(f"| {rate} | {N} | {runs} | 0 | – | – | – | – | – | – |")
            continue
        following = float(np.mean([follows(r) for r in quiet]))
        rho, p_value = precursor_correlation(quiet)
        low, high = bootstrap_over_runs(quiet)
        top_phi = max(r["phi"] for r in rows) - 0.0101  # the last 0.01 in phi: three snapshots 0.005 apart
        top = [r for r in quiet if r["phi"] >= top_phi]
        top_nonaffinity = float(np.median([r["K_pred"] / r["K_a"] for r in top])) if top else np.nan
        top_du2 = float(np.median([r["du2_over_d2"] for r in top])) if top else np.nan
        lines.append(f"| {rate} | {N} | {runs} | {len(quiet)} | {following:.2f} | {np.median(ratio):.4f} ({ratio.min():.4f}-"
                     f"{ratio.max():.4f}) | {np.median(cosine):.4f} ({cosine.min():.4f}) | "
                     f"{np.median(nonaffinity):.3f} ({nonaffinity.min():.3f}-{nonaffinity.max():.3f}) | "
                     f"{rho:.2f} [{low:.2f}, {high:.2f}] ({p_value:.1g}) | {top_nonaffinity:.2f}, {top_du2:.1f} |")
        toml.append(f'[[group]]\nrate = "{rate}"\nN = {N}\nruns = {runs}\nquiet_snapshots = {len(quiet)}\n'
                    f"following = {toml_number(following)}\n"
                    f"K_over_K_pred = {toml_number(float(np.median(ratio)))}\n"
                    f"cosine = {toml_number(float(np.median(cosine)))}\n"
                    f"cosine_min = {toml_number(float(cosine.min()))}\n"
                    f"K_pred_over_K_a = {toml_number(float(np.median(nonaffinity)))}\n"
                    f"partial_spearman_nonaffinity_to_next_event = {toml_number(rho)}\n"
                    f"partial_spearman_p = {toml_number(p_value)}\n"
                    f"partial_spearman_interval = [{toml_number(low)}, {toml_number(high)}]\n"
                    f"last_0_01_K_pred_over_K_a = {toml_number(top_nonaffinity)}\n"
                    f"last_0_01_du2_over_d2 = {toml_number(top_du2)}\n")
    return head + "\n".join(lines) + "\n", "\n".join(toml)


def snapshot_table(groups):
    out = ["| rate | N | run | snapshot | phi | backbone | K | K_pred | K / K_pred | cosine | K_pred / K_a | "
           "MINRES residual | to the next event | quiet |", "|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for (rate, N), rows in by_size(groups):
        for r in rows:
            why = "yes" if r["quiet"] else ("in an event" if r["in_event"] else "K > K0")
            out.append(f"| {rate} | {N} | {r['run']} | {r['snapshot']} | {r['phi']:.4f} | {r['backbone']} | "
                       f"{r['K']:.3e} | {r['K_pred']:.3e} | {r['K'] / r['K_pred']:.4f} | {r['cosine']:.4f} | "
                       f"{r['K_pred'] / r['K_a']:.3f} | {r['residual']:.1e} | {r['to_next_event']:.2e} | {why} |")
    return "\n".join(out) + "\n"


def figure(groups, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.8))
    low, high = np.inf, 0.0
    for c, ((rate, N), rows) in enumerate(by_size(groups)):
        q = [r for r in rows if r["quiet"]]
        if not q:
            continue
        K, K_pred = np.array([r["K"] for r in q]), np.array([r["K_pred"] for r in q])
        low, high = min(low, K.min(), K_pred.min()), max(high, K.max(), K_pred.max())
        left.loglog(K_pred, K, "o", ms=4, color=f"C{c}", alpha=0.6, label=f"{rate}, N = {N} ({len(q)})")
        right.semilogy([r["phi"] for r in q], K_pred / np.array([r["K_a"] for r in q]), "o", ms=4, color=f"C{c}",
                       alpha=0.6, label=f"{rate}, N = {N}")
    if high > 0:
        left.plot([low, high], [low, high], "k--", lw=0.8, label="K = K_pred")
    left.set_xlabel(r"$K_{pred}$ (linear response of the snapshot's packing)")
    left.set_ylabel(r"$K$ (the snapshot's velocities)")
    left.set_title("quiet snapshots (K < K0, outside events)", fontsize=10)
    right.set_xlabel(r"$\phi$")
    right.set_ylabel(r"$K_{pred} / K_a$ (non-affinity)")
    right.set_title(r"$\sum m |du/d\epsilon|^2 / (M L^2/4)$ of each quiet snapshot", fontsize=10)
    for ax in (left, right):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dirs", nargs="+", metavar="DIR", help="run or campaign directory")
    parser.add_argument("--out", default="linear-response", help="output directory (default ./linear-response)")
    parser.add_argument("--finished", action="store_true", help="only runs that have finished (summary.toml)")
    args = parser.parse_args()
    try:
        runs = run_dirs(args.dirs, args.finished)
    except ValueError as e:
        sys.exit(f"error: {e}")
    groups = {}
    for run in runs:
        if not (run / "snapshots").is_dir():
            print(f"note: {run}: no snapshots, left out")
            continue
        key, rows = run_rows(run)
        groups.setdefault(key, []).extend(rows)
    if not groups:
        sys.exit("error: no run with snapshots in " + ", ".join(args.dirs))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "snapshots.md").write_text(snapshot_table(groups))
    figure(groups, out / "linear-response.png")
    table, toml = summarise(groups)
    write_summaries(out, table, toml)


if __name__ == "__main__":
    main()
