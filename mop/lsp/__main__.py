"""`python -m mop.lsp` runs the language server on standard input and output."""

from .server import main

main()
