show: {name: bad, duration: 2}
nebula:
  dust:
    generator: {noise_octaves: 0}
