#!/usr/bin/env bash
# dustdome render against clumsy and hostile use (issue 18), end to end: the whole render's
# memory is checked before anything is allocated (--memory-budget, --face-size); two renders of
# the same frames into one folder are kept apart while disjoint ones run side by side; what a
# render killed with SIGKILL leaves (its claim, its temporaries) is cleaned up by the next one,
# and --resume completes; no pattern can write outside the output folder. Arguments: the
# dustdome binary, the source directory, a scratch directory.
set -euo pipefail
trap 'echo "hostile_render_test.sh:$LINENO: failed (exit $?): $BASH_COMMAND" >&2' ERR
exe=$1 src=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
export DUSTDOME_CACHE_DIR=$work/cache

tiny=$src/tests/data/tiny_render.yaml
out=$work/out

# fails CMD...: CMD exits 1; its stderr is in $work/err.txt.
fails() {
    local rc=0
    "$@" 2> "$work/err.txt" || rc=$?
    cat "$work/err.txt"
    [[ $rc -eq 1 ]] || { echo "expected exit 1, got $rc: $*"; return 1; }
}

# 1. Memory: one budget for the whole render, checked before anything is allocated.
fails "$exe" render "$src/shows/default.yaml" --out "$out/budget" --memory-budget 0.01 --quiet
grep -q "^dustdome: error: this render needs about .* more than the memory budget of 10.2 MiB; " "$work/err.txt"
test ! -e "$out/budget/default.00000.exr"
# --face-size 16384: the cube texture the ray-caster writes and the resampler reads (6 faces of
# 16384^2 RGBA float32, 24 GiB), one face's march targets and star passes' sum with their levels
# (16 GiB) and one face's multires combination (13.3 GiB; docs/limits.md) are refused at once;
# they were allocated until 6.4 GB and then failed.
fails "$exe" render "$tiny" --out "$out/faces" --face-size 16384 --memory-budget 8 --quiet
grep -q "cube faces 53.3 GiB" "$work/err.txt"

# 2. Two renders of the same frames: the second is refused, naming the first. The scattering
# table is computed into the cache first: a render stopped while it held the table's lock would
# hold up the others for the lock's 30 minutes (a race that hung this test under load). The
# first render's frames are large (seconds of work) so that it is still running when stopped.
"$exe" render "$tiny" --out "$out/warm" --quiet --frames 0
"$exe" render "$tiny" --out "$out/shared" --quiet --frames 0-5 --size 1024 &
first=$!
for _ in $(seq 200); do
    compgen -G "$out/shared/.dustdome/claim-*" > /dev/null && break
    sleep 0.05
done
kill -STOP "$first"  # hold it inside its render
fails "$exe" render "$tiny" --out "$out/shared" --quiet --frames 5-6
grep -q "^dustdome: error: frame 5 in $out/shared is being rendered by another dustdome (pid $first on " "$work/err.txt"
# Disjoint frames, as a farm's chunks: side by side.
"$exe" render "$tiny" --out "$out/shared" --quiet --frames 6-7
test -e "$out/shared/tiny.00007.exr"
kill -CONT "$first"
wait "$first"
[[ $(find "$out/shared" -maxdepth 1 -name 'tiny.*.exr' | wc -l) -eq 8 ]]
[[ $(oiiotool --info "$out/shared/tiny.00005.exr") == *"1024 x 1024"* ]]

# 3. kill -9: the killed render's claim and temporaries go; --resume completes.
"$exe" render "$tiny" --out "$out/killed" --quiet &
victim=$!
for _ in $(seq 200); do
    compgen -G "$out/killed/.dustdome/claim-*" > /dev/null && break
    sleep 0.05
done
kill -KILL "$victim"
wait "$victim" || true
# What a SIGKILL in the middle of a write leaves: a temporary beside its frame.
printf 'half a frame' > "$out/killed/tiny.00003.exr.tmp-$victim-0"
printf 'not ours' > "$out/killed/notes.txt.tmp-$victim-0"
"$exe" render "$tiny" --out "$out/killed" --resume 2> "$work/err.txt"
cat "$work/err.txt"
grep -q "^dustdome: removed 1 temporary files left by a killed render$" "$work/err.txt"
test ! -e "$out/killed/tiny.00003.exr.tmp-$victim-0"
test -e "$out/killed/notes.txt.tmp-$victim-0"
[[ $(find "$out/killed" -maxdepth 1 -name 'tiny.*.exr' | wc -l) -eq 8 ]]
[[ -z $(find "$out/killed/.dustdome" -name 'claim-*') ]]

# 4. Nothing outside the output folder: an absolute or climbing --pattern is refused.
fails "$exe" render "$tiny" --out "$out/escape" --pattern "/tmp/x{frame}.{ext}" --quiet
grep -q "^dustdome: error: --pattern '/tmp/x{frame}.{ext}' must be relative to the output folder" "$work/err.txt"
fails "$exe" render "$tiny" --out "$out/escape" --pattern "a/../../x{frame}.{ext}" --quiet
grep -q "must not leave the output folder" "$work/err.txt"
[[ -z $(find "$work" -maxdepth 1 -name 'x*') ]]
echo "hostile_render_test.sh: all passed"
