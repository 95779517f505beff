#!/usr/bin/env bash
# Issue 20 item 6: delivery formats chosen on the command line (--format) or in the show
# (output.formats), with the IMERSA naming (--naming imersa: Name_00001.png). Each file is read
# back by an independent reader (oiiotool, Debian's openimageio-tools): its size, channels and
# depth, and its pixels (finite, a domemaster's: lit, black outside the circle, with alpha 0 in
# the EXR and opaque in the previews); --resume finds them complete and redoes a frame whose
# PNG has another depth; `still` writes what render writes (half RGBA, --float for float), and
# its --guides reach only the PNG.
# Arguments: the dustdome binary, the source directory, a scratch directory.
set -euo pipefail
trap 'echo "delivery_test.sh:$LINENO: failed (exit $?): $BASH_COMMAND" >&2' ERR
exe=$1 src=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
export DUSTDOME_CACHE_DIR=$work/cache
source "$src/tests/support/scripts/frame_checks.sh"
sed -e 's/frame_end: 7/frame_end: 1/' "$src/tests/data/tiny_render.yaml" > "$work/tiny.yaml"
small=(--quality draft --size 64 --quiet)

"$exe" render "$work/tiny.yaml" --out "$work/all" --format exr-float,png16,tiff16,jpeg --naming imersa "${small[@]}"
for f in 0 1; do
    n=$(printf '%05d' $f)
    for ext in exr png tif jpg; do test -f "$work/all/tiny_$n.$ext"; done
done
# Nothing else: no temporary file, no other naming.
[[ $(find "$work/all" -maxdepth 1 -type f | wc -l) -eq 8 ]] || { ls -la "$work/all"; exit 1; }
grep -q '64 x  *64, 4 channel, float openexr' <<<"$(oiiotool --info "$work/all/tiny_00000.exr")"
grep -q '64 x  *64, 4 channel, uint16 png' <<<"$(oiiotool --info "$work/all/tiny_00000.png")"
grep -q '64 x  *64, 4 channel, uint16 tiff' <<<"$(oiiotool --info "$work/all/tiny_00000.tif")"
grep -q '64 x  *64, 3 channel, uint8 jpeg' <<<"$(oiiotool --info "$work/all/tiny_00000.jpg")"
for ext in exr png tif jpg; do check_domemaster "$work/all/tiny_00001.$ext"; done
# The stamps travel in each: the TIFF's ImageDescription and the JPEG's comment are JSON.
grep -q '"dustdome:frame":"1"' <<<"$(oiiotool --info -v "$work/all/tiny_00001.tif")"
grep -q 'dustdome:frame' <<<"$(oiiotool --info -v "$work/all/tiny_00001.jpg")"
# The previews agree with each other: the 16-bit PNG and TIFF hold the same values.
diff=$(oiiotool "$work/all/tiny_00001.png" "$work/all/tiny_00001.tif" --absdiff --printstats | sed -n 's/^ *Stats Max: \([-0-9.e+ ]*\).*/\1/p')
awk '{ exit !($1 == 0 && $2 == 0 && $3 == 0 && $4 == 0) }' <<<"$diff" || { echo "PNG and TIFF differ: $diff"; exit 1; }

again=$("$exe" render "$work/tiny.yaml" --out "$work/all" --format exr-float,png16,tiff16,jpeg --naming imersa "${small[@]}" --resume)
grep -q '0 frames rendered, 2 already complete' <<<"$again" || { echo "$again"; exit 1; }
# An 8-bit PNG asked for where 16-bit ones are: both frames are redone, saying why.
"$exe" render "$work/tiny.yaml" --out "$work/all" --format exr-float,png,tiff16,jpeg --naming imersa --quality draft --size 64 --resume > "$work/redo.txt" 2> "$work/redo_log.txt"
grep -q 'frame 0 will be redone: .*tiny_00000.png has 16-bit samples, not 8-bit' "$work/redo_log.txt" || { cat "$work/redo_log.txt"; exit 1; }
grep -q '2 frames rendered, 0 already complete' "$work/redo.txt"
grep -q '64 x  *64, 4 channel, uint8 png' <<<"$(oiiotool --info "$work/all/tiny_00000.png")"

