show: {name: big, duration: 2}
nebula:
  optics: {rv: 1e999}
