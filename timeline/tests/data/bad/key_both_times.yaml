show: {name: bad, duration: 2}
camera:
  exposure:
    keys:
      - {t: 0, frame: 0, value: 1}
