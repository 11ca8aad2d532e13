#!/usr/bin/python3
"""End-to-end check of what a user opens: run a short campaign with events
(tests/eventful.toml), then

  - RUN/snapshots.xdmf parses as XML, is a temporal collection whose times
    increase, and every DataItem names an HDF5 file and dataset that exist,
    with the stated dimensions and precision (what ParaView needs to load it);
  - a copy with one wrong dimension, or a missing dataset, is rejected (so the
    check can fail);
  - tools/plot.py draws every figure, the event displacement field included,
    and each run figure's plotted lines and zoom window (tools/plot.py
    --dump-data) are the series' values and the window around the series'
    own first K < 1; the event field is drawn for the event with most
    participants, in its snapshot's box;
  - tools/summary_table.py reads steps, wall time (all sittings of a
    resumed run) and speed from a run's log.

With --paraview, instead: ParaView's own reader (pvpython; Debian: paraview,
python3-paraview) reads every time step as N points and N vertex cells with
the three arrays. Without pvpython it exits with status 77 at once, which
ctest reports as a skip.

    tests/check_outputs.py JAMDEM_BINARY SOURCE_DIR [--paraview]
"""
import json
import shutil
import subprocess
import tomllib
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np

def xdmf_problems(xdmf):
    """Everything wrong with an XDMF file of snapshots, as messages (empty: fine)."""
    problems = []
    root = ET.parse(xdmf).getroot()
    collection = root.find("Domain/Grid")
    if collection is None or collection.get("CollectionType") != "Temporal":
        return [f"{xdmf}: no temporal collection under Domain"]
    grids = collection.findall("Grid")
    if not grids:
        problems.append(f"{xdmf}: no snapshot grids")
    times = []
    for grid in grids:
        name = grid.get("Name")
        times.append(float(grid.find("Time").get("Value")))
        topology = grid.find("Topology")
        n = int(topology.get("NumberOfElements"))
        if topology.get("TopologyType") != "Polyvertex":
            problems.append(f"{name}: topology {topology.get('TopologyType')}, not Polyvertex")
        items = (grid.findall("Topology/DataItem") + grid.findall("Geometry/DataItem")
                 + grid.findall("Attribute/DataItem"))
        if len(items) != 5:
            problems.append(f"{name}: {len(items)} data items, expected connectivity, geometry and 3 attributes")
        for item in items:
            dims = tuple(int(k) for k in item.get("Dimensions").split())
            if dims[0] != n:
                problems.append(f"{name}: {item.text} has {dims[0]} rows for {n} points")
            file, _, dataset = item.text.strip().partition(":")
            path = xdmf.parent / file
            if not path.is_file():
                problems.append(f"{name}: {path} does not exist")
                continue
            with h5py.File(path, "r") as f:
                if dataset not in f:
                    problems.append(f"{name}: {file} has no dataset {dataset}")
                    continue
                data = f[dataset]
                if data.shape != dims:
                    problems.append(f"{name}: {item.text} has shape {data.shape}, the XDMF says {dims}")
                kind = {"Float": "f", "Int": "i"}[item.get("NumberType")]
                if data.dtype.itemsize != int(item.get("Precision")) or data.dtype.kind != kind:
                    problems.append(f"{name}: {item.text} is {data.dtype}, "
                                    f"the XDMF says {item.get('NumberType')} {item.get('Precision')}")
    if times != sorted(times) or len(set(times)) != len(times):
        problems.append(f"{xdmf}: snapshot times do not increase: {times}")
    return problems


# Run by pvpython: read the XDMF file, print one line per time step.
PARAVIEW_READ = """
import sys
from paraview.simple import OpenDataFile, UpdatePipeline, servermanager
reader = OpenDataFile(sys.argv[1])
for t in reader.TimestepValues:
    UpdatePipeline(time=t, proxy=reader)
    data = servermanager.Fetch(reader)
    data = data.GetBlock(0) if data.IsA("vtkMultiBlockDataSet") else data
    arrays = sorted(data.GetPointData().GetArrayName(k) for k in range(data.GetPointData().GetNumberOfArrays()))
    print("step", data.GetNumberOfPoints(), data.GetNumberOfCells(), ",".join(arrays))
"""


