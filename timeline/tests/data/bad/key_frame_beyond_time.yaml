# Found by the fuzzer: at fps 0.001 a key at frame 1e306 is 1e309 s, infinite; it aborted in the
# curve code.
show: {name: far, fps: 0.001, duration: 1}
dome:
  tilt: {keys: [{t: 0, value: 10}, {frame: 1e306, value: 20}]}
