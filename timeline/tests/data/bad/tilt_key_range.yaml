show: {name: bad, duration: 2}
dome:
  tilt:
    keys:
      - {t: 0, value: 30}
      - {t: 1, value: 120}