def paraview_problems(xdmf, particles, grids):
    """What ParaView's own XDMF reader makes of the file."""
    pvpython = shutil.which("pvpython")
    script = xdmf.parent / "read.py"
    script.write_text(PARAVIEW_READ)
    out = subprocess.run([pvpython, "--force-offscreen-rendering", str(script), str(xdmf)],
                         capture_output=True, text=True, timeout=300).stdout
    steps = [line.split()[1:] for line in out.splitlines() if line.startswith("step ")]
    want = [str(particles), str(particles), "diameter,nonaffine_displacement,nonaffine_velocity"]
    problems = [f"ParaView read {len(steps)} time steps of {grids}"] if len(steps) != grids else []
    problems += [f"ParaView read {s}, expected {want}" for s in steps if s != want]
    return problems


def figure_problems(run, plots):
    """Where the run figures' dumped data (tools/plot.py --dump-data) differ from
    what series.h5 and the snapshots hold, as messages (empty: fine)."""
    with h5py.File(run / "series.h5", "r") as f:
        s = {k: f["series"][k][()] for k in ("phi", "pressure", "energy_ratio", "coordination",
                                               "coordination_nonrattler", "bulk_modulus")}
        e = {k: f["events"][k][()] for k in ("participant_fraction", "participants", "pressure_before",
                                               "pressure_after", "snapshot_after")}
        reduced = float(f.attrs["mean_diameter"]) / float(f.attrs["stiffness"])
        d = float(f.attrs["mean_diameter"])
    K = s["energy_ratio"]
    first = next(i for i in range(1, len(K)) if K[i - 1] >= 1 and K[i] < 1)
    zoom = (s["phi"][first] - 0.01, s["phi"][first] + 0.03)
    full = np.ones(len(K), bool)
    in_zoom = (s["phi"] >= zoom[0]) & (s["phi"] <= zoom[1])
    shown = np.isfinite(K) & (K > 0)
    known = np.isfinite(s["bulk_modulus"])
    # Each panel's curves: (x, y) of its lines in order, of the rows kept.
    curves = {"pressure": lambda k: [(s["phi"][k], s["pressure"][k] * reduced)],
              "energy_ratio": lambda k: [(s["phi"][k], np.where(shown, K, np.nan)[k])],
              "coordination": lambda k: [(s["phi"][k], s["coordination_nonrattler"][k]),
                                         (s["phi"][k], s["coordination"][k])],
              "bulk_modulus": lambda k: [(s["phi"][k & known], s["bulk_modulus"][k & known] * reduced)]}
    panels = {name: [(name, full), (name, in_zoom)] for name in curves}
    panels["overview"] = [(name, full) for name in curves]
    panels["overview_zoom"] = [(name, in_zoom) for name in curves]
    problems = []
    for figure, expected in panels.items():
        axes = json.loads((plots / f"{figure}.json").read_text())["axes"]
        if len(axes) != len(expected):
            problems.append(f"{figure}.png: {len(axes)} panels, expected {len(expected)}")
            continue
        for ax, (name, rows) in zip(axes, expected):
            if rows is in_zoom and not np.allclose(ax["xlim"], zoom, rtol=0, atol=1e-12):
                problems.append(f"{figure}.png: {name} zoom {ax['xlim']}, the series' first K < 1 gives {zoom}")
            for k, (x, y) in enumerate(curves[name](rows)):
                line = ax["lines"][2 * k if name == "energy_ratio" else k]  # K_a's dashed lines between
                if not (np.array_equal(line["x"], x) and np.allclose(line["y"], y, rtol=1e-12, equal_nan=True)):
                    problems.append(f"{figure}.png: the {name} panel's line {k} is not the series'")
    events = json.loads((plots / "events.json").read_text())["axes"]
    drop = (e["pressure_after"] - e["pressure_before"]) * reduced
    line = events[2]["lines"][0]
    if not (np.array_equal(line["x"], e["participant_fraction"]) and np.allclose(line["y"], drop, rtol=1e-12)):
        problems.append("events.png: the pressure drops are not the catalogue's")
    largest = int(np.argmax(e["participants"]))
    with h5py.File(run / "snapshots" / f"snapshot-{int(e['snapshot_after'][largest]):06d}.h5", "r") as f:
        box = float(f.attrs["box_length"]) / d
    field = json.loads((plots / "event_field.json").read_text())["axes"]
    if not np.allclose(field[0]["xlim"], (0, box), rtol=1e-12):
        problems.append(f"event_field.png: slab of width {field[0]['xlim']}, the largest event's box is {box}")
    return problems


