"""`python -m mop` runs the `mopc` command line."""
import sys

from .cli import main

sys.exit(main())
