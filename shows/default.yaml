# The default show (README, `dustdome demo`): a generated reflection nebula, 128^3 voxels, lit by
# one B star at its centre; the camera swings 60 degrees around it at constant speed, close
# enough that the nebula fills the lower half of the dome, always looking at the star. The dust is
# dense enough (tau_sct 1 per pc at the shell's peak) that light reaching the outer layers is
# reddened, so the nebula goes from blue-white near the star to brown at its edges.
# 24 frames of a 1024^2 domemaster at 24 fps, draft quality: the whole show renders in under two
# minutes on the 2-core development machine (docs/performance.md, "Sequence").
version: 1
show:
  name: default
  fps: 24
  duration: 1          # seconds -> frames 0 to 23
dome:
  size: 1024
  fov: 180
  tilt: 25             # the star appears 25 degrees above the front horizon
camera:
  position:            # 60 degrees of a circle of radius 6.5 pc, 1.5 pc above the star's plane
    keys:                # (further round, the far-side cloud's cut at the box face shows)
      - {t: 0, value: [0, 1.5, 6.5]}
      - {t: 0.3333, value: [2.223, 1.5, 6.108]}
      - {t: 0.6667, value: [4.178, 1.5, 4.979]}
      - {t: 1, value: [5.629, 1.5, 3.25]}
    interp: catmull_rom
    constant_speed: true
  look_at: [0, 0, 0]
  up: [0, 1, 0]
  exposure: -0.5
nebula:
  dust:
    density: 1.0       # tau_sct per pc at relative density 1
    box: {origin: [-5, -5, -5], size: [10, 10, 10]}
    generator:
      resolution: 128
      seed: 7
      bubble_radius: 0.28
      falloff_length: 0.35
      cloud_direction: [0.4, 0.3, -1]
      # The turbulence is lognormal: ln(density) has standard deviation noise_amplitude
      # (docs/volumes.md), here a decade and a half of density between clumps and lanes.
      noise_amplitude: 1.1
      noise_frequency: 5
      noise_octaves: 5
      noise_persistence: 0.6
  optics: {albedo: 0.6, g: 0.6, rv: 3.1}
stars:
  - name: central
    position: [0, 0, 0]
    spectral_type: B0V
    luminosity: 3000
quality:
  preset: draft
output:
  directory: ../renders/default
  formats: [exr, png]
