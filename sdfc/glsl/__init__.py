"""Stage render: a program as GLSL source for each target, the exports, validation."""
