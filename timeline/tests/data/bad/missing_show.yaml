dome: {size: 2048}
