# The still of the `cavity` recipe in docs/volumes.md: the camera has flown in through the
# cavity's open mouth (toward +z) and looks at the star inside, the walls all around it.
#   dustdome still docs/recipes/cavity.yaml --frame 0 --view dome --out cavity.exr --png cavity.png --size 512
version: 1
show: {name: recipe_cavity, duration: 1}
dome: {size: 512, tilt: 90}
camera: {position: [0.3, 0.4, 3.8], look_at: [0, 0, 0.5]}
nebula:
  dust:
    density: 0.6
    box: {origin: [-5, -5, -5], size: [10, 10, 10]}
    generator: {recipe: cavity, seed: 2}
  optics: {albedo: 0.6, g: 0.6, rv: 3.1}
stars:
  - {name: central, position: [0, 0, 0.5], spectral_type: B0V, luminosity: 5000}
quality: {preset: preview}
