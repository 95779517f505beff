show: {name: bad, duration: 2}
camera: [0, 0, 10]
