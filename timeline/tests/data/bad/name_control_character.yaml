show: {name: "two\nlines", duration: 2}
