show: {name: bad, duration: 2}
stars:
  - {name: Mira, spectral_type: M7III}