def expect(condition, message):
    if not condition:
        sys.exit(f"FAILED: {message}")


def check_paraview(binary, source):
    if shutil.which("pvpython") is None:
        print("pvpython not found: ParaView's own reader is not checked (install paraview and python3-paraview)")
        sys.exit(77)
    with tempfile.TemporaryDirectory(prefix="jamdem-paraview-") as tmp:
        run = Path(tmp) / "run"
        subprocess.run([binary, "run", str(source / "tests" / "eventful.toml"), "--out", str(run)], check=True,
                       stderr=subprocess.DEVNULL)
        xdmf = run / "snapshots.xdmf"
        grids = len(ET.parse(xdmf).getroot().findall("Domain/Grid/Grid"))
        found = paraview_problems(xdmf, 300, grids)
        expect(not found, "\n".join(found))
        print(f"ParaView reads all {grids} time steps as 300 points and 300 vertex cells")


def main():
    binary, source = sys.argv[1], Path(sys.argv[2])
    if sys.argv[3:] == ["--paraview"]:
        return check_paraview(binary, source)
    with tempfile.TemporaryDirectory(prefix="jamdem-outputs-") as tmp:
        tmp = Path(tmp)
        run = tmp / "run"
        subprocess.run([binary, "run", str(source / "tests" / "eventful.toml"), "--out", str(run)], check=True,
                       stderr=subprocess.DEVNULL)
        xdmf = run / "snapshots.xdmf"
        problems = xdmf_problems(xdmf)
        expect(not problems, "\n".join(problems))
        grids = len(ET.parse(xdmf).getroot().findall("Domain/Grid/Grid"))
        expect(grids == len(list((run / "snapshots").glob("snapshot-*.h5"))), "the XDMF lists every snapshot")
        with h5py.File(run / "series.h5", "r") as f:
            expect(len(f["events/start_step"]) >= 1, "the campaign has an event (else choose a slower rate)")
        print(f"{xdmf}: {grids} snapshots, all datasets present with the stated shapes")

        # The check rejects a broken index.
        text = xdmf.read_text()
        for broken, sign in ((text.replace('Dimensions="300 3"', 'Dimensions="301 3"', 1), "301"),
                             (text.replace(":/diameter<", ":/radius<", 1), "no dataset /radius")):
            bad = run / "broken.xdmf"  # beside the original, so that its relative paths hold
            bad.write_text(broken)
            found = xdmf_problems(bad)
            expect(found and all(sign in f for f in found), f"the check finds the damage '{sign}': {found}")

        plots = tmp / "plots"
        subprocess.run(["/usr/bin/python3", str(source / "tools" / "plot.py"), str(run), "--out", str(plots),
                        "--dump-data"], check=True, stdout=subprocess.DEVNULL)
        for name in ("overview", "overview_zoom", "pressure", "energy_ratio", "coordination", "bulk_modulus",
                     "events", "event_field"):
            png = plots / f"{name}.png"
            expect(png.is_file() and png.stat().st_size > 10000, f"tools/plot.py drew {png.name}")
        problems = figure_problems(run, plots)
        expect(not problems, "\n".join(problems))
        # The check finds a figure that does not show the series.
        data = json.loads((plots / "pressure.json").read_text())
        data["axes"][0]["lines"][0]["y"][3] *= 1.001
        (plots / "pressure.json").write_text(json.dumps(data))
        expect(any("pressure.png" in p for p in figure_problems(run, plots)), "the check finds a wrong curve")
        print(f"tools/plot.py drew {len(list(plots.glob('*.png')))} figures, showing the series' values")
        check_summary_table(source, run, tmp)
        check_campaign(binary, source, tmp)


