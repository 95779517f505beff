show: {name: bad, duration: 2}
camera:
  exposure:
    keys:
      - {t: 0}
