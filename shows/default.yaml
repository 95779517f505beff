# The default show (README): a generated reflection nebula, 128^3 voxels, lit by one B star at
# its centre; the camera makes a slow quarter turn around it at constant speed, always looking at
# the star. 60 frames of 1024^2 domemaster at 30 fps.
version: 1
show:
  name: default
  fps: 30
  duration: 2          # seconds -> frames 0 to 59
dome:
  size: 1024
  fov: 180
  tilt: 30             # the nebula appears 30 degrees above the front horizon
camera:
  position:            # a quarter circle of radius 14 pc in the y = 1 plane
    keys:
      - {t: 0, value: [0, 1, 14]}
      - {t: 0.6667, value: [7, 1, 12.124]}
      - {t: 1.3333, value: [12.124, 1, 7]}
      - {t: 2, value: [14, 1, 0]}
    interp: catmull_rom
    constant_speed: true
  look_at: [0, 0, 0]
  up: [0, 1, 0]
nebula:
  dust:
    density: 0.4       # tau_sct per pc at relative density 1
    box: {origin: [-5, -5, -5], size: [10, 10, 10]}
    generator:
      resolution: 128
      seed: 7
  optics: {albedo: 0.6, g: 0.6, rv: 3.1}
stars:
  - name: central
    position: [0, 0, 0]
    spectral_type: B5V
    luminosity: 800
quality:
  preset: preview
output:
  directory: ../renders/default
  formats: [exr, png]
