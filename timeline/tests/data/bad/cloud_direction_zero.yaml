show: {name: bad, duration: 2}
nebula:
  dust:
    generator:
      cloud_direction: [0, 0, 0]
