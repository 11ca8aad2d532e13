#!/usr/bin/python3
"""Markdown tables comparing runs, from their RUN/summary.toml (`jamdem analyze`)
and RUN/log.txt (wall time over the run's sittings, and the speed of the last).

    tools/summary_table.py RUN [RUN ...]

Run `jamdem analyze RUN...` first. Reduced units: p0 and B times <d>/k_n.
"""
import re
import sys
import tomllib
from pathlib import Path


def decade(summary, k, key):
    """A K_baseline field at decade k of phi - phi_J ('' where absent)."""
    for row in summary.get("K_baseline", []):
        if row["phi_minus_phi_J_decade"] == k and key in row:
            return row[key]
    return None


def fmt(x, spec):
    return "–" if x is None else format(x, spec)


def seconds(duration):
    """Seconds of a duration as the log writes it: 42s, 12m05s, 3h20m."""
    parts = re.fullmatch(r"(?:(\d+)h)?(?:(\d+)m)?(?:([\d.]+)s)?", duration)
    return sum(float(v or 0) * w for v, w in zip(parts.groups(), (3600, 60, 1)))


def log_figures(run):
    """(steps, wall seconds, particle-steps/s) from the last 'done:' line of
    log.txt; the wall time of all the run's sittings where it names it (a
    resumed run), else of the last."""
    done = [line for line in (run / "log.txt").read_text().splitlines() if "done:" in line]
    if not done:
        return None, None, None
    m = re.search(r"done: (\d+) steps, \d+ rows in (\S+)(?: \(all sittings: (\S+)\))?, (\S+) particle-steps/s", done[-1])
    return int(m.group(1)), seconds(m.group(3) or m.group(2)), float(m.group(4))


def main():
    runs = [Path(r) for r in sys.argv[1:]]
    if not runs:
        sys.exit(__doc__)
    rows = []
    for run in runs:
        path = run / "summary.toml"
        if not path.is_file():
            sys.exit(f"error: {path} not found: run `jamdem analyze {run}` first")
        s = tomllib.loads(path.read_text())
        profile = tomllib.loads((run / "profile.toml").read_text())
        steps, wall, speed = log_figures(run)
        first = (s.get("state_line") or [{}])[0]
        sizes = s.get("event_sizes", {})
        rows.append({
            "run": run.name, "N": profile["scene"]["particles"], "rate": profile["protocol"]["rate"],
            "steps": steps, "wall": wall, "speed": speed, "events": s["events"],
            "truncated": sizes.get("truncated", 0), "phi_J": s["jamming"].get("phi_J"),
            "phi_6": s["jamming"].get("phi_isostatic"), "C": s["jamming"].get("coordination_nonrattler"),
            "p0": first.get("p0_reduced"), "line_phi_J": first.get("phi_J"),
            "K2": decade(s, -2, "median_K"), "KKa2": decade(s, -2, "median_K_over_K_a"),
            "B2": decade(s, -2, "median_B_reduced"), "K3": decade(s, -3, "median_K"),
            "fraction": sizes.get("participant_fraction_median"), "fmax": sizes.get("participant_fraction_max"),
            "spanning": sizes.get("system_spanning"), "interval": sizes.get("mean_phi_interval"),
        })
    print("| run | N | rate | steps | wall | particle-steps/s | phi_J (K = 1) | phi (C* = 6) | C* at phi_J "
          "| p0 <d>/k_n, first stretch | its phi_J |")
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        wall = "–" if r["wall"] is None else (f"{r['wall']:.0f} s" if r["wall"] < 600 else f"{r['wall'] / 60:.1f} min")
        print(f"| {r['run']} | {r['N']} | {r['rate']} | {fmt(r['steps'], '.3g')} | {wall} | {fmt(r['speed'], '.3g')} "
              f"| {fmt(r['phi_J'], '.4f')} | {fmt(r['phi_6'], '.4f')} | {fmt(r['C'], '.2f')} | {fmt(r['p0'], '.3f')} "
              f"| {fmt(r['line_phi_J'], '.4f')} |")
    print()
    print("| run | K at phi - phi_J in [1e-3, 1e-2) | K in [1e-2, 1e-1) | K / K_a there | B <d>/k_n there "
          "| events (truncated) | median / max participant fraction | > 50% of N | mean phi between events |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['run']} | {fmt(r['K3'], '.2g')} | {fmt(r['K2'], '.2g')} | {fmt(r['KKa2'], '.3g')} "
              f"| {fmt(r['B2'], '.3f')} | {r['events']} ({r['truncated']}) "
              f"| {fmt(r['fraction'], '.3f')} / {fmt(r['fmax'], '.3f')} | {fmt(r['spanning'], 'd')} "
              f"| {fmt(r['interval'], '.4f')} |")


if __name__ == "__main__":
    main()
