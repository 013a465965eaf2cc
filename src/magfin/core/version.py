"""magfin's version: the one place it is written (``magfin.__version__`` and the package
metadata read it from here)."""

__version__ = "0.8.2"
