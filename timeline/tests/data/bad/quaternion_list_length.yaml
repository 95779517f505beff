show: {name: bad, duration: 2}
camera:
  orientation: [1, 0, 0]
