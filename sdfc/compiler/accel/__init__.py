"""Acceleration grids of large unions and blends.  The stage's part is
``build`` (the grids, the table the shaders read); the GLSL of a group is
``sdfc.glsl.accel_glsl`` and its numpy twin ``sdfc.cpu.accel_numpy``."""
