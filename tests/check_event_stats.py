#!/usr/bin/python3
"""Check of tools/event_stats.py on synthetic campaigns whose answers are known.

One campaign directory of series.h5 files written here, four groups (by the
rate_label attribute) of eight seeds each, events after a known phi_J:

  - P: a Poisson process of events at uniform random centres: the waiting
    strain's CV is about 1, the KS test does not reject the exponential, the
    triggering ratio is about 1 and consecutive events lie as far apart as
    random pairs;
  - C: clusters (a Poisson process of parents, each followed within a small
    fraction of the mean wait by a few offspring close to it in space):
    CV and triggering ratio well above 1, consecutive events close, closer
    than their radii of gyration. The parents lie within 0.02 L of the
    periodic face x = 0, so a cluster straddles it and only minimum-image
    distances find it close;
  - R: regular events (constant waiting strain, a little jitter): CV well
    below 1, the exponential rejected, no next event within a quarter of the
    mean wait;
  - D: memoryless quiet strains between events that last as long: from
    the start CV and triggering ratio below 1 (dead time), from the end
    about 1.

Each run also has an event before phi_J and a truncated one at its end
(both left out), and one run a summary.toml whose phi_J is used instead of
the series'. The participant fractions are uniform in [0.001, 0.5), so P's
rate (2000 events per unit phi) keeps 98% of its events at 1% and 80% at
10%. Two of P's run directories named alone with --window 0.66 0.68 count
exactly their events that start in it, over 0.02 of strain each. A
directory without runs, and runs without events, are refused with a clear
error.

    tests/check_event_stats.py SOURCE_DIR
"""
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import h5py
import numpy as np

N = 1000
ROW_PHI = 1e-5  # the series' resolution
PHI_FROM, PHI_JAM, PHI_TO = 0.60, 0.64, 0.70
SEEDS = range(1, 9)


def series_rows():
    phi = PHI_FROM + ROW_PHI * np.arange(round((PHI_TO - PHI_FROM) / ROW_PHI) + 1)
    return {"step": 10 * np.arange(len(phi)), "phi": phi,
            "box_length": (N * np.pi / 6 / phi) ** (1 / 3),  # unit diameters
            "energy_ratio": np.where(phi < PHI_JAM, 10.0, 0.01), "leg": np.zeros(len(phi), np.int64)}


def expected_phi_J(rows):
    """Where the series' K falls from 10 to 0.01, interpolated in log K."""
    i = np.argmax(rows["energy_ratio"] < 1)
    return rows["phi"][i - 1] + np.log(10) / (np.log(10) - np.log(0.01)) * ROW_PHI


def step_at(phi):
    return (10 * np.round((phi - PHI_FROM) / ROW_PHI)).astype(np.int64)


def poisson(rng, rate):
    n = rng.poisson(rate * (PHI_TO - PHI_JAM))
    return np.sort(rng.uniform(PHI_JAM + 1e-3, PHI_TO, n))


def uniform(rng, t, duration):
    return t, np.full(len(t), duration), rng.random((len(t), 3))


def process(kind, rng):
    """Event start phis, durations and fractional centres."""
    if kind == "P":
        return uniform(rng, poisson(rng, 2000), 2 * ROW_PHI)
    if kind == "R":
        t = np.arange(PHI_JAM + 1e-3, PHI_TO, 5e-4)
        return uniform(rng, t + rng.uniform(-2e-5, 2e-5, len(t)), 2 * ROW_PHI)
    if kind == "D":  # memoryless quiet strains between events that last as long
        quiet = rng.exponential(5e-4, 200)
        return uniform(rng, PHI_JAM + 1e-3 + np.cumsum(quiet + 5e-4) - 5e-4, 5e-4)
    parents = poisson(rng, 500)
    t, s = [], []
    for p in parents:
        centre = np.array([rng.uniform(-0.02, 0.02), rng.random(), rng.random()])
        kids = 1 + rng.poisson(3)
        t += list(p + np.concatenate([[0], np.cumsum(rng.exponential(2e-5, kids - 1))]))
        s += list(centre + rng.normal(0, 0.02, (kids, 3)))
    order = np.argsort(t)
    return np.array(t)[order], np.zeros(len(t)), (np.array(s)[order]) % 1.0


