# With the pattern below, ".." climbed out of the output folder.
show: {name: "..", duration: 2}
output:
  pattern: "{show}/{show}/x{frame}.{ext}"
