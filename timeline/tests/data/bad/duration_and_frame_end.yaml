show:
  name: bad
  duration: 2
  frame_end: 59
