# The still of the `filaments` recipe in docs/volumes.md: a filamentary cloud lit by a star just
# behind it (forward scattering, as Merope lights the dust drifting past it), seen from the box's edge.
#   dustdome still docs/recipes/filaments.yaml --frame 0 --view dome --out filaments.exr --png filaments.png --size 512
version: 1
show: {name: recipe_filaments, duration: 1}
dome: {size: 512, tilt: 90}
camera: {position: [0.2, 0.3, 4.6], look_at: [0.8, 0.5, -1.0]}
nebula:
  dust:
    density: 0.3
    box: {origin: [-5, -5, -5], size: [10, 10, 10]}
    generator: {recipe: filaments, seed: 3}
  optics: {albedo: 0.6, g: 0.6, rv: 3.1}
stars:
  - {name: merope, position: [0.8, 0.5, -1.0], spectral_type: B5V, luminosity: 2000}
quality: {preset: preview}
