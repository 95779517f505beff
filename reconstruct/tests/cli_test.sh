#!/usr/bin/env bash
# dustdome reconstruct end to end: the bench's synthetic pair at 32x32 (written as EXR, read,
# aligned, reconstructed at given angles, outputs written; the angle search has unit tests),
# then the command on those files, then its clear errors. Arguments: the dustdome binary, a
# scratch folder.
set -euo pipefail
dustdome=$1 work=$2
rm -rf "$work" && mkdir -p "$work"
out=$("$dustdome" bench reconstruct --size 32 --levels 3 --repeat 1 --no-search)
echo "$out"
[[ $out == *"median"* ]]
pair=$(dirname "$(mktemp -u)")/dustdome_bench_reconstruct
"$dustdome" reconstruct "$pair/radio.exr" "$pair/halpha.exr" --pipeline radio --frequency-ghz 5 \
    --size 32 --levels 3 --inclination 73 --orientation 20 --out "$work/out" > "$work/log.txt"
grep -q "level 3/3" "$work/log.txt"          # progress per level and iteration
grep -q "inclination: 73 deg" "$work/out/report.txt"
for f in gas_map.exr dust_map.exr first_model.exr visible_model.exr nebula.vdb nebula_show.yaml; do
  test -s "$work/out/$f" || { echo "missing $f"; exit 1; }
done
# Errors name the file or the option.
msg=$("$dustdome" reconstruct "$work/none.fits" "$pair/halpha.exr" --frequency-ghz 5 2>&1 || true)
[[ $msg == *"$work/none.fits: error: cannot read the FITS image"* ]] || { echo "$msg"; exit 1; }
msg=$("$dustdome" reconstruct "$pair/radio.exr" "$pair/halpha.exr" 2>&1 || true)
[[ $msg == *"--frequency-ghz: the radio pipeline needs"* ]] || { echo "$msg"; exit 1; }
msg=$("$dustdome" reconstruct "$pair/radio.exr" "$pair/halpha.exr" --pipeline optical 2>&1 || true)
[[ $msg == *"--pipeline: 'optical' must be radio, infrared or joint"* ]] || { echo "$msg"; exit 1; }
echo ok
