show: {name: bad, duration: 2}
stars:
  name: Merope
