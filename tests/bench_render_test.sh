#!/bin/sh
# dustdome bench render --quick prints every row of the paper's table and both reference kernels
# (the trivial one-fetch march and the two-fetch floor), and what it prints holds together: each
# row's sample rate is its frame rate times the samples per frame (the bench counts what it
# marches), and the GPU table's interpolation error is a measured number (finite, non-negative;
# docs/rendering.md). Timings themselves are not checked here: they are the bench's output, not
# a test of it.
set -u
dustdome=$1
out=$("$dustdome" bench render --quick) || { echo "bench render --quick failed"; exit 1; }
echo "$out"
spf=$(echo "$out" | sed -n 's/.*, \([0-9.e+-]*\) M samples per frame.*/\1/p')
[ -n "$spf" ] || { echo "no 'M samples per frame' in the header"; exit 1; }
awk -v s="$spf" 'BEGIN { exit !(s > 0) }' || { echo "samples per frame not positive: $spf"; exit 1; }
for row in "1 star" "1 star, 3 multires levels" "2 stars" "3 stars" "4 stars" "5 stars" \
           "two-fetch floor (no physics)" "trivial one-fetch march"; do
  # The configuration column is 28 characters wide; fps, paper, Msamples/s and vs trivial follow.
  rest=$(echo "$out" | awk -v row="$row" 'substr($0, 1, length(row)) == row && substr($0, length(row) + 1, 2) ~ /^ +$/ { print substr($0, 29) }')
  if [ -z "$rest" ]; then echo "row missing: $row"; exit 1; fi
  fps=$(echo "$rest" | awk '{ print $1 }')
  msps=$(echo "$rest" | awk '{ print $3 }')
  if ! awk -v f="$fps" 'BEGIN { exit !(f > 0) }'; then echo "row without a positive frame rate: $row ($fps)"; exit 1; fi
  # Printed to 2 decimals (fps), 4 digits (samples per frame) and 1 decimal (Msamples/s).
  if ! awk -v f="$fps" -v s="$spf" -v m="$msps" 'BEGIN { e = f * s; d = m - e; if (d < 0) d = -d; exit !(d <= 0.051 + 0.0006 * e + 0.005 * s) }'; then
    echo "row $row: $msps Msamples/s is not $fps fps x $spf M samples per frame"; exit 1
  fi
done
# "interpolation error at most 2.7e-03 of its largest value, 1.07 Monte-Carlo standard errors"
err=$(echo "$out" | sed -n 's/.*interpolation error at most \([0-9.e+-]*\) of its largest value, \([0-9.]*\) Monte-Carlo.*/\1 \2/p')
[ -n "$err" ] || { echo "no table error line"; exit 1; }
echo "$err" | awk '{ exit !($1 >= 0 && $1 < 1 && $2 >= 0 && $2 < 1e6) }' || { echo "table error not a measured fraction: $err"; exit 1; }
echo "all rows present and consistent"
