# The parameter study of paper 000, Fig. 12 (a)-(e), one variant per frame (1 fps, step keys), the
# same nebula from the same viewpoint:
#   frame 0 (a) the reference: a = 0.6, g = 0.6, R_V = 5, an O star
#   frame 1 (b) R_V = 3.1 (galactic dust: more vivid colours)
#   frame 2 (c) a Sun-like G2V star (the whole nebula redder)
#   frame 3 (d) albedo a = 0.8 (brighter)
#   frame 4 (e) g = 0.8 (bright regions brighter, more contrast)
# shows/keyframed_optics.yaml is a smoothly keyframed variation on the same theme.
version: 1
show: {name: fig12_parameters, fps: 1, duration: 5}
dome: {size: 1024, fov: 180, tilt: 20}
camera:
  position: [0, 0.4, 5.5]
  look_at: [0, -2, 0]          # 20 degrees below the nebula: it sits above the tilted dome's front
nebula:
  dust:
    density: 0.8
    box: {origin: [-5, -5, -5], size: [10, 10, 10]}
    generator: {resolution: 128, seed: 5}
  optics:
    albedo:
      interp: step
      keys: [{t: 0, value: 0.6}, {t: 3, value: 0.8}, {t: 4, value: 0.6}]
    g:
      interp: step
      keys: [{t: 0, value: 0.6}, {t: 4, value: 0.8}]
    rv:
      interp: step
      keys: [{t: 0, value: 5.0}, {t: 1, value: 3.1}, {t: 2, value: 5.0}]
stars:
  - name: star
    position: [0, 0, 0]
    temperature:
      interp: step
      keys: [{t: 0, value: O7V}, {t: 2, value: G2V}, {t: 3, value: O7V}]
    luminosity: 2000
sky:                 # the real sky behind the nebula (docs/sky.md)
  catalog: builtin   # the embedded catalog, dimmed and reddened by the dust in front
  ra: 75.5           # along world -Z, the camera's forward: where the Witch Head nebula (IC 2118) by Rigel is,
  dec: -7.9          # RA 5h02m00s, Dec -7d54m (J2000)
  magnitude_limit: 6.5
  exposure: 6        # stops over the sky's reference (a V = 0 core at white on a 4K dome):
                     # at 1K about what the reference shows at 4K: +2.9 for the pixel, +3 by eye (docs/sky.md)
quality: {preset: preview}
output:
  directory: ../renders/fig12_parameters
  formats: [exr, png]
