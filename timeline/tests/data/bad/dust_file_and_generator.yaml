show: {name: bad, duration: 2}
nebula:
  dust:
    generator: {seed: 3}
    file: dust.vdb
