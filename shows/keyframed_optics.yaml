# The parameter study of paper 000, Fig. 12 (a)-(e) as one show: with the camera still, the star
# type, R_V, albedo and g change one after another (step keys: each variant holds for a second),
# and then the density scale ramps smoothly.
version: 1
show: {name: keyframed_optics, fps: 30, duration: 7}
dome: {size: 1024}
camera:
  position: [0, 0, 7]
  look_at: [0, -2.5, 0]        # below the nebula: it sits 20 degrees above the dome's forward point
nebula:
  dust:
    density: 0.5
    density_scale:
      keys:
        - {t: 5, value: 1}
        - {t: 6, value: 2.5}
        - {t: 7, value: 0.5}
    generator: {resolution: 128, seed: 3}
  optics:
    albedo:
      interp: step
      keys: [{t: 0, value: 0.6}, {t: 3, value: 0.3}, {t: 4, value: 0.6}]
    g:
      interp: step
      keys: [{t: 0, value: 0.6}, {t: 4, value: 0.2}, {t: 5, value: 0.6}]
    rv:
      interp: step
      keys: [{t: 0, value: 3.1}, {t: 2, value: 5.0}, {t: 3, value: 3.1}]
stars:
  - name: star
    temperature:
      interp: step
      keys: [{t: 0, value: B5V}, {t: 1, value: G2V}, {t: 2, value: B5V}]
    luminosity: 800
sky:                 # the real sky behind the nebula (docs/sky.md)
  catalog: builtin   # the embedded catalog, dimmed and reddened by the dust in front
  ra: 52.3           # along world -Z, the camera's forward: where NGC 1333 in Perseus is,
  dec: 31.42         # RA 3h29m11s, Dec +31d25m (J2000)
  magnitude_limit: 6.5
  exposure: 6        # stops over the sky's reference (a V = 0 core at white on a 4K dome):
                     # at 1K about what the reference shows at 4K: +2.9 for the pixel, +3 by eye (docs/sky.md)
quality: {preset: draft}
output: {directory: ../renders/keyframed_optics, formats: [png], png_bits: 16}
