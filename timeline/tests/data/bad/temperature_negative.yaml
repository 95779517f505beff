show: {name: bad, duration: 2}
stars:
  - {name: Taygeta, temperature: -100}
