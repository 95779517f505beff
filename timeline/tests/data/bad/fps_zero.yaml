show: {name: bad, fps: 0, duration: 2}
