"""Stage run: the only package that imports moderngl."""
