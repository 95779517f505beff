show: {name: bad, duration: 2}
camera:
  position: [0, 0, 10]
  up: [0, 0, 1]
