# R_V 7: the extinction laws hold for [2, 6] and render refuses the rest (issue 20: the schema
# allowed 20, so validate said ok and the render died after 301 frames).
show: {name: rv, duration: 1}
nebula:
  dust: {generator: {resolution: 8}}
  optics:
    rv:
      keys: [{t: 0, value: 3.1}, {t: 1, value: 7}]