def events_of(kind, rng, rows):
    t, duration, s = process(kind, rng)
    inside = t + duration < PHI_TO - 2e-4
    t, duration, s = t[inside], duration[inside], s[inside]
    # Outside the statistics: one event before jamming, one truncated at the end.
    t = np.concatenate([[0.62], t, [PHI_TO - 1e-4]])
    end = np.minimum(t + np.concatenate([[0], duration, [0]]), PHI_TO)
    s = np.vstack([[[0.5, 0.5, 0.5]], s, [[0.5, 0.5, 0.5]]])
    rg = np.full(len(t), 0.05)
    n = len(t)
    truncated = np.zeros(n, np.int64)
    truncated[-1] = 1
    L_end = np.interp(end, rows["phi"], rows["box_length"])
    p_before = rng.uniform(1e-3, 2e-3, n)
    return {"start_step": step_at(t), "end_step": step_at(end), "phi_start": t, "phi_end": end,
            "pressure_before": p_before, "pressure_after": p_before * rng.uniform(0.5, 1.0, n),
            "coordination_before": np.full(n, 6.1), "coordination_after": np.full(n, 6.0),
            "participants": np.full(n, 10, np.int64), "participant_fraction": rng.uniform(0.001, 0.5, n),
            "radius_of_gyration": rg * L_end, "center": s * L_end[:, None], "truncated": truncated,
            "leg": np.zeros(n, np.int64), **contacts_of(kind, n)}


def contacts_of(kind, n):
    """Contacts broken and made: 6 and 7 at odd indices, none at even ones, 100 at the two events left
    out; R's catalogues predate the counts (no columns)."""
    if kind == "R":
        return {}
    odd = np.arange(n) % 2
    broken, made = 6 * odd, 7 * odd
    broken[[0, -1]] = made[[0, -1]] = 100
    return {"contacts_broken": broken.astype(np.int64), "contacts_made": made.astype(np.int64)}


def write_run(run_dir, kind, seed, events):
    run_dir.mkdir(parents=True)
    rows = series_rows()
    with h5py.File(run_dir / "series.h5", "w") as f:
        f.attrs.update({"particles": N, "rate_label": kind, "seed": seed, "mean_diameter": 1.0, "stiffness": 1.0})
        for name, values in rows.items():
            f[f"series/{name}"] = values
        catalogue = events_of(kind, np.random.default_rng(100 * seed + ord(kind)), rows)
        for name, values in catalogue.items():
            f[f"events/{name}"] = values if events else values[:0]
    (run_dir / "profile.toml").write_text(f'[protocol]\nrate = "{kind}"\n')


def run_tool(source, *args):
    return subprocess.run(["/usr/bin/python3", str(source / "tools/event_stats.py"), *map(str, args)],
                          capture_output=True, text=True)


def check(condition, message, failures):
    print(("ok    " if condition else "FAIL  ") + message)
    if not condition:
        failures.append(message)


