# A four-star 'cocoon' nebula (paper 000, Fig. 8): a dense cloud behind the stars, the camera on a
# fixed orientation given as a quaternion that turns slowly, the exposure easing in.
version: 1
show: {name: cocoon, fps: 30, frame_start: 1, frame_end: 150}
dome: {size: 2048, fov: 180, tilt: 20}
camera:
  position: [0, -3.5, 9.5]     # below the nebula: it sits 20 degrees above the forward point
  orientation:                 # camera-local -> world, components w, x, y, z
    keys:
      - {t: 0, value: {w: 1, x: 0, y: 0, z: 0}}
      - {t: 5, value: {w: 0.9961947, x: 0, y: 0.0871557, z: 0}}   # 10 degrees about +Y
  exposure:
    keys:
      - {t: 0, value: -4, interp: ease_out}
      - {frame: 45, value: 0}
nebula:
  dust:
    density: 0.8
    box: {origin: [-6, -6, -6], size: [12, 12, 12]}
    generator:
      resolution: 160
      seed: 42
      center: [0, 0, 0.1]
      bubble_radius: 0.3
      cloud_direction: [0, 0, -1]
      cloud_distance: 0.35
      cloud_density: 4
  optics: {albedo: 0.65, g: 0.55, rv: 3.1}
  interstellar_extinction: 0.002
stars:
  - {name: a, position: [0.8, 0.4, 0.5], spectral_type: B0V, luminosity: 20000}
  - {name: b, position: [-1.1, -0.2, 0.3], spectral_type: B5V, luminosity: 800}
  - {name: c, position: [0.2, -1.0, -0.4], temperature: 9000, luminosity: 50}
  - {name: d, position: [-0.3, 1.2, 0.9], color: [1.0, 0.85, 0.7], luminosity: 5}
sky:                 # the real sky behind the nebula (docs/sky.md)
  catalog: builtin   # the embedded catalog, dimmed and reddened by the dust in front
  ra: 328.37         # along world -Z, the camera's forward: where the Cocoon nebula (IC 5146) in Cygnus is,
  dec: 47.27         # RA 21h53m29s, Dec +47d16m (J2000)
  magnitude_limit: 6.5
  exposure: 4        # stops over the sky's reference (a V = 0 core at white on a 4K dome):
                     # at 2K about what the reference shows at 4K: +1.2 for the pixel, +3 by eye (docs/sky.md)
quality: {preset: final}
output:
  directory: ../renders/cocoon
  pattern: "{show}/{show}.{frame:04d}.{ext}"
  formats: [exr]
  exr_pixel_type: float
