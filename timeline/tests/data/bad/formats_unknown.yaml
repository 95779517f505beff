show: {name: bad, duration: 2}
output:
  formats: [exr, jpg]
