version: 1
show: {name: flow, fps: 10, frame_end: 19}
camera:
  position: {keys: [{t: 0, value: [0, 0, 9]}, {frame: 5, value: [1, 0, 9]}]}
  orientation: {w: 1, x: 0, y: 0, z: 0}   # looking along -Z
nebula:
  dust:
    box: {origin: [-4, -4, -4], size: [8, 8, 8]}
    generator: {resolution: 16}
