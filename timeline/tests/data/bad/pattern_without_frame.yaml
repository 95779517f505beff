show: {name: bad, duration: 2}
output:
  pattern: "{show}.exr"
