show: {name: bad, duration: 2}
camra:
  position: [0, 0, 5]
