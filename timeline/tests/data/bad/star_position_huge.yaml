show: {name: far, duration: 2}
stars:
  - name: a
    position: {keys: [{t: 0, value: [0, 0, 0]}, {t: 1, value: [0, -2e9, 0]}]}
