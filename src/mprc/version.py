"""The package's version, below every layer (the exported C records it)."""

__version__ = "0.1.0"
