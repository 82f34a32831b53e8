#!/usr/bin/env bash
# Memory per TR of a 3D scan (issue 28; docs/simulator.md, "Memory"): peak RSS of `mrnav scan` (the
# ferrofluid example, fast 3D GRE) at 64x64 with 16, 32 and 64 partitions, and the growth per TR
# between them, with machine, load and date. Before the RF samples were shared between blocks the
# growth was about 100 KB per TR (137 KB in the issue's 2.0 M-spin runs).
#
# usage: bench/sequence_memory.sh [MRNAV=build/release/tools/mrnav]
set -euo pipefail
source "$(dirname "$(readlink -f "$0")")/table_lib.sh"
table_start sequence_memory "${1:-}"
echo "| matrix | TRs | peak RSS | wall | growth per TR from the row above |"
echo "| --- | --- | --- | --- | --- |"
prev_kb="" prev_trs=""
for parts in 16 32 64; do
  line=$( { /usr/bin/time -f "%M %e" "$mrnav" scan --example ferrofluid --sequence gre --matrix "64x64x$parts" --out "$work/s$parts" > /dev/null; } 2>&1 | tail -1)
  read -r kb wall <<< "$line"
  trs=$((64 * parts))
  growth="-"
  [[ -n $prev_kb ]] && growth=$(python3 -c "print(f'{($kb - $prev_kb) / ($trs - $prev_trs):.1f} KB')")
  python3 -c "import sys; print(f'| 64x64x{sys.argv[1]} | {sys.argv[2]} | {int(sys.argv[3]) / 1024:.0f} MB | {float(sys.argv[4]):.2f} s | {sys.argv[5]} |')" "$parts" "$trs" "$kb" "$wall" "$growth"
  prev_kb=$kb prev_trs=$trs
done
