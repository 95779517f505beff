# A fly-around of a generated nebula (paper 000, Fig. 10 left: "a fly-around sequence of a nebula
# illuminated by five stars"; from the outside the nebula looks reddish, from wavelength-dependent
# extinction). The camera circles the nebula once at constant speed, 7.5 pc from its centre and a
# little above it, always looking at the centre. The fly-through of the same figure (one central
# star) is shows/fly_through.yaml.
version: 1
show: {name: fly_around, fps: 30, duration: 12}
dome: {size: 2048, fov: 180, tilt: 20}
camera:
  position:                    # a closed circle of radius 7.5 pc in the y = 1.5 plane
    keys:
      - {t: 0, value: [0, 1.5, 7.5]}
      - {t: 3, value: [7.5, 1.5, 0]}
      - {t: 6, value: [0, 1.5, -7.5]}
      - {t: 9, value: [-7.5, 1.5, 0]}
      - {t: 12, value: [0, 1.5, 7.5]}
    interp: catmull_rom
    constant_speed: true
  look_at: [0, -2.7, 0]        # below the centre: the nebula sits 18 degrees above the forward point
  up: [0, 1, 0]
nebula:
  dust:
    density: 0.9
    box: {origin: [-5, -5, -5], size: [10, 10, 10]}
    generator: {resolution: 160, seed: 23, bubble_radius: 0.4, noise_amplitude: 0.8}
  optics: {albedo: 0.6, g: 0.6, rv: 3.1}
stars:
  - {name: a, position: [0, 0, 0], spectral_type: B0V, luminosity: 5000}
  - {name: b, position: [1.2, 0.6, -0.4], spectral_type: B5V, luminosity: 600}
  - {name: c, position: [-1.0, -0.5, 0.8], spectral_type: B9V, luminosity: 200}
  - {name: d, position: [0.3, -1.1, -0.9], spectral_type: A0V, luminosity: 60}
  - {name: e, position: [-0.6, 1.0, -1.2], spectral_type: B5V, luminosity: 400}
sky:                 # the real sky behind the nebula (docs/sky.md)
  catalog: builtin   # the embedded catalog, dimmed and reddened by the dust in front
  ra: 56.58          # along world -Z, the camera's forward: where the Merope nebula (NGC 1435) is,
  dec: 23.95         # RA 3h46m20s, Dec +23d57m (J2000), in the Pleiades
  magnitude_limit: 6.5
  exposure: 4        # stops over the sky's reference (a V = 0 core at white on a 4K dome):
                     # at 2K about what the reference shows at 4K: +1.2 for the pixel, +3 by eye (docs/sky.md)
quality: {preset: preview}
output: {directory: ../renders/fly_around}
