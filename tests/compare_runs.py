#!/usr/bin/python3
"""Are two finished runs the same to the bit?

    tests/compare_runs.py RUN_A RUN_B

Compares every dataset of RUN/series.h5 (the series and the event catalogue)
and every dataset of each run's newest checkpoint (the particle arrays, the
generator, the detectors' memories) by shape, type and bytes, and the
checkpoints' steps. Prints one line per difference and a verdict; exit
status 0 when the runs are bitwise equal, 1 when not. Attributes are not
compared: they name the ISA path, the revision and the like, which may
differ between runs that computed the same bits.

Used by .ci/run (the portable leg: JAMDEM_ISA=x86-64 against the native
path) and bench/soak (a killed and resumed campaign against one that ran
through). Debian's Python (/usr/bin/python3) has h5py and numpy.
"""
import pathlib
import sys

import h5py


def datasets(path):
    """{name: (shape, dtype, bytes)} of every dataset in an HDF5 file."""
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                data = obj[()]
                out[name] = (obj.shape, str(obj.dtype), data.tobytes() if hasattr(data, "tobytes") else bytes(data))
        f.visititems(visit)
    return out


def checkpoints(run):
    return sorted(pathlib.Path(run).glob("checkpoint-[0-9]*.h5"))


def has_checkpoint(run):
    return bool(checkpoints(run))


def newest_checkpoint(run):
    files = checkpoints(run)
    if not files:
        raise SystemExit(f"compare_runs: {run} holds no checkpoint")
    return files[-1]


def differences(a, b, what):
    """Lines naming each dataset that differs between the files a and b."""
    da, db = datasets(a), datasets(b)
    lines = [f"{what}: {name} only in {a if name in da else b}" for name in sorted(set(da) ^ set(db))]
    for name in sorted(set(da) & set(db)):
        (sa, ta, va), (sb, tb, vb) = da[name], db[name]
        if sa != sb or ta != tb:
            lines.append(f"{what}: {name} is {sa} {ta} in one run and {sb} {tb} in the other")
        elif va != vb:
            lines.append(f"{what}: {name} differs in its values")
    return lines


def series_rows(run):
    with h5py.File(pathlib.Path(run) / "series.h5", "r") as f:
        return f["series/step"].shape[0]


def compare(run_a, run_b):
    """Every difference between two runs' series and final checkpoints."""
    lines = differences(pathlib.Path(run_a) / "series.h5", pathlib.Path(run_b) / "series.h5", "series.h5")
    ca, cb = newest_checkpoint(run_a), newest_checkpoint(run_b)
    if ca.name != cb.name:
        lines.append(f"newest checkpoints at other steps: {ca.name} and {cb.name}")
    lines += differences(ca, cb, "final checkpoint")
    return lines


def main():
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    lines = compare(sys.argv[1], sys.argv[2])
    for line in lines:
        print(line)
    rows = series_rows(sys.argv[1])
    print(f"compare_runs: {'bitwise equal' if not lines else 'DIFFERENT'} "
          f"({rows} series rows, {newest_checkpoint(sys.argv[1]).name})")
    sys.exit(1 if lines else 0)


if __name__ == "__main__":
    main()
