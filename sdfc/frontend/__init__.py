"""Stage build: the Python API and scene files (static and animated) to nodes and settings."""
