show: {name: bad, duration: 2}
stars:
  - {name: Alcyone, luminosity: 2400}
  - {name: Alcyone, luminosity: 630}
