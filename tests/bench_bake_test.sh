#!/bin/sh
# dustdome bench bake prints a row per star count (1-5), with and without the object-space
# multiple scattering, each bake's median, minimum and maximum in that order, and the share of
# the grid's voxels in occupied blocks as a percentage; bench render's lit rows print the bake
# alone (ms) and its share of the frame. Timings themselves are not checked here: they are the
# benches' output, not a test of them.
set -u
dustdome=$1
out=$("$dustdome" bench bake --resolution 24 --repetitions 2) || { echo "bench bake failed"; exit 1; }
echo "$out"
frac=$(echo "$out" | sed -n 's/.*nebula (\([0-9.]*\)% of its voxels in occupied blocks).*/\1/p')
[ -n "$frac" ] || { echo "no occupied fraction in the header"; exit 1; }
awk -v f="$frac" 'BEGIN { exit !(f >= 0 && f <= 100) }' || { echo "occupied fraction not a percentage: $frac"; exit 1; }
for multiple in - object; do
  for stars in 1 2 3 4 5; do
    row=$(echo "$out" | awk -v s="$stars" -v m="$multiple" '$1 == s && $2 == m')
    [ -n "$row" ] || { echo "row missing: $stars stars, multiple $multiple"; exit 1; }
    echo "$row" | awk '{ exit !($3 > 0 && $4 > 0 && $4 <= $3 && $3 <= $5) }' ||
      { echo "row $stars $multiple: not median within [min, max], all positive: $row"; exit 1; }
  done
done
[ "$(echo "$out" | awk '$1 ~ /^[1-5]$/' | wc -l)" -eq 10 ] || { echo "not 10 rows"; exit 1; }
out=$("$dustdome" bench render --quick --max-stars 1) || { echo "bench render --quick failed"; exit 1; }
echo "$out"
# "1 star" row: fps paper Msamples/s vs-trivial bake bake-ms bake/frame vs-exact worst.
row=$(echo "$out" | awk 'substr($0, 1, 6) == "1 star" && substr($0, 7, 2) ~ /^ +$/ { print substr($0, 29) }')
[ -n "$row" ] || { echo "row missing: 1 star"; exit 1; }
echo "$row" | awk '{ ms = $6 + 0; share = $7; sub(/%$/, "", share); share += 0; exit !(ms > 0 && share > 0 && share < 100) }' ||
  { echo "1 star: the bake alone not a positive time and share of the frame: $row"; exit 1; }
echo "all bake rows present and consistent"
