"""The package version, importable from anywhere inside the package."""
__version__ = "0.14.0"
