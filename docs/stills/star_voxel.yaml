# The camera inside a bubble, 0.2 pc from its star (the accuracy report's inside views, docs/accuracy.md
# "The camera inside"): 32³ voxels over 2 pc, so the star's voxel sphere (R = 0.62 voxel = 0.039 pc)
# spans 11° of the dome around the star. Stills of docs/rendering.md "The star's own voxel":
#   dustdome still docs/stills/star_voxel.yaml --view dome --size 512 --quality final --out s.exr --png s.png
version: 1
show: {name: star_voxel, duration: 1}
dome: {size: 512, tilt: 90}
camera: {position: [0.05, 0.08, 0.2], look_at: [0.05, 0.08, -1], metering: off, exposure: -5.4}
nebula:
  dust:
    density: 2
    box: {origin: [-1, -1, -1], size: [2, 2, 2]}
    generator: {recipe: bubble, seed: 3, resolution: 32, bubble_radius: 0.35, bubble_density: 0.2,
                noise_amplitude: 0}
  optics: {albedo: 0.6, g: 0.6, rv: 3.1}
stars:
  - {name: central, position: [0, 0, 0], spectral_type: B5V, luminosity: 100}
quality: {preset: final, multiple_scattering: object}
