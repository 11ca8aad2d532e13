#!/usr/bin/python3
"""tools/event_precursors.py against a dense eigensolver and against the engine.

1. Its softest mode is the dense spectrum's lowest eigenvalue other than
   the translations, negative ones included, and its eigenvector; and no
   eigenvalue lies below its contact bound. On a random configuration full
   of overlaps (strong tension terms: negative eigenvalues).
2. Its sign test against the binomial distribution.
3. On the engine's events: N = 300 compressed at edot_v = -2e-6 from
   phi 0.645 to 0.675 (about 10 s, a dozen events), the waits pair the
   after_event snapshot of one event with the before_event snapshot of the
   next, the non-affinity at a snapshot is linear_response's K_pred / K_a,
   and the packing softens across a wait (NA rises in most waits) and the
   event starts along the softest mode (far above a random direction's
   overlap): with the ends of the waits swapped, or the event's field
   taken against the wrong snapshot, these fail.

    tests/check_event_precursors.py JAMDEM_BINARY SOURCE_DIR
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
phi_start = 0.645
phi_end = 0.675
rate = -2e-6
[output]
every_phi = 2e-4
progress_every_s = 1000.0
[snapshots]
every_phi = 0
"""


def expect(condition, message):
    if not condition:
        sys.exit(f"FAILED: {message}")
    print(f"ok: {message}")


def check_softest_mode(lr, ep):
    rng = np.random.default_rng(3)
    n, L, k = 60, 5.0, 1e5
    x, d = rng.uniform(0, L, (n, 3)), rng.uniform(1.0, 2.0, n)
    alive, (i, j, _, r, sigma), _, H, _ = lr.backbone_system(n, lr.contacts(x, d, L), k)  # as the tool: no rattlers
    nb = int(alive.sum())
    expect(nb > 40, f"{nb} of {n} particles on the backbone")
    values, vectors = np.linalg.eigh(H.toarray())
    translations = np.zeros((3 * nb, 3))
    for a in range(3):
        translations[a::3, a] = 1 / np.sqrt(nb)
    real = np.linalg.norm(translations.T @ vectors, axis=0) < 0.5
    expect(real.sum() == 3 * nb - 3, "the dense spectrum has the three translations")
    lowest = np.flatnonzero(real)[0]
    expect(values[lowest] < 0, f"a configuration with a negative eigenvalue: {values[lowest] / k:.3e} k")
    bound = ep.contact_bound(n, i, j, r, sigma, k)
    expect(values[0] >= -bound, f"no eigenvalue below the contact bound: {values[0] / k:.3e} >= {-bound / k:.3e} (k)")
    lam, mode = ep.softest_mode(H.tocsc(), k, bound)
    expect(abs(lam - values[lowest]) < 1e-8 * k,
           f"softest_mode's lambda {lam / k:.6e} k is the dense one's {values[lowest] / k:.6e} k")
    cosine = abs(mode @ vectors[:, lowest]) / np.linalg.norm(mode)
    expect(cosine > 1 - 1e-6, f"and its mode the dense eigenvector (|cos| = {cosine:.8f})")


def check_sign_test(ep):
    expect(ep.sign_test(9, 10) == 22 / 1024 and ep.sign_test(1, 10) == 22 / 1024 and ep.sign_test(5, 10) == 1.0,
           "sign test: 9 of 10 gives 2 * 11 / 1024, 5 of 10 gives 1")


def check_engine(lr, ep, binary, tmp):
    profile, run = tmp / "events.toml", tmp / "run"
    profile.write_text(PROFILE)
    done = subprocess.run([binary, "run", str(profile), "--out", str(run)], capture_output=True, text=True)
    expect(done.returncode == 0, f"jamdem run {profile.name}" + (f": {done.stderr}" if done.returncode else ""))
    with h5py.File(run / "series.h5", "r") as f:
        k, density = float(f.attrs["stiffness"]), float(f.attrs["density"])
        n_events = len(f["events/phi_start"])
    from analysis_io import text
    _, waits = ep.run_waits(run, 1000)
    expect(len(waits) >= 6, f"{len(waits)} waits between {n_events} events")
    with h5py.File(run / "series.h5", "r") as f:
        before, after = f["events/snapshot_before"][()], f["events/snapshot_after"][()]
    snapshot = lambda index: run / "snapshots" / f"snapshot-{int(index):06d}.h5"  # noqa: E731
    for w in waits:
        e = w["event"]
        kinds, steps = [], []
        for index in (after[e - 1], before[e], after[e]):
            with h5py.File(snapshot(index), "r") as f:
                kinds.append(text(f.attrs["kind"]))
                steps.append(int(f.attrs["step"]))
        expect(kinds == ["after_event", "before_event", "after_event"] and steps[0] < steps[1] < steps[2],
               f"event {e}: its wait runs from step {steps[0]} (after event {e - 1}) to {steps[1]} "
               f"(before it), the event to {steps[2]}")
    first = waits[0]
    c = lr.compare(snapshot(before[first["event"]]), k, density, -2e-6)
    expect(abs(first["NA_B"] / (c["K_pred"] / c["K_a"]) - 1) < 1e-9,
           f"NA at a snapshot is linear_response's K_pred / K_a ({first['NA_B']:.4g})")
    ratio = np.array([w["NA_B"] / w["NA_A"] for w in waits])
    expect(np.median(ratio) > 1.5 and np.mean(ratio > 1) >= 0.6,
           f"the response softens across the waits: NA_B / NA_A median {np.median(ratio):.2f}, "
           f"above 1 in {np.mean(ratio > 1):.2f}")
    lam_A, lam_B = np.array([w["lambda_A"] for w in waits]), np.array([w["lambda_B"] for w in waits])
    expect(np.median(lam_B) < 0.5 * np.median(lam_A),
           f"the lowest eigenvalue falls: median {np.median(lam_A):.2e} k -> {np.median(lam_B):.2e} k")
    overlap_B = np.median([w["overlap_B"] for w in waits])
    random = np.median([w["overlap_random"] for w in waits])
    expect(overlap_B > 5 * random,
           f"events start along the softest mode: median overlap {overlap_B:.3f} against {random:.3f} at random")


def main():
    binary, source = sys.argv[1], Path(sys.argv[2])
    sys.path.insert(0, str(source / "tools"))
    import event_precursors as ep
    import linear_response as lr
    check_softest_mode(lr, ep)
    check_sign_test(ep)
    with tempfile.TemporaryDirectory(prefix="jamdem-event-precursors-") as tmp:
        check_engine(lr, ep, binary, Path(tmp))


if __name__ == "__main__":
    main()