def check_groups(groups, failures):
    P, C, R, D = (groups[k] for k in "PCRD")
    for kind, g in groups.items():
        check(g["truncated_skipped"] == len(SEEDS), f"{kind}: one truncated event per run left out", failures)
    phi_J = expected_phi_J(series_rows())
    check(P["phi_J_source"][0] == "summary.toml" and P["phi_J"][0] == 0.645,
          "P seed 1: phi_J from its summary.toml", failures)
    check(all(s == "series" for s in P["phi_J_source"][1:]) and np.allclose(P["phi_J"][1:], phi_J, atol=1e-12),
          f"P: phi_J where K falls through 1 ({phi_J:.6f})", failures)
    cv, trig = P["waiting"]["cv"], {t["window_over_mean_wait"]: t for t in P["triggering"]}
    check(abs(cv["value"] - 1) < 0.1 and cv["ci_low"] < 1 < cv["ci_high"], f"P: CV {cv['value']:.3f} ~ 1", failures)
    check(P["waiting"]["ks_p_value"] > 0.01, f"P: KS p {P['waiting']['ks_p_value']:.3f} keeps the exponential", failures)
    for w in (0.25, 0.5):
        check(0.8 < trig[w]["value"] < 1.2, f"P: triggering ratio at {w} x mean wait {trig[w]['value']:.3f} ~ 1",
              failures)
    d = P["distance"]["consecutive_over_random"]["value"]
    check(0.9 < d < 1.1, f"P: consecutive / random-pair distance {d:.3f} ~ 1", failures)
    check(abs(P["distance"]["mean_uniform_over_L"] - 0.4803) < 0.005, "uniform points: mean distance 0.480 L",
          failures)

    rates = {r["least_participant_fraction"]: r for r in P["rate_by_size"]}
    expected = 2000 * (PHI_TO - 2e-4 - PHI_JAM - 1e-3) / (PHI_TO - PHI_JAM)  # none in the first 1e-3 or last 2e-4
    check(abs(rates[0.0]["value"] / expected - 1) < 0.1 and rates[0.0]["ci_low"] < rates[0.0]["value"] < rates[0.0]["ci_high"],
          f"P: {rates[0.0]['value']:.0f} events per unit phi ~ {expected:.0f} (Poisson: 3% of 950 events)", failures)
    share = [rates[f]["value"] / rates[0.0]["value"] for f in (0.01, 0.1)]
    check(0.97 < share[0] < 0.99 and 0.76 < share[1] < 0.84,
          f"P: {share[0]:.3f} of them with at least 1% of the particles (0.980), {share[1]:.3f} with 10% (0.802)",
          failures)

    sizes = P["sizes"]
    check(2.9 < sizes["contacts_broken"]["value"] < 3.1 and 3.4 < sizes["contacts_made"]["value"] < 3.6
          and 0.48 < sizes["changed_no_contact"]["value"] < 0.52,
          f"P: contacts broken {sizes['contacts_broken']['value']:.3f} ~ 3, made "
          f"{sizes['contacts_made']['value']:.3f} ~ 3.5, half changed none "
          f"({sizes['changed_no_contact']['value']:.3f}), the left-out events not counted", failures)
    check(np.isnan(R["sizes"]["contacts_broken"]["value"]),
          "R: a catalogue without the counts has no contact statistics", failures)

    cv, trig = C["waiting"]["cv"], {t["window_over_mean_wait"]: t for t in C["triggering"]}
    check(cv["ci_low"] > 1.5, f"C: CV {cv['value']:.3f} [{cv['ci_low']:.3f}, ...] well above 1", failures)
    check(trig[0.25]["ci_low"] > 1.5, f"C: triggering ratio {trig[0.25]['value']:.3f} "
          f"[{trig[0.25]['ci_low']:.3f}, ...] well above 1", failures)
    d = C["distance"]
    check(d["consecutive_over_random"]["ci_high"] < 0.5,
          f"C: consecutive events close across the periodic face ({d['consecutive_over_random']['value']:.3f} "
          "of random pairs)", failures)
    check(d["consecutive_within_rg_sum"] > 0.6 > P["distance"]["consecutive_within_rg_sum"],
          f"C: consecutive events within their radii of gyration ({d['consecutive_within_rg_sum']:.2f}, "
          f"P: {P['distance']['consecutive_within_rg_sum']:.2f})", failures)

    cv, trig = R["waiting"]["cv"], {t["window_over_mean_wait"]: t for t in R["triggering"]}
    check(cv["ci_high"] < 0.3, f"R: CV {cv['value']:.3f} well below 1", failures)
    check(R["waiting"]["ks_p_value"] < 0.01, "R: KS rejects the exponential", failures)
    check(trig[0.25]["value"] < 0.2, f"R: no next event within a quarter of the wait ({trig[0.25]['value']:.3f})",
          failures)

    trig = {t["window_over_mean_wait"]: t for t in D["triggering"]}
    quiet = {t["window_over_mean_wait"]: t for t in D["quiet_triggering"]}
    check(D["waiting"]["cv"]["ci_high"] < 0.8 and abs(D["quiet_waiting"]["cv"]["value"] - 1) < 0.1,
          f"D: events lasting as long as the quiet strain: CV {D['waiting']['cv']['value']:.3f} from the start, "
          f"{D['quiet_waiting']['cv']['value']:.3f} ~ 1 from the end", failures)
    check(trig[0.25]["value"] < 0.2 and 0.8 < quiet[0.25]["value"] < 1.2,
          f"D: triggering ratio {trig[0.25]['value']:.3f} from the start, {quiet[0.25]['value']:.3f} ~ 1 from the end",
          failures)


