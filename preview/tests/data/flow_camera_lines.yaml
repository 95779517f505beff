version: 1
show: {name: flowlines, fps: 10, frame_end: 19}
# The camera as one flow mapping over several lines, with comments.
camera: {
  position: {keys: [{t: 0, value: [0, 0, 9]}, {t: 1, value: [1, 0, 9]}]},   # a flow key list
  look_at: [0, 0, 0],   # the nebula's centre
  exposure: 1
}   # the end of the camera
nebula:
  dust:
    box: {origin: [-4, -4, -4], size: [8, 8, 8]}
    generator: {resolution: 16}
