show: {name: bad, duration: 2}
nebula:
  dust:
    generator: {noise_amplitude: 0.5, recipe: filament}
