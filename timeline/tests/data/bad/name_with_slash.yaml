show: {name: a/b, duration: 2}
