version: 1
show: {name: flowcam, fps: 10, frame_end: 19}
camera: {position: [0, 0, 9]}
nebula:
  dust:
    box: {origin: [-4, -4, -4], size: [8, 8, 8]}
    generator: {resolution: 16}
