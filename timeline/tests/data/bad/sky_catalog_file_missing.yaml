show: {name: t, duration: 1}
sky:
  catalog: file
  file: no_such.ddstars
