# albedo outside [0, 1]
show: {name: bad, duration: 2}
nebula:
  optics:
    g: 0.5
    albedo: 1.5
