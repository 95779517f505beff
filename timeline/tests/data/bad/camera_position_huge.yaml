# 1.7e308 validated and rendered a black frame with exit 0 (lookAtOrientation overflowed).
show: {name: far, duration: 2}
camera:
  position: [1.7e308, 0, 0]
  look_at: [0, 0, -1.7e308]
