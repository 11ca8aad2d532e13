"""The run directories that the analysis tools' arguments name (a module of tools/)."""
from pathlib import Path


def run_dirs(paths):
    """Each path's runs: the path itself if it holds series.h5, else a campaign's runs/*/ that do.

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
    return out
