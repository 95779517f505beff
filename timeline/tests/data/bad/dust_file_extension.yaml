show: {name: bad, duration: 2}
nebula:
  dust:
    file: dust.txt
