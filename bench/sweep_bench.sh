#!/usr/bin/env bash
# The sweep's throughput (README "Sweeps and clusters", issue 21): a 16-run sweep of the parcours
# (snr 20, 30, 40, 50 x 4 noise seeds) with -j 1, -j 2 and mpirun -np 2, against the same 16 runs as
# 16 sequential `mrnav simulate` processes (frames and DICOM off in both; simulate still draws its
# three plots and report.html per run, the sweep writes run.json and trajectory.csv). Prints the
# wall times, runs/s and the ratio to the sequential processes, with machine, load and date.
#
# usage: bench/sweep_bench.sh [MRNAV=build/release/tools/mrnav]
set -euo pipefail
source "$(dirname "$(readlink -f "$0")")/table_lib.sh"
table_start sweep_bench "${1:-}"
mpi=(mpirun --oversubscribe -np 2)
[[ $(id -u) -eq 0 ]] && mpi+=(--allow-run-as-root)
cat > "$work/sweep.json" <<'JSON'
{"scenario": "parcours", "grid": {"/scanner/snr": [20, 30, 40, 50]}, "repeats": 4}
JSON
now() { date +%s.%N; }
echo "| how | runs | wall | runs/s | ratio to 16 simulate processes |"
echo "| --- | --- | --- | --- | --- |"
t0=$(now)
for snr in 20 30 40 50; do
  for seed in 1 2 3 4; do
    python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); d["scanner"]["snr"]=int(sys.argv[2]); d["scanner"]["seed"]=int(sys.argv[3]); d["outputs"]={"frames": False, "dicom": False}; json.dump(d, open(sys.argv[4], "w"))' \
      examples/scenarios/parcours.json "$snr" "$seed" "$work/p-$snr-$seed.json"
    simulate "$work/p-$snr-$seed.json" "$work/sim-$snr-$seed"
  done
done
base=$(python3 -c "print($(now) - $t0)")
row() {  # LABEL SECONDS
  python3 -c "import sys; s=float(sys.argv[2]); b=float(sys.argv[3]); print(f'| {sys.argv[1]} | 16 | {s:.1f} s | {16 / s:.2f} | {b / s:.2f} |')" "$1" "$2" "$base"
}
row "16 sequential \`mrnav simulate\`" "$base"
for j in 1 2; do
  t0=$(now)
  "$mrnav" sweep "$work/sweep.json" --out "$work/j$j" -j "$j" -q > /dev/null
  row "\`mrnav sweep -j $j\`" "$(python3 -c "print($(now) - $t0)")"
done
t0=$(now)
"${mpi[@]}" "$mrnav" sweep "$work/sweep.json" --out "$work/mpi" -q > /dev/null
row "\`mpirun -np 2 mrnav sweep\`" "$(python3 -c "print($(now) - $t0)")"
cmp -s "$work/j1/sweep.csv" "$work/j2/sweep.csv" && cmp -s "$work/j1/sweep.csv" "$work/mpi/sweep.csv" ||
  { echo "sweep_bench: the three sweeps' sweep.csv differ" >&2; exit 1; }
