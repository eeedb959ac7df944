"""The package's version, here so that no layer imports the facade for it."""

__version__ = "0.1.0"
