show: {name: bad, duration: 2}
stars:
  - name: Maia
    temperature: 12000
    color: [1, 0.9, 0.8]
