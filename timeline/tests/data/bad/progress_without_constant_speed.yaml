show: {name: bad, duration: 2}
camera:
  position:
    keys: [{t: 0, value: [0, 0, 10]}, {t: 2, value: [10, 0, 0]}]
    progress: {keys: [{t: 0, value: 0}, {t: 2, value: 1}]}
