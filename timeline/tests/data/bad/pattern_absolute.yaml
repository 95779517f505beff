show: {name: lib, duration: 2}
output:
  # Run as root, this replaced a file outside the output folder.
  pattern: "/usr/lib/x86_64-linux-gnu/libz.so.{frame:01d}"
