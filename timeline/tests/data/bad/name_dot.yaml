show: {name: ".", duration: 2}
output:
  pattern: "{show}{show}/x{frame}.{ext}"
