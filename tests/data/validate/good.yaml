# validate says ok and render renders (tests/validate_render_test.sh).
show: {name: good, duration: 0.1}
dome: {size: 16}
nebula: {dust: {generator: {resolution: 8}}}
output: {exr_colorspace: ACEScg, ocio_display: sRGB - Display, ocio_view: ACES 1.0 - SDR Video}
