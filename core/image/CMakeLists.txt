# dustdome_image: EXR I/O (being written)
