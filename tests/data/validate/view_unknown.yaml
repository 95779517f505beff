# A view the display does not have.
show: {name: view, duration: 0.1}
dome: {size: 16}
nebula: {dust: {generator: {resolution: 8}}}
output: {ocio_display: sRGB - Display, ocio_view: ACES SDR}
