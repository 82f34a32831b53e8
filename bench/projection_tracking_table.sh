#!/usr/bin/env bash
# Projection tracking in the loop (docs/navigation.md, "Projection tracking"): the parcours with frames
# only and with 16 or 24 projections after every frame (the default protocol), at the scenario's receiver
# (frames at SNR 40) and at a five times quieter one (SNR 200), one run each: lap, position update
# rate, projections played / used, the fits' error along their axes, the Kalman estimate's error,
# path error and realtime factor; with machine, load and date.
#
# usage: bench/projection_tracking_table.sh [MRNAV=build/release/tools/mrnav]
set -euo pipefail
source "$(dirname "$(readlink -f "$0")")/table_lib.sh"
table_start projection_tracking_table "${1:-}"
echo "| frames' SNR | projections per frame | outcome | lap | update rate | projections used / played | projection error mean | estimate error mean / max | path error RMS | realtime factor |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for snr in 40 200; do
  for per_frame in 0 16 24; do
    scenario=$work/parcours-$snr-$per_frame.json
    python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); d["scanner"]["snr"]=float(sys.argv[2]); d["tracking"]={"projections_per_frame": int(sys.argv[3])}; d["outputs"]={"frames": False, "dicom": False}; json.dump(d, open(sys.argv[4], "w"))' \
      examples/scenarios/parcours.json "$snr" "$per_frame" "$scenario"
    simulate "$scenario" "$work/out-$snr-$per_frame"
    python3 - "$work/out-$snr-$per_frame/run.json" "$snr" "$per_frame" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
o, m = d["outcome"], d["metrics"]
n, e = m["measurements"], m["estimate_error_mm"]
proj = f"{m['projection_error_mm']['mean']:.2f} mm" if n["projection"] else "-"
print(f"| {sys.argv[2]} | {sys.argv[3]} | {o['waypoints_reached']}/{o['waypoints']}{'' if o['completed'] else ' (not completed)'} | "
      f"{o['lap_time_s']:.1f} s | {m['update_rate_hz']:.1f} Hz | {n['projection_used']} / {n['projection']} | {proj} | "
      f"{e['mean']:.2f} / {e['max']:.1f} mm | {m['path_error_mm']['rms']:.1f} mm | {d['realtime_factor']:.1f} |")
PY
  done
done
