# A tiny show for the farm tests (farm/tests/*.sh): 6 frames of a 128^2 domemaster from a 32^3
# generated nebula, one star, the camera moving, draft quality: about a second per frame on the
# 2-core development machine, so that a job array of it finishes in seconds.
version: 1
show:
  name: tiny
  fps: 6
  duration: 1          # seconds -> frames 0 to 5
dome:
  size: 128
  fov: 180
  tilt: 20
camera:
  position:
    keys:
      - {t: 0, value: [0, 1, 8]}
      - {t: 1, value: [3, 1, 7.4]}
    interp: linear
  look_at: [0, 0, 0]
  up: [0, 1, 0]
nebula:
  dust:
    density: 0.8
    box: {origin: [-5, -5, -5], size: [10, 10, 10]}
    generator:
      resolution: 32
      seed: 3
  optics: {albedo: 0.6, g: 0.6, rv: 3.1}
stars:
  - name: central
    position: [0, 0, 0]
    spectral_type: B5V
    luminosity: 800
quality:
  preset: draft
output:
  directory: renders/tiny   # the tests always pass --out
