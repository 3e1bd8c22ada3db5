"""The package version, in a module of its own so that a layer below the package root can
read it without importing the root (which imports every layer)."""

__version__ = "0.2.0"
