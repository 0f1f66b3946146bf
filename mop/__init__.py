"""MOP: Catmull's 1972 movie system — the MOP language, the MOTION runtime
(`mop.runtime`) and the `mopc` command line."""

__version__ = "0.1.0"
