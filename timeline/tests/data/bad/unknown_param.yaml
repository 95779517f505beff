show: {name: bad, duration: 2}
nebula:
  optics:
    albdo: 0.5
