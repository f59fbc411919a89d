"""The package version, importable from anywhere inside the package."""
__version__ = "0.15.0"
