#!/usr/bin/env bash
# Farm tasks starting together on one shared cache (issue [farm] item 3), as processes: four
# `dustdome table` processes ask a fresh cache for the same new table at once. Exactly one must
# compute it (the flock holder); the others wait and load its entry; all four get the same table.
# (core/optics/tests/table_cache_race_test.cpp races cache objects within one process.)
# Usage: cache_race_test.sh DUSTDOME WORK_DIR
set -euo pipefail
dustdome=$1 work=$2
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }
pids=()
for i in 1 2 3 4; do
  # About a second of Monte-Carlo on one thread each: long enough that all four overlap.
  "$dustdome" table --tau-count 40 --photons 20000 --threads 1 --cache-dir "$work/cache" \
    --out "$work/table-$i.exr" >"$work/out-$i.txt" 2>&1 &
  pids+=($!)
done
for p in "${pids[@]}"; do wait "$p" || fail "a table process failed: $(cat "$work"/out-*.txt)"; done
cat "$work"/out-*.txt | grep '^table:'
computed=$(cat "$work"/out-*.txt | grep -c '^table: .*: computed (' || true)
loaded=$(cat "$work"/out-*.txt | grep -c '^table: .*: loaded (' || true)
((computed == 1 && loaded == 3)) || fail "computed $computed times and loaded $loaded times (want 1 and 3)"
for i in 2 3 4; do cmp "$work/table-1.exr" "$work/table-$i.exr" || fail "process $i got another table"; done
leftover=$(find "$work/cache" -type f ! -name '*.ddtab' ! -name '*.ddtab.lock')
[[ -z $leftover ]] || fail "temporary files left in the cache: $leftover"
echo "PASS"
rm -rf "$work"
