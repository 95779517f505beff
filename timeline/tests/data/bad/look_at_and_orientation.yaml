show: {name: bad, duration: 2}
camera:
  look_at: [0, 0, 0]
  orientation: {w: 1, x: 0, y: 0, z: 0}
