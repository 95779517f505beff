show: {name: bad, duration: 2
dome:
  size: 1024
