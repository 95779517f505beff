show: {name: bad, duration: 2}
camera:
  exposure:
    keys:
      - {t: 0, value: 0, interp: bezeir}
      - {t: 1, value: 1}
