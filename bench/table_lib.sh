# Sourced by the bench/*_table.sh scripts, which print the README's and docs' tables of mrnav
# simulate runs. table_start NAME [MRNAV]: to the repository root, $mrnav (default
# build/release/tools/mrnav), a scratch folder $work removed at exit, and the provenance line every
# table starts with (machine, cores, load, date).
table_start() {
  cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")/.."
  mrnav=${2:-build/release/tools/mrnav}
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
  echo "$1: $(hostname), $(nproc) cores, load $(cut -d' ' -f1 /proc/loadavg), $(date -u +%Y-%m-%d)"
  echo
}

# simulate SCENARIO OUT: one quiet run; exit 3 (the run did not complete its route, its outputs are
# written) is a result, any other failure ends the script.
simulate() {
  local rc=0
  "$mrnav" simulate "$1" -q --out "$2" > /dev/null || rc=$?
  ((rc == 0 || rc == 3)) || exit "$rc"
}
