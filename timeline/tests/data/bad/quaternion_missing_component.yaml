show: {name: bad, duration: 2}
camera:
  orientation: {w: 1, x: 0, y: 0}
