#!/usr/bin/env bash
# The README's worked sweep (section "Sweeps and clusters"): examples/sweeps/parcours-gains-snr.json,
# the parcours at three proportional gains and two SNRs, two noise seeds each, on two workers.
# Prints its points as a table (with machine, load and date) and copies its sweep.png to
# docs/sweep-example.png.
#
# usage: bench/sweep_example.sh [MRNAV=build/release/tools/mrnav]
set -euo pipefail
source "$(dirname "$(readlink -f "$0")")/table_lib.sh"
table_start sweep_example "${1:-}"
"$mrnav" sweep examples/sweeps/parcours-gains-snr.json --out "$work/out" -j 2 -q > /dev/null
cp "$work/out/sweep.png" docs/sweep-example.png
python3 - "$work/out/sweep.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print("| kp (mT/m per mm) | SNR | completed | lap mean (min / max) | localisation error mean | localisation error max (worst run) | path error RMS |")
print("| --- | --- | --- | --- | --- | --- | --- |")
for p in s["points"]:
    q = p["parameters"]
    lap = p["lap_s"]
    laps = f"{lap['mean']:.1f} s ({lap['min']:.1f} / {lap['max']:.1f})" if lap["n"] else "-"
    print(f"| {q['/navigator/gains/kp_mT_per_m_per_mm']} | {q['/scanner/snr']} | {p['completion_rate'] * 100:.0f} % | {laps} | "
          f"{p['localization_error_mean_mm']['mean']:.2f} mm | {p['localization_error_max_mm']['max']:.2f} mm | "
          f"{p['path_error_rms_mm']['mean']:.1f} mm |")
PY
