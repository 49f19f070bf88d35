#!/usr/bin/env python3
"""Whole-process cost of `simulate --out` on the IEEE 39 N-2 (docs/BENCHMARKS.md, trajectory output):
interleaved runs without output, with CSV and with Parquet; medians of wall (perf_counter) and of
the child CPU (getrusage). Usage: python3 tools/bench_output.py target/release/gridswitch [RUNS]"""
import subprocess, time, statistics as st, resource, sys
G=sys.argv[1]
A=f"{G} simulate cases/ieee39/ieee39.raw --dyr cases/ieee39/ieee39_ref.dyr --event trip:19-20:1 --event trip:2-25:1 --tf 20".split()
V={"none":[], "csv":["--out","/tmp/r.csv"], "parquet":["--out","/tmp/r.parquet"]}
res={k:[] for k in V}; cpu={k:[] for k in V}
for i in range(int(sys.argv[2]) if len(sys.argv) > 2 else 30):
    for k,e in V.items():
        r0=resource.getrusage(resource.RUSAGE_CHILDREN)
        t=time.perf_counter(); subprocess.run(A+e,stderr=subprocess.DEVNULL,check=True); t=time.perf_counter()-t
        r1=resource.getrusage(resource.RUSAGE_CHILDREN)
        res[k].append(t); cpu[k].append(r1.ru_utime-r0.ru_utime+r1.ru_stime-r0.ru_stime)
b=st.median(res["none"]); bc=st.median(cpu["none"])
for k in V:
    m=st.median(res[k]); c=st.median(cpu[k])
    print(f"{k:8s} wall median {m*1e3:6.1f} ms (min {min(res[k])*1e3:5.1f}) ratio {m/b:4.2f} | cpu median {c*1e3:6.1f} ms ratio {c/bc:4.2f}")
