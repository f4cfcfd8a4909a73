"""The tracer's shading constants, declared once: ``sdfc.glsl.codegen``
writes them into every tracer as ``const`` lines (``GLSL_CONSTANTS``) and the
numpy reference, the supersampling average and the curvature outputs read
them from here, so that the GPU and the reference cannot drift apart."""

from __future__ import annotations

# Soft shadows: the penumbra's sharpness K (shade = min K f / t), where a
# shadow ray's first sample is, and its shortest and longest steps.
SHADOW_K = 8.0
SHADOW_START = 0.02
SHADOW_MIN_STEP = 0.01
SHADOW_REACH = 0.5

# Blinn-Phong highlight: weight * max(n . h, 0) ^ exponent.
SPECULAR = 0.3
SPECULAR_EXPONENT = 32.0

# Ambient occlusion: sample k of n at AO_START + AO_SPAN k / (n - 1) along the
# normal, weighted AO_DECAY^k; ao = clamp(1 - AO_STRENGTH * occlusion).
AO_START = 0.01
AO_SPAN = 0.12
AO_DECAY = 0.75
AO_STRENGTH = 3.0

# The tracer's output encoding: colour^(1 / GAMMA).
GAMMA = 2.2

# Over-relaxation of the enhanced tracer: the step factor 2 / (1 + c) (the
# largest that keeps the next unbounding sphere overlapping this one when f
# falls at the rate c), rounded down to a multiple of RELAX_GRAIN so that
# rounding differences between devices rarely change it.  Both are powers of
# two, so RELAX_LIMIT / RELAX_GRAIN and the products are exact in float32.
RELAX_LIMIT = 2.0
RELAX_GRAIN = 0.0625

# The ramp of curvature shading: flat (H = 0) to convex (red) or concave (blue).
CURVATURE_FLAT = (0.9, 0.9, 0.86)
CURVATURE_CONVEX = (0.86, 0.16, 0.1)
CURVATURE_CONCAVE = (0.1, 0.3, 0.9)

# (GLSL type, GLSL name, value) of each constant the shaders read.
GLSL_CONSTANTS: tuple[tuple[str, str, object], ...] = (
    ("float", "SDC_SHADOW_K", SHADOW_K),
    ("float", "SDC_SHADOW_START", SHADOW_START),
    ("float", "SDC_SHADOW_MIN_STEP", SHADOW_MIN_STEP),
    ("float", "SDC_SHADOW_REACH", SHADOW_REACH),
    ("float", "SDC_SPECULAR", SPECULAR),
    ("float", "SDC_SPECULAR_EXPONENT", SPECULAR_EXPONENT),
    ("float", "SDC_AO_START", AO_START),
    ("float", "SDC_AO_SPAN", AO_SPAN),
    ("float", "SDC_AO_DECAY", AO_DECAY),
    ("float", "SDC_AO_STRENGTH", AO_STRENGTH),
    ("float", "SDC_GAMMA", GAMMA),
    ("float", "SDC_RELAX_STEPS", RELAX_LIMIT / RELAX_GRAIN),
    ("float", "SDC_RELAX_GRAIN", RELAX_GRAIN),
    ("vec3", "SDC_CURVATURE_FLAT", CURVATURE_FLAT),
    ("vec3", "SDC_CURVATURE_CONVEX", CURVATURE_CONVEX),
    ("vec3", "SDC_CURVATURE_CONCAVE", CURVATURE_CONCAVE),
)
