# The schema allowed 65536; render refuses more than 16384.
show: {name: big, duration: 2}
dome: {size: 65536}
