# validate did not check that the background exists; the render failed at its first frame.
show: {name: sky, duration: 2}
background: {file: no_such_sky.exr}
