#!/usr/bin/env bash
# The parcours at receivers from noiseless to the scenario's own (docs/classify.md, "Model-based
# localisation"): the model localiser must find the capsule in clean frames too, where the EM
# segmentation merges the void into a large region. One run per `scanner.snr`: outcome, lap,
# detection rate, localisation error; with machine, load and date.
#
# usage: bench/snr_table.sh [MRNAV=build/release/tools/mrnav]
set -euo pipefail
source "$(dirname "$(readlink -f "$0")")/table_lib.sh"
table_start snr_table "${1:-}"
echo "| scanner.snr | outcome | lap | detection rate | localisation error mean / max |"
echo "| --- | --- | --- | --- | --- |"
for snr in 0 20 40 200 400 1000 100000; do
  scenario=$work/parcours-$snr.json
  python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); d["scanner"]["snr"]=float(sys.argv[2]); d["outputs"]={"frames": False, "dicom": False}; json.dump(d, open(sys.argv[3], "w"))' \
    examples/scenarios/parcours.json "$snr" "$scenario"
  simulate "$scenario" "$work/out-$snr"
  python3 - "$work/out-$snr/run.json" "$snr" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
o, m = d["outcome"], d["metrics"]
loc = m["localization_error_mm"]
print(f"| {sys.argv[2]}{' (no noise)' if float(sys.argv[2]) == 0 else ''} | {o['waypoints_reached']}/{o['waypoints']}{'' if o['completed'] else ' (not completed)'} | "
      f"{o['lap_time_s']:.1f} s | {100 * m['detection_rate']:.0f} % | {loc['mean']:.2f} / {loc['max']:.2f} mm |")
PY
done
