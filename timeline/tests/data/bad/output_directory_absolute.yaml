show: {name: abs, duration: 2}
output:
  directory: /usr/lib
