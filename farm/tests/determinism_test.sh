#!/usr/bin/env bash
# A frame is the same file whether it was rendered in one run, in chunks, or alone (issue [farm]
# item 4), and `dustdome farm status` tells complete, missing and invalid frames apart.
# Usage: determinism_test.sh DUSTDOME SOURCE_DIR WORK_DIR CACHE_DIR
# Frames are compared byte for byte: every stamp (show, frame, show time, parameters, version,
# show hash, quality, colour space) is a function of the show and the frame, none is wall-clock.
set -euo pipefail
dustdome=$1 src=$2 work=$3
export DUSTDOME_CACHE_DIR=$4  # shared with the Slurm test: the scattering table is computed once
show=$src/farm/tests/data/tiny.yaml
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }

"$dustdome" render "$show" --quiet --out "$work/one-run" >/dev/null
"$dustdome" render "$show" --quiet --out "$work/chunks" --frames 0-2 >/dev/null
"$dustdome" render "$show" --quiet --out "$work/chunks" --frames 3-5 >/dev/null
"$dustdome" render "$show" --quiet --out "$work/alone" --frames 4 >/dev/null
n=0
for f in "$work"/one-run/tiny.*.exr; do
  name=$(basename "$f")
  cmp "$f" "$work/chunks/$name" || fail "$name differs between one run and two chunks"
  n=$((n + 1))
done
((n == 6)) || fail "expected 6 frames from the one run, found $n"
cmp "$work/one-run/tiny.00004.exr" "$work/alone/tiny.00004.exr" || fail "frame 4 rendered alone differs"
echo "6 frames identical in one run and in two chunks; frame 4 identical alone"

# farm status: complete (exit 0), then one frame missing and one broken (exit 3).
out=$("$dustdome" farm status "$show" --out "$work/chunks") || fail "status of a complete sequence: exit $?"
grep -qx "complete: 6 (0-5)" <<<"$out" || fail "status of the complete sequence: $out"
rm "$work/chunks/tiny.00002.exr"
head -c 1000 "$work/one-run/tiny.00004.exr" >"$work/chunks/tiny.00004.exr"  # truncated
set +e
out=$("$dustdome" farm status "$show" --out "$work/chunks")
rc=$?
set -e
echo "$out"
((rc == 3)) || fail "status of an incomplete sequence exited $rc, not 3"
grep -qx "complete: 4 (0-1,3,5)" <<<"$out" || fail "complete frames"
grep -qx "missing:  1 (2)" <<<"$out" || fail "missing frames"
grep -qx "invalid:  1 (4)" <<<"$out" || fail "invalid frames"
grep -q "^  frame 4: .*tiny.00004.exr" <<<"$out" || fail "the reason for frame 4"

# --missing-only builds the array over exactly those frames.
script=$("$dustdome" farm submit "$show" --out "$work/chunks" --chunk 1 --missing-only --dry-run 2>/dev/null)
grep -qx "#SBATCH --array=0-1" <<<"$script" || fail "--missing-only array: $script"
grep -q "^chunks=($" <<<"$script" || fail "--missing-only lists its chunks"
[[ $(sed -n '/^chunks=($/,/^)$/p' <<<"$script" | sed '1d;$d' | tr -d ' ' | paste -sd' ') == "2 4" ]] ||
  fail "--missing-only chunks: $(sed -n '/^chunks=($/,/^)$/p' <<<"$script")"
# ... and running its tasks here (as Slurm would) completes the sequence, identical again.
for task in 0 1; do
  SLURM_ARRAY_TASK_ID=$task bash <(echo "$script") >/dev/null 2>&1 || fail "task $task of the --missing-only script"
done
"$dustdome" farm status "$show" --out "$work/chunks" >/dev/null || fail "status after the --missing-only tasks"
for f in "$work"/one-run/tiny.*.exr; do
  cmp "$f" "$work/chunks/$(basename "$f")" || fail "$(basename "$f") differs after --missing-only"
done
echo "PASS"
rm -rf "$work"
