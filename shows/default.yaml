# The default show (README, `dustdome demo`): a fly-in through a reflection nebula. The camera
# starts inside a bubble that a hot star's wind has blown in a turbulent cloud (paper 000
# section 4.3; the `bubble` recipe with dense, strongly structured walls, docs/volumes.md) and
# flies past the B1V star at its centre, within half a parsec of it, with an M1 supergiant also
# lighting the walls (as Antares lights the yellow nebula beside rho Ophiuchi's blue one). The
# walls fill the dome with filaments, sheets and dark lanes: blue where the B star lights thin
# dust, warm where the supergiant does, the forward-scattering glow ahead of each star. The exposure is metered (camera.metering: auto, the default) with 0.3 stops of
# compensation. docs/look.md measures it: over 40% of the dome lit above 5% of white. The real sky
# is behind it, placed where M78 is in Orion; its stars show through gaps in the walls (docs/sky.md).
# 20 frames of a 1024^2 domemaster at 24 fps, draft quality (docs/performance.md, "Sequence").
version: 1
show:
  name: default
  fps: 24
  frame_end: 19        # frames 0 to 19: 0.83 s (the demo's time budget, docs/performance.md)
dome:
  size: 1024
  fov: 180
  tilt: 30             # the camera's forward direction 30 degrees above the front horizon
camera:
  position:
    keys:
      - {t: 0, value: [0.5, 0.4, 1.7]}
      - {frame: 10, value: [0.35, 0.2, 0.7]}
      - {frame: 19, value: [0.45, 0.0, -0.3]}
    interp: catmull_rom
    constant_speed: true
  look_at: [-0.3, -0.2, -2.5]
  up: [0, 1, 0]
  exposure: 0.3        # stops over the metered exposure
nebula:
  dust:
    density: 20        # tau_sct per pc at relative density 1 (the shell's peak)
    box: {origin: [-4, -4, -4], size: [8, 8, 8]}
    generator:
      recipe: bubble
      resolution: 128
      seed: 3
      bubble_radius: 0.5       # 2 pc: fractions of the box's half-extent
      bubble_density: 0.001    # swept nearly clean
      shell_thickness: 0.12
      falloff_length: 0.3
      cloud_distance: 0.6
      noise_amplitude: 2.2     # SD of ln density: contrasts over decades
      noise_ridge: 0.9         # ridged: sheets and filaments
      noise_warp: 1.0
  optics: {albedo: 0.6, g: 0.6, rv: 3.1}
stars:
  - {name: central, position: [0, 0, 0], spectral_type: B1V, luminosity: 5000}
  - {name: supergiant, position: [-1.2, 0.6, -0.8], spectral_type: M1Iab, luminosity: 6000}
sky:                 # the real sky behind the nebula (docs/sky.md)
  catalog: builtin   # the embedded catalog, dimmed and reddened by the dust in front
  ra: 86.695         # along world -Z, the camera's forward: where M78 (NGC 2068) in Orion is,
  dec: 0.014         # RA 5h46m47s, Dec +0d00m50s (J2000)
  magnitude_limit: 6.5
  exposure: 8        # stops over the sky's reference (a V = 0 core at white on a 4K dome):
                     # at 1K: the outside shows' +6, and 2 more so that stars show through the walls' gaps
quality:
  preset: draft
  # Single scattering with the table's in-voxel multiple scattering, as the draft preset was
  # before the object-space source (docs/rendering.md "Multiple scattering"): the camera flies
  # through the B1V star's exact zone, where that source still costs the march. On a quiet
  # machine the 20 frames took 38.9 s (61 CPU s) as they are and 54.2 s (87 CPU s) with
  # `object`, against the demo's 60 s (docs/performance.md "The demo, seventh session").
  multiple_scattering: hierarchy
output:
  directory: ../renders/default
  formats: [exr, png]
