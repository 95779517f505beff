# A fly-through of a generated nebula (paper 000, Fig. 10): the camera enters the dust box,
# passes the star and leaves on the far side, at constant speed with an eased start and stop; it
# looks ahead at a point that itself moves along the path.
version: 1
show: {name: fly_through, fps: 60, duration: 12}
dome: {size: 2048, tilt: 0}
camera:
  position:
    keys:
      - {t: 0, value: [-2, 0.5, 14]}
      - {t: 4, value: [-1.5, 0.8, 3]}
      - {t: 8, value: [1.5, -0.3, -3]}
      - {t: 12, value: [2, 0, -14]}
    interp: catmull_rom
    constant_speed: true
    progress:                  # fraction of the path travelled: ease in and out
      keys: [{t: 0, value: 0}, {t: 12, value: 1, interp: linear}]
      interp: ease_in_out
  look_at:
    keys:
      - {t: 0, value: [0, 0, 0]}
      - {t: 6, value: [1, 0, -6]}
      - {t: 12, value: [2, 0, -20]}
    interp: linear
  up: [0, 1, 0]
nebula:
  dust:
    density: 0.3
    box: {origin: [-5, -5, -5], size: [10, 10, 10]}
    generator: {resolution: 192, seed: 11, noise_amplitude: 0.8}
  optics: {albedo: 0.6, g: 0.6, rv: 3.1}
stars:
  - {name: central, position: [0, 0, 0], spectral_type: B9V, luminosity: 300}
quality: {preset: preview}
output: {directory: ../renders/fly_through}
