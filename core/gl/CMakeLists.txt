# dustdome_gl: headless OpenGL context and shaders (being written)
