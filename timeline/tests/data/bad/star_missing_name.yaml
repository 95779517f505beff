show: {name: bad, duration: 2}
stars:
  - position: [0, 0, 0]
    luminosity: 100
