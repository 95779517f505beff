show: {name: bad, duration: 2}
nebula:
  optics:
    rv: 0
