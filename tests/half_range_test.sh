#!/usr/bin/env bash
# Issue 20 item 1: no non-finite value in a delivered frame. A star bright enough that its
# image exceeds the half range (65504) is rendered to half EXRs: every value is finite, the
# brightest are exactly 65504, the header records how many were clamped and the log says so;
# with --float the same frame keeps its values. Arguments: the dustdome binary, the source
# directory, a scratch directory.
set -euo pipefail
trap 'echo "half_range_test.sh:$LINENO: failed (exit $?): $BASH_COMMAND" >&2' ERR
exe=$1 src=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
export DUSTDOME_CACHE_DIR=$work/cache
source "$src/tests/support/scripts/frame_checks.sh"

# tiny_render.yaml's 32-pixel dome with its star 1e9 times brighter, one frame, at exposure 0.
sed -e 's/frame_end: 7/frame_end: 0/' \
    -e 's/stars: \[{name: s, position: \[0, 0, 0\]}\]/stars: [{name: s, position: [0, 0, 0], luminosity: 1e9}]/' \
    "$src/tests/data/tiny_render.yaml" > "$work/bright.yaml"
grep -q "luminosity: 1e9" "$work/bright.yaml"
# The physical exposure (0 stops), not the meter's (which would bring the nebula to middle grey).
echo "camera: {metering: off}" >> "$work/bright.yaml"

"$exe" render "$work/bright.yaml" --out "$work/half" --quiet 2> "$work/log.txt"
cat "$work/log.txt"
frame=$work/half/tiny.00000.exr
check_domemaster "$frame"
max=$(stats_row "$(frame_stats "$frame")" Max)
awk '{ exit !($1 == 65504 || $2 == 65504 || $3 == 65504) }' <<<"$max" || { echo "no value reached the half range: $max"; exit 1; }
count=$(exrheader "$frame" | sed -n 's/^dustdome:clampedToHalf (type int): \([0-9]*\)$/\1/p')
[[ -n $count && $count -gt 0 ]] || { echo "no dustdome:clampedToHalf count in the header"; exrheader "$frame"; exit 1; }
grep -q "^dustdome: $count values beyond the half range were clamped to +-65504 (frames 0; " "$work/log.txt"

# The float frame holds the values the half one clamped: at least one above 65504.
"$exe" render "$work/bright.yaml" --out "$work/float" --float --quiet 2> "$work/log_float.txt"
fmax=$(stats_row "$(frame_stats "$work/float/tiny.00000.exr")" Max)
awk '{ exit !($1 > 65504 || $2 > 65504 || $3 > 65504) }' <<<"$fmax" || { echo "the float frame is not brighter: $fmax"; exit 1; }
if grep -q "clamped" "$work/log_float.txt"; then echo "unexpected: grep -q 'clamped' '$work/log_float.txt'"; exit 1; fi
if exrheader "$work/float/tiny.00000.exr" | grep -q clampedToHalf; then echo "unexpected: exrheader '$work/float/tiny.00000.exr' | grep -q clampedToHalf"; exit 1; fi
echo "half_range_test.sh: ok ($count values clamped)"
