show: {name: t, duration: 1}
sky: {catalog: tycho}
