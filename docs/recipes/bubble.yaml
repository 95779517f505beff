# The still of the `bubble` recipe in docs/volumes.md: paper 000 section 4.3's bubble blown by a
# B0V star, seen from just outside its shell, looking at the star (at the zenith: tilt 90).
#   dustdome still docs/recipes/bubble.yaml --frame 0 --view dome --out bubble.exr --png bubble.png --size 512
version: 1
show: {name: recipe_bubble, duration: 1}
dome: {size: 512, tilt: 90}
camera: {position: [0.5, 0.8, 3.8], look_at: [0, 0, 0]}
nebula:
  dust:
    density: 0.6
    box: {origin: [-5, -5, -5], size: [10, 10, 10]}
    generator: {recipe: bubble, seed: 7}
  optics: {albedo: 0.6, g: 0.6, rv: 3.1}
stars:
  - {name: central, position: [0, 0, 0], spectral_type: B0V, luminosity: 3000}
quality: {preset: preview}
