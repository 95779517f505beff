show: {name: bad, duration: 2}
dome:
  size: 2048
  fov: 180
  size: 4096
