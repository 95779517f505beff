# A fly-through of a generated nebula (after paper 000, Fig. 10 right): the camera crosses the
# bubble that a B3V star's wind has blown in a turbulent cloud (the `bubble` recipe with dense,
# ridged walls, docs/volumes.md), passing the star, with a G8 giant and a B8V lighting the walls
# warm and blue. It moves at constant speed with an eased start and stop and looks ahead at a
# point that itself moves along the path. The exposure is metered (camera.metering: auto) with
# 0.3 stops of compensation; docs/look.md measures the frames.
version: 1
show: {name: fly_through, fps: 60, duration: 12}
dome: {size: 2048, tilt: 0}
camera:
  position:
    keys:
      - {t: 0, value: [-1.0, 0.5, 2.0]}
      - {t: 4, value: [-0.7, 0.5, 0.8]}
      - {t: 8, value: [0.6, -0.3, -0.8]}
      - {t: 12, value: [1.0, 0, -2.0]}
    interp: catmull_rom
    constant_speed: true
    progress:                  # fraction of the path travelled: ease in and out
      keys: [{t: 0, value: 0}, {t: 12, value: 1, interp: linear}]
      interp: ease_in_out
  look_at:
    keys:
      - {t: 0, value: [0, 0, 0]}
      - {t: 6, value: [1, 0, -4]}
      - {t: 12, value: [2, 0, -12]}
    interp: linear
  up: [0, 1, 0]
  exposure: 0.3                # stops over the metered exposure
nebula:
  dust:
    density: 20                # tau_sct per pc at the shell's peak
    box: {origin: [-4.5, -4.5, -4.5], size: [9, 9, 9]}
    generator: {resolution: 192, seed: 11, bubble_radius: 0.5, bubble_density: 0.001,
                shell_thickness: 0.12, falloff_length: 0.3, cloud_distance: 0.65,
                noise_amplitude: 2.2, noise_ridge: 0.9, noise_warp: 1.0}
  optics: {albedo: 0.6, g: 0.6, rv: 3.1}
stars:
  - {name: central, position: [0, 0, 0], spectral_type: B3V, luminosity: 3000}
  - {name: companion, position: [1.4, 0.9, 0.6], spectral_type: G8III, luminosity: 1200}
  - {name: third, position: [-1.3, -0.6, -0.9], spectral_type: B8V, luminosity: 800}
sky:                 # the real sky behind the nebula (docs/sky.md)
  catalog: builtin   # the embedded catalog, dimmed and reddened by the dust in front
  ra: 315.4          # along world -Z, the camera's forward: where the Iris nebula (NGC 7023) in Cepheus is,
  dec: 68.17         # RA 21h01m37s, Dec +68d10m (J2000)
  magnitude_limit: 6.5
  exposure: 6        # stops over the sky's reference (a V = 0 core at white on a 4K dome):
                     # at 2K: the outside shows' +4, and 2 more so that stars show through the walls' gaps
quality:
  preset: preview
  # Paper 000's hierarchy (docs/rendering.md "Multiple scattering"): with the object-space source
  # the light scattered many times fills the walls' dark lanes, and the nebula's brightness spread
  # fell from 1.52 to 1.32 decades, under docs/look.md's 1.5 (1.50 with denser, rougher walls).
  # With the channels on shared photon paths (session 5) still 1.32; density 30 and
  # noise_amplitude 2.6: 1.41 (`dustdome look --samples 8 --size 512`).
  multiple_scattering: hierarchy
output: {directory: ../renders/fly_through}
