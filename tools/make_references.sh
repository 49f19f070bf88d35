#!/usr/bin/env bash
# Regenerate the ANDES reference trajectories in tests/data/reference/andes/ (ANDES 2.0.0,
# `pip install andes numpy pandas`). Run from the repository root: bash tools/make_references.sh
# Each run is timed with bash's `time`. Set OUT=dir to write elsewhere (e.g. to check reproducibility).
set -euo pipefail
OUT=${OUT:-tests/data/reference/andes}
H=0.008333333333333333   # 1/120 s
TOL=1e-8
I39="cases/ieee39/ieee39.raw cases/ieee39/ieee39_ref.dyr"
NPCC="cases/npcc/npcc.raw cases/npcc/npcc_full.dyr"
run() {  # name, case files (2), scenario, tf
  echo "== $1"
  time python tools/andes_reference.py "$2" "$3" "$4" "$5" "$H" "$OUT/$1.csv" "$TOL"
}
run ieee39_fault16              $I39 "fault:16:1.0:1.083"              10
run ieee39_trip_19-20_2-25      $I39 "trip:19-20:1.0;trip:2-25:1.0"    20
run ieee39_gentrip38            $I39 "gentrip:38:1.0"                  10
run ieee39_split_26-28_26-29    $I39 "trip:26-28:1.0;trip:26-29:1.0"   10
run ieee39_fault4               $I39 "fault:4:1.0:1.1"                 5
run ieee39_flat                 $I39 ""                                5
run npcc_fault                  $NPCC "fault:105:1.0:1.1"              5
