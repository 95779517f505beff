# A display the OCIO config does not have.
show: {name: display, duration: 0.1}
dome: {size: 16}
nebula: {dust: {generator: {resolution: 8}}}
output:
  ocio_display: sRGB Display
