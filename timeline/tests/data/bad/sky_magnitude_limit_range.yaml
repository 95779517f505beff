show: {name: t, duration: 1}
sky: {catalog: builtin, magnitude_limit: 25}
