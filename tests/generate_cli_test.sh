#!/usr/bin/env bash
# dustdome generate takes what a show's generator takes: its options' ranges are the show
# schema's (issue 20: `--noise-octaves 0` was accepted here and refused in a show file).
# Arguments: the dustdome binary, a scratch directory.
set -euo pipefail
trap 'echo "generate_cli_test.sh:$LINENO: failed (exit $?): $BASH_COMMAND" >&2' ERR
exe=$1 work=$2
rm -rf "$work"
mkdir -p "$work"
"$exe" generate --out "$work/ok.vdb" --resolution 16 --noise-octaves 16 > /dev/null
test -s "$work/ok.vdb"
refused() {  # refused MESSAGE ARGS...: generate exits non-zero with MESSAGE and writes nothing
    local msg=$1 rc=0
    shift
    "$exe" generate --out "$work/bad.vdb" --resolution 16 "$@" > /dev/null 2> "$work/err.txt" || rc=$?
    [[ $rc -ne 0 ]] || { echo "generate $*: accepted"; return 1; }
    grep -qF -- "$msg" "$work/err.txt" || { cat "$work/err.txt"; return 1; }
    test ! -e "$work/bad.vdb"
}
refused "--noise-octaves: 0 is not in [1, 16]" --noise-octaves 0
refused "--noise-octaves: 17 is not in [1, 16]" --noise-octaves 17
refused "--center: 5 is not in [-1, 1]" --center 0 0 5
refused "--noise-amplitude: -1 is not" --noise-amplitude -1
refused "--noise-amplitude: 4 is not in [0, 3]" --noise-amplitude 4
# Named recipes (issue 22): an unknown name is refused with a suggestion; a recipe's values are
# overridden by the options given, so the same recipe with its own value gives the same grid
# (the hash of the raw data file), and another value a different one.
refused "unknown generator recipe 'filament' (did you mean 'filaments'?); known: bubble, filaments, globule, cavity" --recipe filament
for recipe in bubble filaments globule cavity; do
  "$exe" generate --out "$work/$recipe.json" --resolution 16 --recipe "$recipe" > "$work/out.txt"
  grep -qF "recipe $recipe, density 16x16x16 voxels" "$work/out.txt" || { cat "$work/out.txt"; exit 1; }
done
"$exe" generate --out "$work/same.json" --resolution 16 --recipe filaments --noise-ridge 1 > /dev/null
"$exe" generate --out "$work/other.json" --resolution 16 --recipe filaments --noise-ridge 0.5 > /dev/null
cmp "$work/filaments.raw" "$work/same.raw"
! cmp -s "$work/filaments.raw" "$work/other.raw"
! cmp -s "$work/filaments.raw" "$work/bubble.raw"
# The same limits in a show file.
cat > "$work/show.yaml" <<'YAML'
show: {name: g, duration: 1}
nebula: {dust: {generator: {resolution: 16, noise_octaves: 0}}}
YAML
rc=0
"$exe" validate "$work/show.yaml" > /dev/null 2> "$work/err.txt" || rc=$?
[[ $rc -ne 0 ]] && grep -q "noise_octaves" "$work/err.txt"
echo "generate_cli_test.sh: ok"