def check_summary_table(source, run, tmp):
    """tools/summary_table.py's steps, wall time and speed from a run's log:
    one sitting's, and all sittings' where a resumed run's last line names them."""
    sys.path.insert(0, str(source / "tools"))
    import summary_table
    steps, wall, speed = summary_table.log_figures(run)
    expect(steps > 0 and 0 < wall < 600 and speed > 0, f"summary_table reads the run's log: {steps} steps, {wall} s")
    resumed = tmp / "resumed"
    resumed.mkdir()
    (resumed / "log.txt").write_text("done: 651410 steps, 152 rows in 9s (all sittings: 2h05m), 1.51e+07 "
                                     "particle-steps/s, 343 neighbour rebuilds, 1 checkpoints in 0.01 s (0.11% of the wall time)\n")
    figures = summary_table.log_figures(resumed)
    expect(figures == (651410, 7500.0, 1.51e7), f"and a resumed run's wall time over its sittings: {figures}")


def check_campaign(binary, source, tmp):
    """A two-seed campaign: ensemble.toml agrees with the runs' own summaries
    and event catalogues, and tools/plot.py draws the ensemble figures."""
    plan = tmp / "plan.toml"
    plan.write_text(f'[plan]\nprofile = "{source / "tests" / "eventful.toml"}"\n[axes]\nscene.seed = [5, 6]\n')
    campaign = tmp / "campaign"
    subprocess.run([binary, "campaign", "run", str(plan), "--out", str(campaign)], check=True,
                   stderr=subprocess.DEVNULL)
    ensemble = tomllib.loads((campaign / "ensemble.toml").read_text())["ensemble"]
    expect(len(ensemble) == 1 and ensemble[0]["seeds"] == ["5", "6"], f"one ensemble of seeds 5, 6: {ensemble}")
    e = ensemble[0]
    phi_J = [tomllib.loads((campaign / "runs" / f"seed-{s}" / "summary.toml").read_text())["jamming"]["phi_J"]
             for s in (5, 6)]
    expect(abs(e["phi_J"]["mean"] - sum(phi_J) / 2) < 1e-15, f"mean phi_J {e['phi_J']} of {phi_J}")
    expect(abs(e["phi_J"]["sem"] - abs(phi_J[0] - phi_J[1]) / 2) < 1e-15, f"standard error of phi_J {e['phi_J']}")
    sizes = []
    for s in (5, 6):
        with h5py.File(campaign / "runs" / f"seed-{s}" / "series.h5", "r") as f:
            complete = f["events/truncated"][()] == 0
            sizes += list(f["events/participant_fraction"][()][complete])
    expect(e["pooled"]["participant_fraction"] == sizes, "the pooled event sizes are the runs' complete events")
    plots = tmp / "campaign-plots"
    subprocess.run(["/usr/bin/python3", str(source / "tools" / "plot.py"), str(campaign), "--out", str(plots)],
                   check=True, stdout=subprocess.DEVNULL)
    for name in ("ensemble", "ensemble_zoom", "ensemble_events", "ensemble_observables"):
        png = plots / f"{name}.png"
        expect(png.is_file() and png.stat().st_size > 10000, f"tools/plot.py drew {png.name} for the campaign")
    # Two campaigns in one set of figures, chosen by rate (here the same
    # campaign twice: its copy's ensemble.toml names the same runs).
    rate = "-3e-05"  # tests/eventful.toml's, a number and no label
    twin = tmp / "campaign-twin"
    shutil.copytree(campaign, twin)
    both = tmp / "both-plots"
    subprocess.run(["/usr/bin/python3", str(source / "tools" / "plot.py"), str(campaign), str(twin), f"--rate={rate}",
                    "--out", str(both)], check=True, stdout=subprocess.DEVNULL)
    for name in ("ensemble", "ensemble_zoom", "ensemble_events", "ensemble_observables"):
        expect((both / f"{name}.png").is_file(), f"tools/plot.py drew {name}.png for two campaigns at rate {rate}")
    refused = subprocess.run(["/usr/bin/python3", str(source / "tools" / "plot.py"), str(campaign), "--rate",
                              "XXXXS", "--out", str(tmp / "no-plots")], capture_output=True, text=True)
    expect(refused.returncode != 0 and f"theirs: {rate}" in refused.stderr and not (tmp / "no-plots").exists(),
           f"a rate no ensemble has is refused, naming theirs: {refused.stderr.strip()}")
    print(f"campaign: ensemble.toml agrees with its {len(sizes)} events and 2 summaries; 4 ensemble figures, "
          f"and 4 of two campaigns at rate {rate}")


if __name__ == "__main__":
    main()
