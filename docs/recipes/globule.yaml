# The still of the `globule` recipe in docs/volumes.md: a dark globule between the camera and a
# bright star (as NGC 1999's dark cloud in front of V380 Orionis).
#   dustdome still docs/recipes/globule.yaml --frame 0 --view dome --out globule.exr --png globule.png --size 512
version: 1
show: {name: recipe_globule, duration: 1}
dome: {size: 512, tilt: 90}
camera: {position: [0.3, 0.3, 4.0], look_at: [0, 0, 0]}
nebula:
  dust:
    density: 0.6
    box: {origin: [-5, -5, -5], size: [10, 10, 10]}
    generator: {recipe: globule, seed: 5}
  optics: {albedo: 0.6, g: 0.6, rv: 3.1}
stars:
  - {name: v380, position: [0, 0, 0], spectral_type: B9V, luminosity: 3000}
quality: {preset: preview}
