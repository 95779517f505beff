show: {name: bad, duration: 2}
stars:
  - {name: Electra, spectral_type: B5}
