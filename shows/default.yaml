# The default show (README, `dustdome demo`): a fly-in through a reflection nebula. The camera
# enters a cavity in a turbulent cloud (the `cavity` recipe, docs/volumes.md) through its open
# mouth and flies toward the B0V star inside, ending 0.5 pc beside it: the cavity's walls fill the
# dome with wisps and dark lanes, the forward-scattering glow grows around the star ahead, and
# the thin dust between is a blue veil. The exposure is metered (camera.metering: auto, the
# default) with 0.7 stops of compensation.
# 24 frames of a 1024^2 domemaster at 24 fps, draft quality (docs/performance.md, "Sequence").
version: 1
show:
  name: default
  fps: 24
  duration: 1          # seconds -> frames 0 to 23
dome:
  size: 1024
  fov: 180
  tilt: 30             # the camera's forward direction 30 degrees above the front horizon
camera:
  position:
    keys:
      - {t: 0, value: [0.4, 0.5, 4.3]}
      - {t: 0.5, value: [0.45, 0.4, 2.4]}
      - {t: 1, value: [0.7, 0.35, 0.9]}
    interp: catmull_rom
    constant_speed: true
  look_at: [-0.2, -0.1, -2.5]
  up: [0, 1, 0]
  exposure: 0.7        # stops over the metered exposure: the glow around the star may bloom
nebula:
  dust:
    density: 1.0       # tau_sct per pc at relative density 1
    box: {origin: [-5, -5, -5], size: [10, 10, 10]}
    generator:
      recipe: cavity
      resolution: 128
      seed: 2
  optics: {albedo: 0.6, g: 0.6, rv: 3.1}
stars:
  - name: central
    position: [0, 0, 0.5]
    spectral_type: B0V
    luminosity: 5000
quality:
  preset: draft
output:
  directory: ../renders/default
  formats: [exr, png]
