"""The package version, in a module of its own so that every layer can record it in its results
without importing the package's top level (which imports every layer). The one place it is
written: ``pyproject.toml`` reads it from here (``[tool.setuptools.dynamic]``), so a command
does not pay a package-metadata lookup (30-45 ms) at start."""

__version__ = "0.1.0"
