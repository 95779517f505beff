show: {name: bad, duration: 2}
quality: {preset: final, multiple_scattering: hierarchical}
