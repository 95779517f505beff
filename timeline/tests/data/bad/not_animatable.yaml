show: {name: bad, duration: 2}
dome:
  size:
    keys: [{t: 0, value: 1024}, {t: 1, value: 2048}]
