show: {name: long, fps: 60, duration: 1e9}
