show: {name: bad, duration: 2}
stars:
  - name: Sol
    temperature:
      keys: [{t: 0, value: G2V}, {t: 1, value: G2X}]
