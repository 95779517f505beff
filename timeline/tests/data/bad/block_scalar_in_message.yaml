# A block scalar put raw newlines into the message: one file:line:col per line always.
show:
  name: block
  duration: 2
  fps: |
    24
    25
