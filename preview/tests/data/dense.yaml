# A dense nebula for the preview's final-quality test: thick enough that the automatic multires
# rule (render/auto_quality.h) keeps levels at final, with the camera inside, about 2 pc from the
# star: within one edge of a level-3 voxel (2.7 pc), so the rule keeps 2 of final's 3 levels.
version: 1
show:
  name: dense
  fps: 10
  frame_end: 9
dome:
  size: 64
  tilt: 30
camera:
  position:
    interp: linear
    keys:
      - {t: 0, value: [0, 0, 2]}
      - {t: 0.9, value: [0.3, 0.2, 1.8]}
  exposure: 1
nebula:
  dust:
    density: 1
    box: {origin: [-4, -4, -4], size: [8, 8, 8]}
    generator: {resolution: 24, seed: 3}
  optics: {albedo: 0.6, g: 0.6, rv: 3.1}
stars:
  - name: central
    position: [0, 0, 0]
    spectral_type: B5V
    luminosity: 400
quality:
  preset: final
  # These tests check the paper's image-space hierarchy (its levels must agree between the preview,
  # the views and the batch frame); the default object-space multiple scattering has no levels.
  multiple_scattering: hierarchy
