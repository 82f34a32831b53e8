#!/usr/bin/env bash
# Projection tracking at the parcours' own receiver (frames at SNR 40) over the projection's protocol
# (docs/navigation.md, "Projection tracking"): a sweep (mrnav sweep) of the excitation's offset
# (1000, 1500, 2500 Hz), its pulse (4 and 8 ms: bands of 1000 and 500 Hz at time-bandwidth 4) and the
# readout bandwidth (125, 250 Hz/px), 16 projections per frame at TR 20 ms, TE 8.5 ms. Prints the lap,
# the update rate, the projections used, their error along their axes and the estimate's error,
# with machine, load and date.
#
# usage: bench/projection_protocol_table.sh [MRNAV=build/release/tools/mrnav]
set -euo pipefail
source "$(dirname "$(readlink -f "$0")")/table_lib.sh"
table_start projection_protocol_table "${1:-}"
python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); d["tracking"]={"projections_per_frame": 16, "tr_ms": 20, "te_ms": 8.5}; d["outputs"]={"frames": False, "dicom": False}; json.dump(d, open(sys.argv[2], "w"))' \
  examples/scenarios/parcours.json "$work/base.json"
cat > "$work/sweep.json" <<'JSON'
{"scenario": "base.json",
 "grid": {"/tracking/offset_hz": [1000, 1500, 2500], "/tracking/pulse_ms": [4, 8], "/tracking/bandwidth_hz_per_px": [125, 250]}}
JSON
"$mrnav" sweep "$work/sweep.json" --out "$work/out" -j 2 -q > /dev/null
python3 - "$work/out" <<'PY'
import json, pathlib, sys
out = pathlib.Path(sys.argv[1])
print("| offset | pulse (band) | readout | lap | update rate | projections used / played | projection error mean | estimate error mean / max |")
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
rows = []
for f in sorted((out / "runs").glob("*/run.json")):
    d = json.load(open(f))
    p, o, m = d["sweep"]["parameters"], d["outcome"], d["metrics"]
    n, e = m["measurements"], m["estimate_error_mm"]
    pulse = p["/tracking/pulse_ms"]
    rows.append((p["/tracking/offset_hz"], pulse, p["/tracking/bandwidth_hz_per_px"],
                 f"| {p['/tracking/offset_hz']} Hz | {pulse} ms ({4000 / pulse:.0f} Hz) | {p['/tracking/bandwidth_hz_per_px']} Hz/px | "
                 f"{o['lap_time_s']:.1f} s{'' if o['completed'] else ' (not completed)'} | {m['update_rate_hz']:.1f} Hz | "
                 f"{n['projection_used']} / {n['projection']} | {m['projection_error_mm']['mean']:.2f} mm | {e['mean']:.2f} / {e['max']:.1f} mm |"))
for r in sorted(rows):
    print(r[3])
PY
