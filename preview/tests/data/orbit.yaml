# A small show for the preview's tests: a 24^3 generated nebula lit by one star, the camera
# moving along block-style position keys and looking along -Z (no orientation given).
version: 1
show:
  name: orbit
  fps: 10
  frame_end: 19        # frames 0 to 19
dome:
  size: 64
  tilt: 30
camera:
  position:
    interp: linear
    keys:
      - {t: 0, value: [0, 0, 9]}     # start outside the box
      - {t: 1.5, value: [2, 1, 8]}
  exposure: 1          # stops
nebula:
  dust:
    density: 0.5
    box: {origin: [-4, -4, -4], size: [8, 8, 8]}
    generator: {resolution: 24, seed: 3}
  optics: {albedo: 0.6, g: 0.6, rv: 3.1}
stars:
  - name: central
    position: [0, 0, 0]
    spectral_type: B5V
    luminosity: 400
quality:
  preset: draft
