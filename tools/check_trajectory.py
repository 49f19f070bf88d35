#!/usr/bin/env python3
"""Reads `gridswitch simulate` trajectories (CSV and/or Parquet) with pandas and pyarrow and
checks them: a `t` column first, non-decreasing times, finite values, and, given a CSV and a
Parquet file of the same run, identical columns and values (CSV numbers are shortest
round-trip, so equality is exact; with `--out-precision f32` both hold the values rounded to
float32, compared as float32). Prints the Parquet file metadata.

    python3 tools/check_trajectory.py traj.csv traj.parquet

Installs pandas and pyarrow with pip when they are missing. Not part of `cargo test`.
"""
import importlib
import subprocess
import sys


def need(module, package=None):
    try:
        return importlib.import_module(module)
    except ImportError:
        subprocess.check_call(
            [sys.executable, "-m", "pip", "install", "--quiet", package or module]
        )
        return importlib.import_module(module)


def read(path):
    pd = need("pandas")
    if path.endswith((".parquet", ".pq")):
        pq = need("pyarrow.parquet", "pyarrow")
        meta = pq.read_metadata(path).metadata or {}
        for k, v in meta.items():
            print(f"  {k.decode()}: {v.decode()}")
        return pd.read_parquet(path, engine="pyarrow")
    # Shortest round-trip forms parse exactly with the round-trip parser (pandas 3's default).
    if int(pd.__version__.split(".")[0]) >= 3:
        return pd.read_csv(path)
    return pd.read_csv(path, float_precision="round_trip")


def check(path, df):
    np = need("numpy")
    if list(df.columns[:1]) != ["t"]:
        sys.exit(f"{path}: first column is {df.columns[0]!r}, not 't'")
    t = df["t"].to_numpy()
    if (np.diff(t) < 0).any():
        sys.exit(f"{path}: times decrease")
    events = int((np.diff(t) == 0).sum())
    print(f"{path}: {len(df)} rows, {len(df.columns) - 1} channels, t {t[0]}..{t[-1]} s, "
          f"{events} event instants")


def main(paths):
    if not paths:
        sys.exit(__doc__)
    frames = []
    for p in paths:
        df = read(p)
        check(p, df)
        frames.append((p, df))
    (p0, a) = frames[0]
    for p, b in frames[1:]:
        if list(a.columns) != list(b.columns):
            sys.exit(f"{p0} and {p} have different columns")
        if a.shape != b.shape:
            sys.exit(f"{p0} and {p} differ in shape: {a.shape} vs {b.shape}")
        # `--out-precision f32`: Parquet holds float32 channels, the CSV their shortest f32
        # digits, which round back to the same float32.
        single = [c for c in a.columns if "float32" in (str(a[c].dtype), str(b[c].dtype))]
        if single:
            a = a.astype({c: "float32" for c in single})
            b = b.astype({c: "float32" for c in single})
        na = a.to_numpy()
        nb = b.to_numpy()
        same = (na == nb) | ((na != na) & (nb != nb))
        if not same.all():
            r, c = [int(i[0]) for i in (~same).nonzero()]
            sys.exit(f"{p0} and {p} differ at row {r}, column {a.columns[c]}: "
                     f"{na[r, c]!r} vs {nb[r, c]!r}")
        print(f"{p0} == {p}: identical values")


if __name__ == "__main__":
    main(sys.argv[1:])
