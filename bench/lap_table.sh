#!/usr/bin/env bash
# The parcours' lap (docs/navigation.md, "Waypoints: stop or fly by"): its waypoints stopped at and
# flown by, over six noise seeds each, and flown by at duty cycles above the budget's 0.5 (the PI then
# asks for the sustained amplitude, Gmax sqrt(0.5 / d)) over three seeds: the laps' range, the mean
# and max localisation error, the path error and collisions; with machine, load and date.
#
# usage: bench/lap_table.sh [MRNAV=build/release/tools/mrnav]
set -euo pipefail
source "$(dirname "$(readlink -f "$0")")/table_lib.sh"
table_start lap_table "${1:-}"
echo "| waypoints | duty cycle | seeds | lap min / max | localisation error mean (worst run) | localisation error max (worst run) | path error RMS (mean) | collisions |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- |"
row() {  # PASSING DUTY SEEDS...
  local passing=$1 duty=$2
  shift 2
  local runs=()
  for seed in "$@"; do
    local scenario=$work/parcours-$passing-$duty-$seed.json
    python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); n=d["navigator"]; n["waypoint_passing"]=sys.argv[2]; n["duty_cycle"]=float(sys.argv[3]); d["scanner"]["seed"]=int(sys.argv[4]); d["outputs"]={"frames": False, "dicom": False}; json.dump(d, open(sys.argv[5], "w"))' \
      examples/scenarios/parcours.json "$passing" "$duty" "$seed" "$scenario"
    simulate "$scenario" "$work/out-$passing-$duty-$seed"
    runs+=("$work/out-$passing-$duty-$seed/run.json")
  done
  python3 - "$passing" "$duty" "$#" "${runs[@]}" <<'PY'
import json, sys
runs = [json.load(open(p)) for p in sys.argv[4:]]
laps = [r["outcome"]["lap_time_s"] for r in runs]
loc = [r["metrics"]["localization_error_mm"] for r in runs]
path = sum(r["metrics"]["path_error_mm"]["rms"] for r in runs) / len(runs)
done = sum(r["outcome"]["completed"] for r in runs)
print(f"| {sys.argv[1]} | {sys.argv[2]} | {sys.argv[3]}{'' if done == len(runs) else f' ({len(runs) - done} not completed)'} | "
      f"{min(laps):.2f} / {max(laps):.2f} s | {max(l['mean'] for l in loc):.2f} mm | {max(l['max'] for l in loc):.2f} mm | "
      f"{path:.1f} mm | {sum(r['outcome']['collisions'] for r in runs)} |")
PY
}
row stop 0.5 1 2 3 4 5 6
row fly_by 0.5 1 2 3 4 5 6
for duty in 0.55 0.6 0.65; do row fly_by "$duty" 1 2 3; done
