show: {name: bad, duration: 2}
camera:
  exposure:
    keys: [{t: 0, value: 0}, {t: 2, value: 1}]
    constant_speed: true
