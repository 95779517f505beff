show: {name: bad, duration: 2}
camera:
  position: [1, 2]
