version: 2
show: {name: bad, duration: 2}
