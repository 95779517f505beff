show: {name: bad, frame_start: 100, frame_end: 10}
