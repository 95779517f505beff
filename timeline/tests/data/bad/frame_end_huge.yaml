# render listed every frame of this show (selectFrames) and its frames did not fit the stamp.
show: {name: long, frame_end: 1000000000000000}
