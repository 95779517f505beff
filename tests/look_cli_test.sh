#!/usr/bin/env bash
# dustdome look --reddening on the demo (docs/look.md): the table's columns, and the demo's
# reddened dense dust (issue 22 item 5) measured and mapped. At 512² over 8 frames 72% of the
# demo's lit nebula is reddened by >= 0.1 mag; this one 96² frame measures 61%; the test asks for
# half of that, the feature's floor: a demo whose dust no longer reddened would give about 0.
# Arguments: the dustdome binary, the source directory, a scratch directory.
set -euo pipefail
trap 'echo "look_cli_test.sh:$LINENO: failed (exit $?): $BASH_COMMAND" >&2' ERR
exe=$1 src=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
export DUSTDOME_CACHE_DIR=$work/cache
out=$("$exe" look "$src/shows/default.yaml" --samples 1 --size 96 --reddening-maps "$work/maps")
echo "$out"
grep -q 'E(B-R)>=0.1' <<<"$out"
row=$(grep '^default.yaml' <<<"$out")
# Columns: show, frames, lit %, clipped %, spread, exposure range, reddened %, deeply %, median..p95.
reddened=$(awk '{gsub("%", "", $7); print $7}' <<<"$row")
awk -v r="$reddened" 'BEGIN { exit !(r >= 30) }' || { echo "reddened share $reddened% < 30%"; exit 1; }
# The map: 96² grey, E(B-R) from 0 to 1 mag; black outside the dome, reddened somewhere inside.
map=$work/maps/default_0.png
stats=$(oiiotool -v --stats "$map")
grep -q '96 x   96, 1 channel' <<<"$stats"
max=$(awk '/Stats Max:/ { print $3 }' <<<"$stats")
awk -v m="$max" 'BEGIN { exit !(m >= 77) }' || { echo "map max $max/255 under 0.3 mag"; exit 1; }
corner=$(oiiotool "$map" --cut 1x1+0+0 --printstats 2>/dev/null | awk '/Stats Max:/ { print $3 }')
awk -v c="$corner" 'BEGIN { exit !(c == 0) }' || { echo "map corner $corner, not black"; exit 1; }
