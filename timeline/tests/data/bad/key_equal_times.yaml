show: {name: bad, duration: 2}
dome:
  tilt:
    keys:
      - {frame: 60, value: 10}
      - {t: 2.0, value: 20}
