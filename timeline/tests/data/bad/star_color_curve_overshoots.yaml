# Every key is a valid colour, but the Catmull-Rom curve through them dips below 0 in red just
# after its second key (issue 20: validate checks the curve at every frame, as render meets it).
show: {name: k, fps: 100, duration: 3}
nebula:
  dust: {generator: {resolution: 8}}
stars:
  - name: s
    color:
      interp: catmull_rom
      keys: [{t: 0, value: [0, 1, 0]}, {t: 0.1, value: [0, 0.05, 0.2]}, {t: 3, value: [1, 0.05, 1]}]
