#!/usr/bin/env bash
# Projection tracking in the loop (docs/navigation.md, "Projection tracking"): the parcours with frames
# only and with 16 or 24 projections after every frame (the default protocol: off-resonance), at the
# scenario's receiver (frames at SNR 40) and at a five times quieter one (SNR 200), and with 16 slab
# projections (the frame's slice on resonance, on the frame's grid, TE/TR/flip/bandwidth of the frame)
# at SNR 40, at the parcours' duty cycle 0.5 and at 0.55 (there also with up to 64 more at each fly-by
# gate, tracking.projections_at_gates); one run each: lap, position update rate,
# projections played / used, the fits' error along their axes, the Kalman estimate's error, path
# error, the fits' wall time and realtime factor; with machine, load and date.
#
# usage: bench/projection_tracking_table.sh [MRNAV=build/release/tools/mrnav]
set -euo pipefail
source "$(dirname "$(readlink -f "$0")")/table_lib.sh"
table_start projection_tracking_table "${1:-}"
echo "| frames' SNR | projections per frame | excitation | duty cycle | outcome | lap | update rate | projections used / played | projection error mean | estimate error mean / max | path error RMS | fit (mean) | realtime factor |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
row() {  # SNR, projections per frame, excitation[, duty cycle[, projections at gates]]
  local duty=${4:-0.5} at_gates=${5:-0}
  local scenario=$work/parcours-$1-$2-$3-$duty-$at_gates.json out=$work/out-$1-$2-$3-$duty-$at_gates
  python3 - examples/scenarios/parcours.json "$1" "$2" "$3" "$scenario" "$duty" "$at_gates" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d["scanner"]["snr"] = float(sys.argv[2])
d["navigator"]["duty_cycle"] = float(sys.argv[6])
d["tracking"] = {"projections_per_frame": int(sys.argv[3])}
if int(sys.argv[7]):
    d["tracking"]["projections_at_gates"] = int(sys.argv[7])
if sys.argv[4] == "slab":  # on the frame's grid, with the frame's TE, TR, flip and bandwidth
    d["tracking"].update({"excitation": "slab", "samples": 64, "fov_mm": 320, "bandwidth_hz_per_px": 260,
                          "te_ms": 5, "tr_ms": 9, "flip_deg": 20})
d["outputs"] = {"frames": False, "dicom": False}
json.dump(d, open(sys.argv[5], "w"))
PY
  simulate "$scenario" "$out"
  python3 - "$out/run.json" "$1" "$2" "$3" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
o, m = d["outcome"], d["metrics"]
n, e = m["measurements"], m["estimate_error_mm"]
proj = f"{m['projection_error_mm']['mean']:.2f} mm" if n["projection"] else "-"
fit = f"{m['latency_ms']['projection_fit_wall']['mean']:.1f} ms" if n["projection"] else "-"
excitation = sys.argv[4].replace("_", "-") if int(sys.argv[3]) else "-"
at_gates = d["scenario"]["tracking"]["projections_at_gates"]
per_frame = sys.argv[3] + (f" (+{at_gates} at gates)" if at_gates else "")
print(f"| {sys.argv[2]} | {per_frame} | {excitation} | {d['scenario']['navigator']['duty_cycle']:g} | {o['waypoints_reached']}/{o['waypoints']}{'' if o['completed'] else ' (not completed)'} | "
      f"{o['lap_time_s']:.2f} s | {m['update_rate_hz']:.1f} Hz | {n['projection_used']} / {n['projection']} | {proj} | "
      f"{e['mean']:.2f} / {e['max']:.1f} mm | {m['path_error_mm']['rms']:.1f} mm | {fit} | {d['realtime_factor']:.1f} |")
PY
}
for snr in 40 200; do
  for per_frame in 0 16 24; do row "$snr" "$per_frame" off_resonance; done
done
row 40 16 slab
row 40 16 slab 0.55
row 40 16 slab 0.55 64
