#!/usr/bin/python3
"""tools/linear_response.py against finite differences and against the engine.

1. Its Hessian and affine force change are the derivatives of its contact
   forces: on a random configuration full of overlaps, (F(x + h w) - F(x)) / h
   against -H w, and the forces of the affinely strained configuration
   (x and L times 1 + h) against h Xi.
2. Its precursor correlation, partial given phi, on synthetic snapshots:
   found where the response grows as the next event nears, not where both
   only trend along phi.
3. The engine's non-affine velocities under slow compression are the
   packing's linear response: N = 300 jammed at phi 0.70, compressed at
   edot_v = -1e-6 to 0.702 (a few seconds); once the start's transient has
   decayed (the last three snapshots), K is K_pred to 5% and the measured
   and predicted fields have a cosine above 0.99, and the tool's K and K_a
   are the series' at the snapshot's step.

    tests/check_linear_response.py JAMDEM_BINARY SOURCE_DIR
"""
import subprocess
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np

PROFILE = """[scene]
particles = 300
seed = 5
[protocol]
mix_time = 20.0
prepare_rate = -1e-2
relax_time = 20.0
phi_start = 0.70
phi_end = 0.702
rate = -1e-6
[output]
every_phi = 2e-4
progress_every_s = 1000.0
[snapshots]
every_phi = 0.0005
"""


def expect(condition, message):
    if not condition:
        sys.exit(f"FAILED: {message}")
    print(f"ok: {message}")


def check_derivatives(lr):
    rng = np.random.default_rng(3)
    n, L, k = 40, 5.0, 1e5
    x, d = rng.uniform(0, L, (n, 3)), rng.uniform(1.0, 2.0, n)
    i, j, rij, r, sigma = lr.contacts(x, d, L)
    expect(len(i) > 2 * n, f"a configuration with overlaps: {len(i)} contacts among {n}")
    F = lr.contact_forces(n, i, j, rij, r, sigma, k)
    H = lr.hessian(n, i, j, rij, r, sigma, k)
    w, h = rng.normal(size=(n, 3)), 1e-7
    moved = lr.contacts((x + h * w) % L, d, L)
    expect(len(moved[0]) == len(i), "the same contacts after the small displacement")
    dF = (lr.contact_forces(n, *moved, k) - F).reshape(-1) / h
    Hw = H @ w.reshape(-1)
    err = np.linalg.norm(dF + Hw) / np.linalg.norm(Hw)
    expect(err < 1e-5, f"(F(x + h w) - F(x)) / h = -H w to {err:.1e}")
    strained = lr.contacts(x * (1 + h), d, L * (1 + h))
    Xi = lr.affine_forces(n, i, j, rij, r, k)
    err = np.linalg.norm((lr.contact_forces(n, *strained, k) - F) / h - Xi) / np.linalg.norm(Xi)
    expect(err < 1e-5, f"(F(strained) - F) / h = Xi to {err:.1e}")


def check_precursor_correlation(lr):
    """Partial given phi: a response that grows as the next event nears is
    found; one that only shares a trend along phi with the waits is not."""
    rng = np.random.default_rng(4)
    phi = rng.uniform(0.65, 0.70, 200)
    wait = rng.exponential(1e-3, 200)
    rows = lambda a, t: [{"phi": f, "to_next_event": w, "K_pred": x, "K_a": 1.0} for f, w, x in zip(phi, t, a)]  # noqa: E731
    rho, p = lr.precursor_correlation(rows(np.exp(-60 * phi) / wait, wait))
    expect(rho < -0.8 and p < 1e-6, f"softening before events: partial rank correlation {rho:.2f} (p {p:.1e})")
    trend_a = np.exp(-60 * phi) * rng.lognormal(0, 0.3, 200)
    trend_t = 1e-3 * np.exp(60 * (phi - 0.65)) * rng.lognormal(0, 0.3, 200)
    raw = np.corrcoef(np.argsort(np.argsort(trend_a)), np.argsort(np.argsort(trend_t)))[0, 1]
    rho, p = lr.precursor_correlation(rows(trend_a, trend_t))
    expect(raw < -0.5 and abs(rho) < 0.2, f"a shared trend along phi alone: rank correlation {raw:.2f}, partial {rho:.2f}")
    expect(np.isnan(lr.precursor_correlation(rows(trend_a, trend_t)[:7])[0]), "under 8 snapshots: no correlation")


def check_engine(lr, binary, tmp):
    profile, run = tmp / "quiet.toml", tmp / "run"
    profile.write_text(PROFILE)
    subprocess.run([binary, "run", str(profile), "--out", str(run)], check=True, stdout=subprocess.DEVNULL)
    with h5py.File(run / "series.h5", "r") as f:
        steps, K, K_a = f["series/step"][()], f["series/energy_ratio"][()], f["series/affine_energy_ratio"][()]
        k, density = float(f.attrs["stiffness"]), float(f.attrs["density"])
    snapshots = sorted((run / "snapshots").glob("snapshot-*.h5"))
    expect(len(snapshots) >= 4, f"{len(snapshots)} snapshots")
    for path in snapshots[-3:]:
        with h5py.File(path, "r") as f:
            step = int(f.attrs["step"])
        c = lr.compare(path, k, density, -1e-6)
        row = np.flatnonzero(steps == step)
        expect(len(row) == 1 and abs(c["K"] / K[row[0]] - 1) < 1e-9 and abs(c["K_a"] / K_a[row[0]] - 1) < 1e-9,
               f"{path.name}: the tool's K {c['K']:.4e} and K_a {c['K_a']:.4e} are the series' at step {step}")
        expect(abs(c["K"] / c["K_pred"] - 1) < 0.05 and c["cosine"] > 0.99,
               f"{path.name} (phi {c['phi']:.4f}): K / K_pred = {c['K'] / c['K_pred']:.4f}, cosine {c['cosine']:.5f}")


def main():
    binary, source = sys.argv[1], Path(sys.argv[2])
    sys.path.insert(0, str(source / "tools"))
    import linear_response as lr
    check_derivatives(lr)
    check_precursor_correlation(lr)
    with tempfile.TemporaryDirectory(prefix="jamdem-linear-response-") as tmp:
        check_engine(lr, binary, Path(tmp))


if __name__ == "__main__":
    main()
