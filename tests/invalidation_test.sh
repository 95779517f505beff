#!/usr/bin/env bash
# Issue 20 item 3: per-frame invalidation. A 600-frame show is rendered; one key late in it is
# edited; `--resume` and `farm status` find exactly the frames whose evaluated state changed and
# say why, and `--resume` renders only those. An edit that reaches no frame's pixels (a comment,
# the frame range extended) redoes nothing that exists. Arguments: the dustdome binary, the
# source directory, a scratch directory.
set -euo pipefail
trap 'echo "invalidation_test.sh:$LINENO: failed (exit $?): $BASH_COMMAND" >&2' ERR
exe=$1 src=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
export DUSTDOME_CACHE_DIR=$work/cache
show=$work/long.yaml
out=$work/frames

# tiny_render.yaml as 600 frames of a 16-pixel dome (60 s at 10 fps), the exposure keyed late:
# flat until 55 s, rising to 58 s and held after.
sed -e 's/frame_start: 0, frame_end: 7/frame_start: 0, frame_end: 599/' -e 's/dome: {size: 32}/dome: {size: 16}/' \
    "$src/tests/data/tiny_render.yaml" > "$show"
cat >> "$show" <<'YAML'
camera:
  position: [0, 0, 3]
  exposure:
    keys: [{t: 0, value: 0}, {t: 55, value: 0}, {t: 58, value: 1}]
YAML
grep -q "frame_end: 599" "$show"
"$exe" render "$show" --out "$out" --quiet > "$work/log0.txt" 2>&1
grep -q "^tiny: 600 frames rendered, 0 already complete" "$work/log0.txt"

# An edit that changes no frame's state: nothing is redone.
echo "# a comment" >> "$show"
"$exe" render "$show" --out "$out" --resume --quiet > "$work/log1.txt" 2>&1
grep -q "^tiny: 0 frames rendered, 600 already complete" "$work/log1.txt"

# The last key's value edited: the frames after 55 s (551-599) change, no other.
sed -i 's/{t: 58, value: 1}/{t: 58, value: 2}/' "$show"
rc=0
"$exe" farm status "$show" --out "$out" > "$work/status.txt" 2>&1 || rc=$?
cat "$work/status.txt"
[[ $rc -eq 3 ]] || { echo "farm status: expected exit 3, got $rc"; exit 1; }
grep -q "^invalid:  49 (551-599)$" "$work/status.txt"
grep -q "^  frame 551: .*tiny.00551.exr was rendered before camera.exposure changed$" "$work/status.txt"
before=$(stat -c %Y "$out/tiny.00100.exr")
"$exe" render "$show" --out "$out" --resume --quiet > "$work/log2.txt" 2>&1
[[ $(grep -c "will be redone" "$work/log2.txt") -eq 49 ]] || { cat "$work/log2.txt"; exit 1; }
grep -q "^dustdome: frame 551 will be redone: .*tiny.00551.exr was rendered before camera.exposure changed$" "$work/log2.txt"
grep -q "^dustdome: frame 599 will be redone: " "$work/log2.txt"
if grep -q "frame 550 will be redone" "$work/log2.txt"; then echo "unexpected: grep -q 'frame 550 will be redone' '$work/log2.txt'"; exit 1; fi
grep -q "^tiny: 49 frames rendered, 551 already complete" "$work/log2.txt"
[[ $(stat -c %Y "$out/tiny.00100.exr") == "$before" ]]
# The redone frame carries the new state.
exrheader "$out/tiny.00599.exr" | grep -q '"exposure": 2,$'

# The show extended by 51 frames: only the new ones are rendered.
sed -i 's/frame_end: 599/frame_end: 650/' "$show"
"$exe" render "$show" --out "$out" --resume --quiet > "$work/log3.txt" 2>&1
grep -q "^tiny: 51 frames rendered, 600 already complete" "$work/log3.txt"
grep -q "^dustdome: 51 frames missing, to render: 600-650$" "$work/log3.txt"
# The stamps record what was rendered: --size and --quality, not the show's (issue 20: a
# `--size 1024` render was stamped with the show's size); --resume at the same options skips.
"$exe" render "$show" --frames 0-1 --size 24 --quality preview --out "$work/sized" --quiet > "$work/log4.txt" 2>&1
header=$(exrheader "$work/sized/tiny.00001.exr")
grep -q '"size": 24,' <<<"$header"
grep -q '"preset": "preview"' <<<"$header"
"$exe" render "$show" --frames 0-1 --size 24 --quality preview --out "$work/sized" --resume --quiet > "$work/log5.txt" 2>&1
grep -q "^tiny: 0 frames rendered, 2 already complete" "$work/log5.txt"
# Every 60th frame (issue 20: `--frames 0-599:60` was refused).
"$exe" render "$show" --frames 0-599:60 --out "$work/stepped" --quiet > "$work/log6.txt" 2>&1
grep -q "^tiny: 10 frames rendered, 0 already complete" "$work/log6.txt"
test -e "$work/stepped/tiny.00540.exr" && test ! -e "$work/stepped/tiny.00541.exr"
echo "invalidation_test.sh: ok"
