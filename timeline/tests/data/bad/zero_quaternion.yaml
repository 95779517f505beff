show: {name: bad, duration: 2}
camera:
  orientation: {w: 0, x: 0, y: 0, z: 0}
