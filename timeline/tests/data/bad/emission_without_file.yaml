show: {name: bad, duration: 2}
nebula:
  emission:
    strength: 2