def check_window(source, campaign, tmp, failures):
    runs = [campaign / "runs" / f"rate-P_seed-{seed}" for seed in (2, 3)]
    r = run_tool(source, *runs, "--window", 0.66, 0.68, "--no-figures", "--bootstrap", 10, "--out", tmp / "window")
    check(r.returncode == 0, "run directories and a window" + (f": {r.stderr}" if r.returncode else ""), failures)
    if r.returncode:
        return
    g = tomllib.loads((tmp / "window" / "summary.toml").read_text())["group"][0]
    inside = 0
    for run in runs:
        with h5py.File(run / "series.h5", "r") as f:
            t = f["events/phi_start"][:]
            inside += int(np.sum((t >= 0.66) & (t < 0.68) & (f["events/truncated"][:] == 0)))
    rate = g["rate_by_size"][0]
    check(g["runs"] == [run.name for run in runs] and g["events"] == inside and abs(rate["value"] - inside / 0.04) < 1e-9,
          f"--window 0.66 0.68: {g['events']} events of the two runs ({inside} start in it), "
          f"{rate['value']:.0f} per unit phi", failures)


def check_quasistatic(source, tmp, failures):
    run = tmp / "aqs" / "runs" / "seed-1"
    write_run(run, "P", 1, events=True)
    with h5py.File(run / "series.h5", "r+") as f:
        f.attrs["driving"], f.attrs["rate_label"] = "quasistatic", "S"  # a quasi-static profile keeps its unused rate
    r = run_tool(source, tmp / "aqs", "--no-figures", "--bootstrap", 10)
    groups = tomllib.loads((tmp / "aqs" / "event-stats" / "summary.toml").read_text())["group"] if r.returncode == 0 else []
    check([g["group"]["rate_label"] for g in groups] == ["AQS"], "a quasi-static run is grouped as AQS, not by its rate label",
          failures)


def check_errors(source, tmp, failures):
    empty = tmp / "empty"
    empty.mkdir()
    r = run_tool(source, empty)
    check(r.returncode != 0 and "holds no runs" in r.stderr, f"no runs: refused ({r.stderr.strip()})", failures)
    r = run_tool(source, empty, "--window", 0.66, 0.65)
    check(r.returncode == 2 and "LO must lie below HI" in r.stderr, f"a reversed window: refused ({r.stderr.strip()})",
          failures)
    quiet = tmp / "quiet"
    write_run(quiet / "runs" / "seed-1", "P", 1, events=False)
    r = run_tool(source, quiet, "--out", tmp / "quiet-out")
    check(r.returncode != 0 and "no events" in r.stderr, f"no events: refused ({r.stderr.strip()})", failures)


def main():
    source = Path(sys.argv[1])
    failures = []
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        campaign = tmp / "synthetic"
        for kind in "PCRD":
            for seed in SEEDS:
                write_run(campaign / "runs" / f"rate-{kind}_seed-{seed}", kind, seed, events=True)
        (campaign / "runs" / "rate-P_seed-1" / "summary.toml").write_text("[jamming]\nphi_J = 0.645\n")
        r = run_tool(source, campaign, "--bootstrap", 300)
        check(r.returncode == 0, "the tool runs" + (f": {r.stderr}" if r.returncode else ""), failures)
        if r.returncode == 0:
            out = campaign / "event-stats"
            summary = tomllib.loads((out / "summary.toml").read_text())
            check_groups({g["group"]["rate_label"]: g for g in summary["group"]}, failures)
            figures = [f"rate_label-{k}_particles-{N}-{f}.png" for k in "PCRD"
                       for f in ("distributions", "waiting", "distances")]
            check(all((out / f).is_file() for f in figures) and (out / "summary.md").is_file(),
                  "summary.md and every figure written", failures)
        r = run_tool(source, campaign, "--group-by", "protocol.rate", "--no-figures", "--bootstrap", 10,
                     "--out", tmp / "by-rate")
        groups = tomllib.loads((tmp / "by-rate" / "summary.toml").read_text())["group"] if r.returncode == 0 else []
        check(sorted(g["group"]["protocol.rate"] for g in groups) == list("CDPR"),
              "--group-by protocol.rate: the profile's groups", failures)
        r = run_tool(source, campaign, "--finished", "--no-figures", "--bootstrap", 10, "--out", tmp / "finished")
        groups = tomllib.loads((tmp / "finished" / "summary.toml").read_text())["group"] if r.returncode == 0 else []
        check([(g["group"]["rate_label"], len(g["runs"])) for g in groups] == [("P", 1)],
              "--finished: only the run with a summary.toml (P seed 1)", failures)
        check_window(source, campaign, tmp, failures)
        check_quasistatic(source, tmp, failures)
        check_errors(source, tmp, failures)
    if failures:
        sys.exit(f"{len(failures)} check(s) failed")


if __name__ == "__main__":
    main()
