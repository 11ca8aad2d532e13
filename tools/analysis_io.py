"""What the analysis tools of tools/ read and write: the run directories their arguments name, their summaries."""
import math
from pathlib import Path


def run_dirs(paths, only_finished=False):
    """Each path's runs: the path itself if it holds series.h5, else a campaign's runs/*/ that do.

    With only_finished, only the runs that have finished (RUN/summary.toml, written at a run's end).
    Raises ValueError naming a path that is neither a run nor a campaign directory.
    """
    out = []
    for d in map(Path, paths):
        if (d / "series.h5").is_file():
            out.append(d)
        elif (d / "runs").is_dir():
            out += sorted(r for r in (d / "runs").iterdir() if (r / "series.h5").is_file())
        else:
            raise ValueError(f"{d}: neither a run directory (series.h5) nor a campaign directory (runs/)")
    return [d for d in out if (d / "summary.toml").is_file()] if only_finished else out


def text(value):
    """A string attribute of series.h5 (h5py gives bytes)."""
    return value.decode() if isinstance(value, bytes) else str(value)


def rate_group(attrs):
    """A run's rate label from its series.h5 attributes: AQS for a quasi-static
    run, the rate itself (as -3e-05) for one given as a number."""
    if text(attrs.get("driving", "strain")) == "quasistatic":
        return "AQS"
    label = text(attrs.get("rate_label", ""))
    return label or (f"{float(attrs['rate']):g}" if "rate" in attrs else "")


def toml_number(x):
    """A float for a TOML file (nan where not finite)."""
    return f"{x:.6g}" if math.isfinite(x) else "nan"


def write_summaries(out, table, toml):
    """summary.md (the markdown table) and summary.toml into directory `out`, and the table on stdout."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.md").write_text(table)
    (out / "summary.toml").write_text(toml)
    print(table)
    print(f"written: {out}/summary.md, summary.toml")
