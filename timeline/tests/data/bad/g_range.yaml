show: {name: bad, duration: 2}
nebula:
  optics: {g: 1.0}
