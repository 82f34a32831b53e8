#!/usr/bin/env bash
# Strong scaling of the exact engine over MPI ranks (docs/simulator.md, "Spins on MPI ranks";
# issue 21): the JEMRIS timing_gre64 case (its own 16 300 spins and Pulseq file, --spins) and a
# 96x96 exact GRE of the ferrofluid scene, with mpirun -np 1 and 2, one engine thread per rank, best
# of 3. The engine's wall is rank 0's share (printed by scan); end to end includes mpirun's start,
# the field and spin stages every rank repeats, and the writing. With machine, load and date.
#
# usage: bench/exact_mpi_scaling.sh [MRNAV=build/release/tools/mrnav]
set -euo pipefail
source "$(dirname "$(readlink -f "$0")")/table_lib.sh"
table_start exact_mpi_scaling "${1:-}"
jemris=../shared/data/jemris/timing_gre64
# Unbound: on this 2-core VM, Open MPI's default binding of each rank to a core made 2 ranks no
# faster than 1 (a 64x64 exact GRE: 1.35-1.82 s bound, 0.98-1.22 s unbound, 1.38-1.86 s on one rank).
mpi=(mpirun --oversubscribe --bind-to none)
[[ $(id -u) -eq 0 ]] && mpi+=(--allow-run-as-root)
echo "| case | spins | ranks x threads | engine wall (rank 0) | speed-up | end to end | speed-up |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
measure() {  # RANKS ARGS... -> "ENGINE_S WALL_S SPINS" (best of 3 by end-to-end wall)
  local ranks=$1
  shift
  local best=""
  for _ in 1 2 3; do
    local t0 t1 line
    t0=$(date +%s.%N)
    line=$("${mpi[@]}" -np "$ranks" "$mrnav" "$@" --threads 1 2>/dev/null | tail -1)
    t1=$(date +%s.%N)
    best=$(python3 - "$line" "$t0" "$t1" "$best" <<'PY'
import re, sys
line, t0, t1, best = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
m = re.search(r"(\d+) spins.* in ([0-9.e-]+) s", line)
engine, wall, spins = float(m.group(2)), t1 - t0, int(m.group(1))
if best and float(best.split()[1]) <= wall:
    print(best)
else:
    print(f"{engine} {wall} {spins}")
PY
)
  done
  echo "$best"
}
row() {  # NAME ARGS...
  local name=$1
  shift
  read -r e1 w1 spins < <(measure 1 "$@")
  read -r e2 w2 _ < <(measure 2 "$@")
  python3 -c "
import sys
n, spins, e1, w1, e2, w2 = sys.argv[1], int(sys.argv[2]), *map(float, sys.argv[3:])
print(f'| {n} | {spins} | 1 x 1 | {e1:.3f} s | 1.00 | {w1:.2f} s | 1.00 |')
print(f'| {n} | {spins} | 2 x 1 | {e2:.3f} s | {e1 / e2:.2f} | {w2:.2f} s | {w1 / w2:.2f} |')" "$name" "$spins" "$e1" "$w1" "$e2" "$w2"
}
if [[ -d $jemris ]]; then
  row "JEMRIS timing_gre64" scan --spins "$jemris/phantom.csv" --sequence "$jemris/sequence.seq" --raw-out "$work/raw.csv"
else
  echo "| JEMRIS timing_gre64 | absent: ../shared/data/jemris | | | | | |"
fi
row "ferrofluid GRE 96x96 (exact)" scan --example ferrofluid --sequence gre --engine exact --matrix 96x96 --out "$work/scan"
