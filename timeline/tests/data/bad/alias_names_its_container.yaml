show: {name: loop, duration: 2}
stars: &s
  - {name: a}
  - *s
