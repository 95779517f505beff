# A show that renders in a fraction of a second per frame (tests/hostile_render_test.sh): 8 frames
# of a 32-pixel dome from an 8^3 nebula.
show: {name: tiny, fps: 10, frame_start: 0, frame_end: 7}
dome: {size: 32}
nebula:
  dust:
    box: {origin: [-1, -1, -1], size: [2, 2, 2]}
    generator: {resolution: 8}
stars: [{name: s, position: [0, 0, 0]}]
quality: {preset: draft}
output: {directory: frames}
