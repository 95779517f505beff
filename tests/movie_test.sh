#!/usr/bin/env bash
# Issue 20 item 7: a review movie and a labelled contact sheet. `render --movie` encodes the
# PNG previews of a few tiny frames to an H.264 MP4 once they all exist, through a temporary
# name; ffprobe (Debian's ffmpeg) reads it back: the frame count, the size, the codec, the rate.
# `dustdome movie DIR` does the same from a folder, in frame order; without ffmpeg the error
# says so. The contact sheet has a caption strip per frame and the dome rim. Arguments: the
# dustdome binary, the source directory, a scratch directory.
set -euo pipefail
trap 'echo "movie_test.sh:$LINENO: failed (exit $?): $BASH_COMMAND" >&2' ERR
exe=$1 src=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
export DUSTDOME_CACHE_DIR=$work/cache
sed -e 's/frame_end: 7/frame_end: 4/' "$src/tests/data/tiny_render.yaml" > "$work/tiny.yaml"

"$exe" render "$work/tiny.yaml" --out "$work/r" --quality draft --size 64 --quiet --movie "$work/review/tiny.mp4" --contact-sheet > "$work/out.txt"
grep -q "^movie: $work/review/tiny.mp4$" "$work/out.txt"
probe() {  # file: "frames width height codec rate"
    ffprobe -v error -count_frames -select_streams v:0 \
            -show_entries stream=nb_read_frames,width,height,codec_name,r_frame_rate -of csv=p=0 "$1"
}
p=$(probe "$work/review/tiny.mp4")
echo "ffprobe: $p"
# csv order: codec_name, width, height, r_frame_rate, nb_read_frames
[[ $p == "h264,64,64,10/1,5" ]] || { echo "unexpected stream: $p"; exit 1; }
# Only the movie: the temporary file and its frame links are gone.
[[ $(ls -A "$work/review") == tiny.mp4 ]] || { ls -la "$work/review"; exit 1; }
# The pixels: the last frame decoded is its lit PNG preview. Over the frame, within 1/255 on
# average (x264 at CRF 18, "visually lossless"; measured 0.13/255); at any pixel within 16/255:
# yuv420p keeps one chroma sample per 2x2 pixels, and the star's image changes colour within two
# pixels of its white core (measured 11/255 in blue there with the metered exposure of issue 22,
# which lifts the dust around the star; 3/255 at exposure 0).
ffmpeg -v error -y -i "$work/review/tiny.mp4" -vf 'select=eq(n\,4)' -frames:v 1 "$work/last.png"
lit=$(oiiotool "$work/r/tiny.00004.png" --printstats | sed -n 's/^ *Stats Max: \([0-9]*\) .*/\1/p')
[[ $lit -gt 25 ]] || { echo "the preview is black: $lit"; exit 1; }
stats=$(oiiotool "$work/last.png" --ch R,G,B "$work/r/tiny.00004.png" --ch R,G,B --absdiff --printstats)
d=$(sed -n 's/^ *Stats Max: \([-0-9.e+ ]*\).*/\1/p' <<<"$stats")
m=$(sed -n 's/^ *Stats Avg: \([-0-9.e+ ]*\).*/\1/p' <<<"$stats")
awk '{ exit !($1 <= 16/255 && $2 <= 16/255 && $3 <= 16/255) }' <<<"$d" || { echo "the movie's last frame is not its preview: max $d"; exit 1; }
awk '{ exit !($1 <= 1/255 && $2 <= 1/255 && $3 <= 1/255) }' <<<"$m" || { echo "the movie's last frame is not its preview: mean $m"; exit 1; }

# dustdome movie DIR: stepped frames (not consecutive numbers) in frame order.
"$exe" render "$work/tiny.yaml" --out "$work/s" --frames 0-4:2 --quality draft --size 48 --png --quiet
"$exe" movie "$work/s" --out "$work/s.mp4" --fps 24
p=$(probe "$work/s.mp4")
[[ $p == "h264,48,48,24/1,3" ]] || { echo "unexpected stream: $p"; exit 1; }

# No ffmpeg: a clear error, exit 1 (bad input), no movie.
set +e
DUSTDOME_FFMPEG=$work/no-ffmpeg "$exe" movie "$work/s" --out "$work/none.mp4" 2> "$work/err.txt"; rc=$?
set -e
[[ $rc -eq 1 ]] || { echo "exit $rc"; cat "$work/err.txt"; exit 1; }
grep -q "ffmpeg was not found on PATH (install Debian's ffmpeg package" "$work/err.txt" || { cat "$work/err.txt"; exit 1; }
test ! -e "$work/none.mp4"

# The contact sheet: 5 frames on 3 columns, 64-pixel thumbnails, each with a 10-pixel caption strip and 2-pixel gaps,
# the strips lit (the labels), the rim lit where a thumbnail's top edge meets its circle.
sheet=$work/r/tiny.contact.png
grep -q '200 x  *154, 3 channel' <<<"$(oiiotool --info "$sheet")" || { oiiotool --info "$sheet"; exit 1; }
strip=$(oiiotool "$sheet" --cut 64x7+2+68 --printstats | sed -n 's/^ *Stats Max: \([-0-9.e+ ]*\).*/\1/p')
awk '{ exit !($1 > 0.8) }' <<<"$strip" || { echo "no caption: $strip"; exit 1; }
rim=$(oiiotool "$sheet" --cut 2x1+33+2 --printstats | sed -n 's/^ *Stats Max: \([-0-9.e+ ]*\).*/\1/p')
awk '{ exit !($1 >= 0.25) }' <<<"$rim" || { echo "no rim: $rim"; exit 1; }
echo "movie_test.sh: ok"
