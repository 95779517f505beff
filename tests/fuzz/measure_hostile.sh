#!/usr/bin/env bash
# Times dustdome's answer to the hostile inputs of issue 18 (docs/limits.md, "Measured"): writes
# each input into a scratch folder and runs it through the fuzz driver's --replay, a process per
# run (its start, about 0.06 s, included). Not part of the suite (speed is measured, never
# asserted in tests).
# Arguments: the build folder (default build), runs per input (default 5).
set -euo pipefail
build=${1:-build}
runs=${2:-5}
fuzz=$build/bin/dustdome_fuzz
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$(dirname "${BASH_SOURCE[0]}")/../.."

python3 - "$work" <<'EOF'
import sys, os
w = sys.argv[1]
def put(name, data):
    open(os.path.join(w, name), 'wb').write(data if isinstance(data, bytes) else data.encode())
head = "show: {name: h, fps: 30, duration: 100}\n"
keys, i = [], 0
while 50 * len(keys) < 9_900_000:  # a valid show of about 10 MB: 200,000 keys
    keys.append("      - {t: %d.5, value: [%d, 1, 2], interp: linear}\n" % (i, i % 7))
    i += 1
put("show_keys_10mb.yaml", head.replace("100", str(i + 1)) + "camera:\n  position:\n    keys:\n" + "".join(keys))
put("show_unknown_keys_10mb.yaml", head + "".join("k%d: 1\n" % i for i in range(1_000_000))[:10_000_000])
put("show_nested_1e5.yaml", head + "x: " + "[" * 100000 + "]" * 100000 + "\n")
laughs = head + "a0: &a0 [" + ", ".join(["x"] * 10) + "]\n"
for i in range(1, 9):
    laughs += "a%d: &a%d [%s]\n" % (i, i, ", ".join(["*a%d" % (i - 1)] * 10))
put("show_alias_bomb.yaml", laughs)
# Aliases the parser walks: 3,000 stars naming one list of 1,000 keys (149 KB, 3 million keys).
keys = ", ".join("{t: %d, value: [0, 0, %d]}" % (i, i) for i in range(1000))
walked = "show: {name: h, duration: 1}\nstars:\n  - {name: s0, position: {keys: &k [%s]}}\n" % keys
walked += "".join("  - {name: s%d, position: {keys: *k}}\n" % i for i in range(1, 3000))
put("show_alias_bomb_walked.yaml", walked)
put("show_one_scalar_10mb.yaml", head + "x: " + "7" * 10_000_000 + "\n")
put("show_flow_list_10mb.yaml", head + "x: [" + ", ".join(["1e308"] * 1_400_000) + "]\n")
put("show_tiny_tokens_10mb.yaml", head + "x: [" + "1," * 4_900_000 + "1]\n")  # the most nodes per byte
put("show_unknown_keys_60mb.yaml", head + "".join("k%d: 1\n" % i for i in range(5_000_000))[:60_000_000])
put("sidecar_1000cubed.json", '{"format": "dustdome-raw-volume", "version": 1, "dims": [1000, 1000, 1000], '
    '"box": {"origin": [0, 0, 0], "size": [1, 1, 1]}, "grids": {"density": {"file": "v.raw", "components": 1}}}')
def card(k, v):
    c = k.ljust(8) + "= " + v.rjust(20)
    return c.ljust(80)
hdr = card("SIMPLE", "T") + card("BITPIX", "-32") + card("NAXIS", "2") + card("NAXIS1", "100000") + card("NAXIS2", "100000") + "END".ljust(80)
put("fits_100000squared.fits", hdr.ljust(2880).encode() + bytes(2880))
EOF

time_of() {  # target file: the medians of CPU (user + system) and wall seconds over $runs runs
    local cpu=() wall=()
    for _ in $(seq "$runs"); do
        /usr/bin/time -o "$work/time" -f '%U %S %e' "$fuzz" --target "$1" \
            --max-input-seconds 1000 --replay "$2" > /dev/null 2>&1
        read -r c w < <(awk '{printf "%.2f %.2f\n", $1 + $2, $3}' "$work/time")
        cpu+=("$c")
        wall+=("$w")
    done
    median() { printf '%s\n' "$@" | sort -n | sed -n "$(( ($# + 1) / 2 ))p"; }
    printf '| %s | %s | %s s | %s s |\n' "$(basename "$2")" "$1" "$(median "${cpu[@]}")" \
        "$(median "${wall[@]}")"
}
echo "| input | target | CPU, median of $runs | wall, median of $runs |"
echo "|---|---|---|---|"
for f in "$work"/show_*.yaml; do time_of show "$f"; done
time_of sidecar "$work/sidecar_1000cubed.json"
time_of fits "$work/fits_100000squared.fits"
for f in core/volumes/tests/data/bad/*.vdb; do time_of vdb "$f"; done
