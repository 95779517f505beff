# Pixel checks of delivered frames with an independent reader (oiiotool, Debian's
# openimageio-tools), for the script tests (source this file). A test of a frame looks at its
# pixels, not only at its metadata (README "Standards"). Each function fails (returns non-zero,
# with a message) when the frame is wrong.

# stats FILE [oiiotool ops...]: the --printstats block of the image after the ops.
frame_stats() {
    local f=$1
    shift
    oiiotool "$f" "$@" --printstats
}

# The four numbers of a "Stats NAME:" line, one per channel (R G B A).
stats_row() {  # stats name
    sed -n "s/^ *Stats $2: \([-0-9.e+ ]*\).*/\1/p" <<<"$1" | head -1
}

# check_domemaster FILE: every value finite, RGB never negative, something lit inside the
# circle, and the frame's corners (outside the fisheye circle) black: with alpha 0 in an EXR,
# opaque (alpha 1, or no alpha as in JPEG) in a display-referred preview (issue 22).
check_domemaster() {
    local f=$1 s w h
    s=$(frame_stats "$f") || { echo "$f: unreadable"; return 1; }
    [[ $(stats_row "$s" NanCount) =~ ^0(\ 0){2,3}\ *$ ]] || { echo "$f: NaN values: $(stats_row "$s" NanCount)"; return 1; }
    [[ $(stats_row "$s" InfCount) =~ ^0(\ 0){2,3}\ *$ ]] || { echo "$f: infinite values: $(stats_row "$s" InfCount)"; return 1; }
    awk '{ exit !($1 >= 0 && $2 >= 0 && $3 >= 0) }' <<<"$(stats_row "$s" Min)" || { echo "$f: negative values: $(stats_row "$s" Min)"; return 1; }
    awk '{ exit !($1 + $2 + $3 > 0) }' <<<"$(stats_row "$s" Max)" || { echo "$f: black"; return 1; }
    read -r w h < <(oiiotool --info "$f" | sed -n 's/.*: *\([0-9]*\) x *\([0-9]*\),.*/\1 \2/p')
    local n=$((w / 16 > 1 ? w / 16 : 1))
    for corner in "+0+0" "+$((w - n))+0" "+0+$((h - n))" "+$((w - n))+$((h - n))"; do
        local c
        c=$(frame_stats "$f" --cut "${n}x${n}$corner")
        if [[ $f == *.exr ]]; then
            awk '{ exit !($1 == 0 && $2 == 0 && $3 == 0 && $4 == 0) }' <<<"$(stats_row "$c" Max)" ||
                { echo "$f: the corner $corner outside the circle is not black with alpha 0: $(stats_row "$c" Max)"; return 1; }
        else
            awk '{ exit !($1 == 0 && $2 == 0 && $3 == 0 && (NF == 3 || $4 == 1)) }' <<<"$(stats_row "$c" Max)" ||
                { echo "$f: the corner $corner outside the circle is not opaque black: $(stats_row "$c" Max)"; return 1; }
            awk '{ exit !(NF == 3 || $4 == 1) }' <<<"$(stats_row "$c" Min)" ||
                { echo "$f: the corner $corner outside the circle is not opaque: $(stats_row "$c" Min)"; return 1; }
        fi
    done
}

# check_lit_image FILE: every value finite, RGB never negative, something lit (perspective and
# cube images, which have no circle).
check_lit_image() {
    local f=$1 s
    s=$(frame_stats "$f") || { echo "$f: unreadable"; return 1; }
    [[ $(stats_row "$s" NanCount) =~ ^0\ 0\ 0(\ 0)?\ *$ ]] || { echo "$f: NaN values"; return 1; }
    [[ $(stats_row "$s" InfCount) =~ ^0\ 0\ 0(\ 0)?\ *$ ]] || { echo "$f: infinite values"; return 1; }
    awk '{ exit !($1 >= 0 && $2 >= 0 && $3 >= 0) }' <<<"$(stats_row "$s" Min)" || { echo "$f: negative values"; return 1; }
    awk '{ exit !($1 + $2 + $3 > 0) }' <<<"$(stats_row "$s" Max)" || { echo "$f: black"; return 1; }
}

# check_same_pixels A B: identical pixels (oiiotool --diff with no tolerance).
check_same_pixels() {
    oiiotool --fail 0 --diff "$1" "$2" > /dev/null || { oiiotool --fail 0 --diff "$1" "$2"; echo "$1 and $2 differ"; return 1; }
}