# The show's own output keys: formats and depths.
sed -e 's/output: {directory: frames}/output: {directory: frames, formats: [exr, tiff, jpeg], tiff_bits: 8}/' \
    "$work/tiny.yaml" > "$work/keyed.yaml"
grep -q 'tiff_bits: 8' "$work/keyed.yaml"
"$exe" render "$work/keyed.yaml" --frames 0 "${small[@]}"
grep -q '64 x  *64, 4 channel, half openexr' <<<"$(oiiotool --info "$work/frames/tiny.00000.exr")"
grep -q '64 x  *64, 4 channel, uint8 tiff' <<<"$(oiiotool --info "$work/frames/tiny.00000.tif")"
check_domemaster "$work/frames/tiny.00000.jpg"
test ! -e "$work/frames/tiny.00000.png"

# Bad options: clear errors, exit 1 (bad input) or 2 (usage), nothing written.
set +e
"$exe" render "$work/tiny.yaml" --out "$work/bad" --format png,webp "${small[@]}" 2> "$work/err.txt"; rc=$?
set -e
[[ $rc -eq 1 ]] || { echo "exit $rc"; exit 1; }
grep -q "error: --format 'png,webp': unknown format 'webp' (known: exr, exr-float, png, png16, tiff, tiff16, jpeg)" "$work/err.txt" || { cat "$work/err.txt"; exit 1; }
set +e
"$exe" render "$work/tiny.yaml" --out "$work/bad" --naming imersa --pattern '{frame}.{ext}' "${small[@]}" 2> "$work/err.txt"; rc=$?
set -e
[[ $rc -eq 1 ]] || { echo "exit $rc"; exit 1; }
grep -q "error: --naming imersa and --pattern both name the files; give one" "$work/err.txt" || { cat "$work/err.txt"; exit 1; }
test ! -e "$work/bad/tiny.00000.exr"

# still writes what render writes: half RGBA, float with --float, in every view.
"$exe" still "$work/tiny.yaml" --out "$work/still.exr" --size 64 --quality draft > /dev/null
grep -q '64 x  *64, 4 channel, half openexr' <<<"$(oiiotool --info "$work/still.exr")"
"$exe" still "$work/tiny.yaml" --out "$work/still_float.exr" --size 64 --quality draft --float > /dev/null
grep -q '64 x  *64, 4 channel, float openexr' <<<"$(oiiotool --info "$work/still_float.exr")"
"$exe" still "$work/tiny.yaml" --view perspective --width 48 --height 32 --out "$work/persp.exr" --quality draft > /dev/null
grep -q '48 x  *32, 4 channel, half openexr' <<<"$(oiiotool --info "$work/persp.exr")"
# Dome guides (issue 20 item 8): on the PNG only, stamped; the EXR is the same with or without.
"$exe" still "$work/tiny.yaml" --out "$work/plain.exr" --png "$work/plain.png" --size 128 --quality draft > /dev/null
"$exe" still "$work/tiny.yaml" --out "$work/guided.exr" --png "$work/guided.png" --size 128 --quality draft --guides > /dev/null
grep -q 'dustdome:guides: "review overlay' <<<"$(oiiotool --info -v "$work/guided.png")"
if oiiotool --info -v "$work/guided.exr" | grep -q guides; then echo "the EXR names guides"; exit 1; fi
oiiotool "$work/plain.exr" "$work/guided.exr" --diff > /dev/null || { echo "the guides reached the EXR"; exit 1; }
# The spring line lit at the top of the rim (the picture is black there).
top=$(oiiotool "$work/guided.png" --cut 1x1+64+0 --printstats | sed -n 's/^ *Stats Max: \([-0-9.e+ ]*\).*/\1/p')
awk '{ exit !($1 > 0.7) }' <<<"$top" || { echo "no spring line: $top"; exit 1; }
set +e
"$exe" still "$work/tiny.yaml" --out "$work/noguide.exr" --size 64 --quality draft --guides 2> "$work/err.txt"; rc=$?
set -e
[[ $rc -eq 1 ]] && grep -q "error: --guides are drawn on the PNG preview of a domemaster, never on the EXR" "$work/err.txt"
test ! -e "$work/noguide.exr"
echo "delivery_test.sh: ok"
