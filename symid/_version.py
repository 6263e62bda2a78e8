"""The version of symid (a leaf module: anything may import it)."""

__version__ = "0.1.0"
