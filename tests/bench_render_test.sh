#!/bin/sh
# dustdome bench render --quick prints every row of the paper's table and both reference kernels
# (the trivial one-fetch march and the two-fetch floor), each with a positive frame rate.
set -u
dustdome=$1
out=$("$dustdome" bench render --quick) || { echo "bench render --quick failed"; exit 1; }
echo "$out"
for row in "1 star" "1 star, 3 multires levels" "2 stars" "3 stars" "4 stars" "5 stars" \
           "two-fetch floor (no physics)" "trivial one-fetch march"; do
  # The configuration column is 28 characters wide; the frame rate follows it.
  fps=$(echo "$out" | awk -v row="$row" 'substr($0, 1, length(row)) == row && substr($0, length(row) + 1, 2) ~ /^ +$/ { print substr($0, 29) }' | awk '{ print $1 }')
  if [ -z "$fps" ]; then echo "row missing: $row"; exit 1; fi
  if ! awk -v f="$fps" 'BEGIN { exit !(f > 0) }'; then echo "row without a positive frame rate: $row ($fps)"; exit 1; fi
done
echo "all rows present"
