# An EXR colour space the OCIO config does not have (issue 20: validate said ok, render failed).
show: {name: cs, duration: 0.1}
dome: {size: 16}
nebula: {dust: {generator: {resolution: 8}}}
output: {exr_colorspace: ACES2065}
