#!/usr/bin/env bash
# dustdome still end to end on a show of shows/: a domemaster EXR that an independent reader
# (exrheader, Debian's openexr) reads with its attributes, and a PNG preview; the perspective and
# cube views; each image's pixels checked by oiiotool (finite, non-negative, lit, and for the
# domemaster black with alpha 0 outside the circle). Arguments: the dustdome binary, the source
# directory, a scratch directory.
set -euo pipefail
trap 'echo "still_test.sh:$LINENO: failed (exit $?): $BASH_COMMAND" >&2' ERR
exe=$1 src=$2 work=$3
source "$src/tests/support/scripts/frame_checks.sh"
rm -rf "$work"
mkdir -p "$work"
export DUSTDOME_CACHE_DIR=$work/cache
"$exe" still "$src/shows/default.yaml" --frame 12 --view dome --quality draft --face-size 96 \
       --out "$work/dome.exr" --png "$work/dome.png"
header=$(exrheader "$work/dome.exr")
echo "$header"
grep -q 'dataWindow (type box2i): (0 0) - (1023 1023)' <<<"$header"
grep -q 'dustdome:colorspace (type string): "ACES2065-1"' <<<"$header"
grep -q 'dustdome:frame (type int): 12' <<<"$header"
grep -q 'white (0.32168 0.33767)' <<<"$header"
# Half RGBA, as render writes (issue 20; --float for 32 bits: tests/delivery_test.sh).
for c in R G B A; do grep -q "^    $c, 16-bit floating-point" <<<"$header"; done
# A PNG signature (89 50 4E 47) and the perspective and cube views.
[[ $(head -c 4 "$work/dome.png" | od -An -tx1 | tr -d ' \n') == 89504e47 ]]
check_domemaster "$work/dome.exr"
check_domemaster "$work/dome.png"
"$exe" still "$src/shows/default.yaml" --view perspective --width 64 --height 36 --quality draft --out "$work/p.exr"
grep -q '(0 0) - (63 35)' <<<"$(exrheader "$work/p.exr")"
grep -q 'dustdome:view (type string): "perspective"' <<<"$(exrheader "$work/p.exr")"
check_lit_image "$work/p.exr"
"$exe" still "$src/shows/default.yaml" --view cube --face-size 16 --quality draft --out "$work/c.exr"
header=$(exrheader "$work/c.exr")
grep -q '(0 0) - (95 15)' <<<"$header"
grep -q 'dustdome:cubeFaces (type string): "+x -x +y -y +z -z, left to right, in dome space' <<<"$header"
check_lit_image "$work/c.exr"
# Which frame the cube's faces are in (issue 20 item 5): dome space, the camera's frame turned
# by dome.tilt about x. A star straight ahead of the camera, at tilt 30, is the dome-space
# direction (0, sin 30, -cos 30): on the -z face (GL 4.5 Table 8.19: s = (-x/|z| + 1)/2 = 0.5,
# t = (-y/|z| + 1)/2 = 0.211), row 0.211 * 64 = 13.5 of the sixth 64-pixel face; at tilt 0 it is
# that face's centre.
grep -q 'in dome space: x right, y the dome.s zenith, -z its front' <<<"$header"
for tilt in 0 30; do
    sed -e "s/dome: {size: 32}/dome: {size: 32, tilt: $tilt}/" "$src/tests/data/tiny_render.yaml" > "$work/tilt$tilt.yaml"
    grep -q "tilt: $tilt" "$work/tilt$tilt.yaml"
    "$exe" still "$work/tilt$tilt.yaml" --view cube --face-size 64 --quality draft --out "$work/cube$tilt.exr" > /dev/null
done
peak() {  # file x y: the largest red value in the 5 x 5 box centred on pixel (x, y)
    oiiotool "$1" --cut "5x5+$(($2 - 2))+$(($3 - 2))" --printstats | sed -n 's/^ *Stats Max: \([-0-9.e+]*\).*/\1/p'
}
awk -v c="$(peak "$work/cube0.exr" 352 32)" -v u="$(peak "$work/cube0.exr" 352 13)" 'BEGIN { exit !(c > 10 * u) }' ||
    { echo "tilt 0: the star is not at the -z face's centre"; exit 1; }
awk -v c="$(peak "$work/cube30.exr" 352 32)" -v u="$(peak "$work/cube30.exr" 352 13)" 'BEGIN { exit !(u > 10 * c) }' ||
    { echo "tilt 30: the star is not 30 degrees up the -z face"; exit 1; }
# Bad input: a clear error and no output file.
if "$exe" still "$src/shows/default.yaml" --view fisheye --out "$work/bad.exr" 2> "$work/err.txt"; then exit 1; fi
grep -q "fisheye" "$work/err.txt"
test ! -e "$work/bad.exr"
# Frames outside the show are refused, as render and eval refuse them (issue 20: `still --frame
# 9999` rendered with exit 0); a time is taken at its nearest frame.
for args in "--frame 9999" "--frame -1" "--time 5" "--time nan"; do
    rc=0
    "$exe" still "$src/shows/default.yaml" $args --view perspective --width 8 --height 8 --out "$work/out.exr" \
        2> "$work/err.txt" || rc=$?
    [[ $rc -eq 1 ]] || { echo "still $args: expected exit 1, got $rc"; exit 1; }
    test ! -e "$work/out.exr"
done
grep -q "^dustdome: error: --time must be a finite number of seconds" "$work/err.txt"
"$exe" still "$src/shows/default.yaml" --frame 9999 --out "$work/out.exr" 2> "$work/err.txt" || true
grep -q "^dustdome: error: frame 9999 is outside the show (frames 0 to 19)$" "$work/err.txt"
"$exe" eval "$src/shows/default.yaml" --frame 9999 > /dev/null 2> "$work/err_eval.txt" || true
grep -q "^dustdome: error: frame 9999 is outside the show (frames 0 to 19)$" "$work/err_eval.txt"
# quality: reference (issue 21 item 8): the Monte-Carlo path tracer through the same frame
# pipeline, down to a noise target, its noise and paths stamped, its progress on stderr.
"$exe" still "$src/shows/sky_example.yaml" --reference --noise 15 --size 64 --out "$work/ref.exr" 2> "$work/ref_err.txt"
header=$(exrheader "$work/ref.exr")
grep -q 'dustdome:quality (type string): "reference"' <<<"$header"
noise=$(sed -n 's/.*dustdome:referenceNoise (type string): "\(.*\)"/\1/p' <<<"$header")
awk -v n="$noise" 'BEGIN { exit !(n > 0 && n <= 0.15) }' || { echo "reference noise '$noise' not in (0, 0.15]"; exit 1; }
grep -q 'dustdome:referenceSamples (type string): "16-' <<<"$header"
grep -q '^dustdome: reference: tile 1 of 5, 16 paths per pixel, noise' "$work/ref_err.txt"
check_domemaster "$work/ref.exr"
