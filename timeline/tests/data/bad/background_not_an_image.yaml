show: {name: sky, duration: 2}
background: {file: sky.jpg}
