show: {name: t, duration: 1}
sky:
  catalog: builtin
  file: stars.ddstars
