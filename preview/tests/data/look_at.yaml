version: 1
show: {name: aim, fps: 10, frame_end: 19}
camera:
  position: [0, 0, 9]
  look_at: [0, 0, 0]   # the nebula's centre
  up: [0, 1, 0]
nebula:
  dust:
    box: {origin: [-4, -4, -4], size: [8, 8, 8]}
    generator: {resolution: 16}
