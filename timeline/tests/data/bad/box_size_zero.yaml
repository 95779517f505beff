show: {name: bad, duration: 2}
nebula:
  dust:
    box:
      origin: [-5, -5, -5]
      size: [10, 0, 10]
