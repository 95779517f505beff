show: {name: gap, duration: 2}
output:
  pattern: "{show}//{frame}.{ext}"
