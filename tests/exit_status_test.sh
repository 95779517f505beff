#!/usr/bin/env bash
# One table of exit statuses for every command (README "Exit status"; issue 20: a missing file
# exited 105 and other bad input 1). Arguments: the dustdome binary, the source directory, a
# scratch directory.
set -euo pipefail
trap 'echo "exit_status_test.sh:$LINENO: failed (exit $?): $BASH_COMMAND" >&2' ERR
exe=$1 src=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
export DUSTDOME_CACHE_DIR=$work/cache
status() {  # status EXPECTED ARGS...
    local want=$1 rc=0
    shift
    "$exe" "$@" > "$work/out.txt" 2>&1 || rc=$?
    [[ $rc -eq $want ]] || { echo "dustdome $*: exit $rc, expected $want"; cat "$work/out.txt"; return 1; }
}
status 0 --version
status 0 render --help
status 0 validate "$src/shows/default.yaml"
# Bad input: 1, whether CLI11 or dustdome finds it.
status 1 validate "$work/missing.yaml"
status 1 render "$work/missing.yaml"
status 1 still "$src/shows/default.yaml" --size 5 --out "$work/x.exr"
status 1 render "$src/shows/default.yaml" --size abc
status 1 validate "$src/timeline/tests/data/bad/albedo_range.yaml"
status 1 render "$src/shows/default.yaml" --frames 5-3 --out "$work/o"
status 1 eval "$src/shows/default.yaml" --frame 9999
status 1 generate --out "$work/g.vdb" --noise-octaves 0
# Command lines that do not parse: 2.
status 2 render
status 2 render "$src/shows/default.yaml" --no-such-option
status 2 no-such-command
status 2 eval "$src/shows/default.yaml" --frame 1 --time 2
# farm status of frames not rendered yet: 3.
status 3 farm status "$src/shows/default.yaml" --out "$work/none"
echo "exit_status_test.sh: ok"
