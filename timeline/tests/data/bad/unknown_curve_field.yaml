show: {name: bad, duration: 2}
nebula:
  optics:
    albedo:
      interpolation: linear
      keys: [{t: 0, value: 0.5}, {t: 1, value: 0.7}]
