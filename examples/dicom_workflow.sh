#!/usr/bin/env bash
# A DICOM workflow with mrnav: make a series, list it, convert it for 3D Slicer.
# Run from the repository root after `./run demo` (which builds build/release).
set -euo pipefail
mrnav=${MRNAV:-build/release/tools/mrnav}
out=${1:-/tmp/mrnav-example}

"$mrnav" demo --out "$out"                                   # writes $out/dicom (an oblique phantom series)
"$mrnav" dicom info "$out/dicom"                             # table: dims, spacing, origin, orientation, problems
"$mrnav" dicom info --json "$out/dicom" > "$out/series.json" # the same as JSON, for scripts
"$mrnav" dicom convert "$out/dicom" --out "$out/nrrd"        # one .nrrd per readable series
echo "series list: $out/series.json; NRRD for 3D Slicer: $(ls "$out"/nrrd/*.nrrd)"
