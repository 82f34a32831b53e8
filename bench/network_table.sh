#!/usr/bin/env bash
# The parcours over OpenIGTLink (docs/network.md): `mrnav navigate` against `mrnav scanner-emulator`
# on loopback, one run each on the fixed plane, following the capsule (--follow-plane, default 80 mm
# and 0 mm re-centring) and with the three faults at once (a frame dropped every 9, a 500 ms stall at
# 20 s, a 1.5 s outage at 12 s): the wall time of navigate, the lap, the localisation error, the
# loop's events (watchdog and link) and the plane re-centrings; with machine, load and date.
#
# usage: bench/network_table.sh [MRNAV=build/release/tools/mrnav]
set -euo pipefail
source "$(dirname "$(readlink -f "$0")")/table_lib.sh"
table_start network_table "${1:-}"
echo "| run | navigate wall | outcome | lap | localisation error mean / max | events | recentres |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
row() {  # LABEL "EMULATOR FLAGS" NAVIGATE FLAGS...
  local label=$1 emulator_flags=$2
  shift 2
  local dir=$work/${label// /_}
  mkdir -p "$dir"
  # shellcheck disable=SC2086  # the emulator's flags are words
  "$mrnav" scanner-emulator --port 0 --port-file "$dir/port" $emulator_flags > "$dir/emulator.log" 2>&1 &
  local emulator=$!
  for _ in $(seq 100); do [[ -s $dir/port ]] && break; sleep 0.1; done
  local start=$EPOCHREALTIME rc=0
  "$mrnav" navigate --scanner "igtl://127.0.0.1:$(cat "$dir/port")" --out "$dir/out" -q "$@" > /dev/null || rc=$?
  local end=$EPOCHREALTIME
  wait "$emulator" || true
  ((rc == 0 || rc == 3)) || exit "$rc"
  python3 - "$dir/out" "$label" "$start" "$end" <<'PY'
import json, sys
run = json.load(open(sys.argv[1] + "/run.json"))
net = json.load(open(sys.argv[1] + "/network.json"))
o, m = run["outcome"], run["metrics"]
loc = m["localization_error_mm"]
events = sum(o["event_counts"].values())
plane = net.get("scan_plane", {})
print(f"| {sys.argv[2]} | {float(sys.argv[4]) - float(sys.argv[3]):.1f} s | {o['waypoints_reached']}/{o['waypoints']}{'' if o['completed'] else ' (not completed)'} | "
      f"{o['lap_time_s']:.1f} s | {loc['mean']:.1f} / {loc['max']:.1f} mm | {events} | {plane.get('recentres', 0)} |")
PY
}
row "fixed plane" ""
row "follow the capsule (80 mm)" "" --follow-plane
row "follow the capsule (0 mm)" "" --follow-plane --follow-recentre-mm 0
row "three faults" "--fault-drop-every 9 --fault-stall-at-s 20 --fault-disconnect-at-s 12 --fault-disconnect-s 1.5"
