show: {name: bad, duration: 2}
camera:
  position:
    keys:
      - {t: 0, value: [0, 0, 10]}
      - {t: 1, value: [5, 0, 8]}
      - {t: 2.5, value: [8, 0, 5]}
      - {t: 2.0, value: [10, 0, 0]}
