#!/usr/bin/env bash
# The five example scenarios, each run once with the model-based localiser (the default) and once
# with the SVM (`"localizer": {"method": "svm"}` added), as the README's table: outcome, lap, path and
# localisation error, detection rate, collisions, realtime factor; with machine, load and date.
#
# usage: bench/scenarios_table.sh [MRNAV=build/release/tools/mrnav]
set -euo pipefail
source "$(dirname "$(readlink -f "$0")")/table_lib.sh"
table_start scenarios_table "${1:-}"
echo "| scenario | localiser | outcome | lap | path error RMS | localisation error mean / max | detection rate | collisions | realtime factor |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for name in parcours channel-flow bifurcation rise-3d two-capsules; do
  for method in model svm; do
    scenario=examples/scenarios/$name.json
    if [[ $method == svm ]]; then
      python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); d.setdefault("localizer", {})["method"]="svm"; json.dump(d, open(sys.argv[2], "w"))' \
        "$scenario" "$work/$name-svm.json"
      scenario=$work/$name-svm.json
    fi
    simulate "$scenario" "$work/$name-$method"
    python3 - "$work/$name-$method/run.json" "$name" "$method" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
o, m = d["outcome"], d["metrics"]
loc = m["localization_error_mm"]
print(f"| {sys.argv[2]} | {sys.argv[3]} | {o['waypoints_reached']}/{o['waypoints']}{'' if o['completed'] else ' (not completed)'} | "
      f"{o['lap_time_s']:.1f} s | {m['path_error_mm']['rms']:.1f} mm | {loc['mean']:.1f} / {loc['max']:.1f} mm | "
      f"{100 * m['detection_rate']:.0f} % | {o['collisions']} | {d['realtime_factor']:.1f} |")
EOF
  done
done
