show:
  name: bad
  fps: 30
