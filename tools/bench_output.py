#!/usr/bin/env python3
"""Whole-process cost of `simulate --out` (docs/BENCHMARKS.md, trajectory output): interleaved
runs without output, with CSV and with Parquet, each written on the writer thread (default)
and on the simulation thread (`--out-inline`); medians and minima of wall (perf_counter) and of
the child's CPU (getrusage, user + sys), and each ratio to the run without output.

Usage: python3 tools/bench_output.py GRIDSWITCH [RUNS] [--case ieee39|2k DYR]"""
import os, resource, statistics as st, subprocess, sys, time

G = sys.argv[1]
runs = int(sys.argv[2]) if len(sys.argv) > 2 and sys.argv[2].isdigit() else 30
tmp = os.environ.get("TMPDIR", "/tmp")
if "--case" in sys.argv and sys.argv[sys.argv.index("--case") + 1] == "2k":
    dyr = sys.argv[sys.argv.index("--case") + 2]
    A = f"{G} simulate cases/matpower/case_ACTIVSg2000.m --dyr {dyr} --event fault:7346:1.0:1.1 --tf 20".split()
    V = {"none": [], "csv": ["--out", f"{tmp}/bo.csv"], "parquet": ["--out", f"{tmp}/bo.parquet"],
         "parquet-inline": ["--out", f"{tmp}/bo.parquet", "--out-inline"],
         "thin-parquet": ["--out", f"{tmp}/bo-thin.parquet", "--channels", "omega,V:1001-1100", "--out-dt", "0.05"]}
else:
    A = f"{G} simulate cases/ieee39/ieee39.raw --dyr cases/ieee39/ieee39_ref.dyr --event trip:19-20:1 --event trip:2-25:1 --tf 20".split()
    V = {"none": [], "csv": ["--out", f"{tmp}/bo.csv"], "csv-inline": ["--out", f"{tmp}/bo.csv", "--out-inline"],
         "parquet": ["--out", f"{tmp}/bo.parquet"], "parquet-inline": ["--out", f"{tmp}/bo.parquet", "--out-inline"]}
wall = {k: [] for k in V}
cpu = {k: [] for k in V}
print("load average at start:", open("/proc/loadavg").read().split()[:3])
for _ in range(runs):
    for k, e in V.items():
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        subprocess.run(A + e, stderr=subprocess.DEVNULL, check=True)
        t = time.perf_counter() - t
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        wall[k].append(t)
        cpu[k].append(r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
print("load average at end:  ", open("/proc/loadavg").read().split()[:3])
bw, bc = st.median(wall["none"]), st.median(cpu["none"])
mw, mc = min(wall["none"]), min(cpu["none"])
for k in V:
    size = ""
    if V[k]:
        size = f" | {os.path.getsize(V[k][1]) / 1e6:.1f} MB"
    print(f"{k:15s} wall median {st.median(wall[k])*1e3:7.1f} ms (min {min(wall[k])*1e3:7.1f}) ratio {st.median(wall[k])/bw:4.2f} (of minima {min(wall[k])/mw:4.2f})"
          f" | cpu median {st.median(cpu[k])*1e3:7.1f} ms (min {min(cpu[k])*1e3:7.1f}) ratio {st.median(cpu[k])/bc:4.2f} (of minima {min(cpu[k])/mc:4.2f}){size}")
