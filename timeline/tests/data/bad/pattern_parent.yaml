show: {name: up, duration: 2}
output:
  pattern: "frames/../../{show}.{frame}.{ext}"
