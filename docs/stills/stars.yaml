# Stars of six spectral types and luminosity classes, 10 pc from the camera, luminosities from
# 300 to 100000 L_sun, in front of the camera (docs/rendering.md "Stars"): the point-spread
# function's core saturates for the bright ones while their glare keeps the star's colour. The
# renderer needs dust: a thin box far below the stars, too faint to show. Rendered for the docs with
#   dustdome still docs/stills/stars.yaml --view dome --out stars.exr --png docs/stills/stars.png --size 512
version: 1
show: {name: stars, fps: 24, duration: 0.05}
dome: {size: 1024, fov: 180, tilt: 0}
camera:
  position: [0, 0, 0]
  look_at: [0, 0, -1]
  up: [0, 1, 0]
  exposure: -6
nebula:
  dust:
    density: 0.05
    box: {origin: [-8, -6, -20], size: [16, 6, 8]}
    generator: {resolution: 32, seed: 3}
  optics: {albedo: 0.6, g: 0.6, rv: 3.1}
stars:
  - {name: O5V, position: [-7.094, 5.736, -4.096], spectral_type: O5V, luminosity: 100000}
  - {name: B1V, position: [-2.868, 8.192, -4.967], spectral_type: B1V, luminosity: 30000}
  - {name: A0V, position: [0.0, 9.659, -2.588], spectral_type: A0V, luminosity: 3000}
  - {name: G2V, position: [2.868, 8.192, -4.967], spectral_type: G2V, luminosity: 300}
  - {name: K3III, position: [7.094, 5.736, -4.096], spectral_type: K3III, luminosity: 3000}
  - {name: M2Iab, position: [0.0, 5.736, -8.192], spectral_type: M2Iab, luminosity: 30000}
quality:
  preset: draft
