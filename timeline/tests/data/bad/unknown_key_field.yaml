show: {name: bad, duration: 2}
nebula:
  optics:
    albedo:
      keys:
        - {t: 0, valu: 0.5}
