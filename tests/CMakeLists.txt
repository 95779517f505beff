# Integration tests across libraries and the dustdome command.
