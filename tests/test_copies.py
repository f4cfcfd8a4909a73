"""Facts written in more than one language, checked against each other on
random inputs: the orbit camera (Python, GLSL), the axis-angle rotation
(animation, transforms, exports' Python and GLSL), the curvature ramp
(reference, outputs, GLSL).  The GLSL runs in a vertex shader on the EGL
context and comes back by transform feedback; the pages' JavaScript orbit
(shaders/common.js) is checked in chromium by tests/test_export.py."""

from __future__ import annotations

import math
import re

import moderngl
import numpy as np

from sdfc.core import outputs, shading
from sdfc.core.ops.core import rotation
from sdfc.cpu import reference
from sdfc.frontend import animation
from sdfc.frontend.settings import Camera
from sdfc.gl import runner as gl
from sdfc.glsl import codegen, export

RNG_SEED = 13


def glsl_function(text: str, signature: str) -> str:
    """The source of the GLSL function starting with ``signature`` in ``text``."""
    match = re.search(re.escape(signature) + r".*?\n}\n", text, re.S)
    assert match, signature
    return match.group(0)


def run_vertex(body: str, inputs: dict[str, np.ndarray], uniforms: dict | None = None
               ) -> np.ndarray:
    """``sdc_out = f()`` at each vertex, (N, 4): ``body`` declares the functions,
    ``in vec4`` of each of ``inputs`` (name -> (N, 4) array) and ``vec4 f()``."""
    ctx = gl.context()
    src = ("#version 330 core\n" + body
           + "out vec4 sdc_out;\nvoid main() { sdc_out = f(); }\n")
    prog = ctx.program(vertex_shader=src, varyings=["sdc_out"])
    for name, value in (uniforms or {}).items():
        prog[name].value = value
    n = len(next(iter(inputs.values())))
    bufs = {name: ctx.buffer(np.ascontiguousarray(a, np.float32)) for name, a in inputs.items()}
    fbo = ctx.framebuffer(color_attachments=[ctx.texture((1, 1), 4)])
    fbo.use()  # some drivers skip a draw without a complete framebuffer bound
    dst = ctx.buffer(reserve=n * 16)
    vao = ctx.vertex_array(prog, [(b, "4f", name) for name, b in bufs.items()])
    try:
        vao.transform(dst, mode=moderngl.POINTS, vertices=n)
        return np.frombuffer(dst.read(), np.float32).reshape(-1, 4).copy()
    finally:
        for obj in (vao, *bufs.values(), dst, fbo, prog):
            obj.release()


def unit(rng: np.random.Generator, n: int) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_rotation_copies_agree(gl_ready):
    rng = np.random.default_rng(RNG_SEED)
    n = 200
    v = rng.uniform(-3, 3, (n, 3))
    axis = unit(rng, n)
    degrees = rng.uniform(-400, 400, n)
    radians = np.radians(degrees)
    body = glsl_function(codegen.shader_file("shadertoy.frag"), "vec3 sdc_rotate(") + """
in vec4 sdc_v;
in vec4 sdc_axis;
vec4 f() { return vec4(sdc_rotate(sdc_v.xyz, sdc_axis.xyz, sdc_v.w), 0.0); }
"""
    got = run_vertex(body, {"sdc_v": np.c_[v, radians],
                            "sdc_axis": np.c_[axis, np.zeros(n)]})[:, :3]
    for k in range(n):
        matrix = rotation(axis[k], degrees[k])[:3, :3] @ v[k]
        python = export._rotate(v[k], axis[k], radians[k])
        keyframed = np.array(animation._rotate(tuple(v[k]), tuple(axis[k] * 2.5), degrees[k]))
        np.testing.assert_allclose(python, matrix, atol=1e-12)
        np.testing.assert_allclose(keyframed, matrix, atol=1e-12)
        np.testing.assert_allclose(got[k], matrix, atol=2e-5 * (1 + np.abs(matrix).max()))


def test_orbit_camera_python_and_glsl_agree(gl_ready):
    rng = np.random.default_rng(RNG_SEED + 1)
    shadertoy = codegen.shader_file("shadertoy.frag")
    body = ("uniform vec3 sdc_home_eye;\nuniform vec3 sdc_home_target;\n"
            "uniform vec3 sdc_home_up;\nuniform float sdc_orbit_limit;\n"
            + glsl_function(shadertoy, "vec3 sdc_rotate(")
            + glsl_function(shadertoy, "vec3 sdc_orbit(")
            + "in vec4 sdc_view;\n"
            + "vec4 f() { return vec4(sdc_orbit(sdc_view.x, sdc_view.y, sdc_view.z), 0.0); }\n")
    for _ in range(12):
        target = rng.uniform(-2, 2, 3)
        eye = target + unit(rng, 1)[0] * rng.uniform(1, 8)
        up = unit(rng, 1)[0]
        if abs(np.dot(up, eye - target)) > 0.99 * np.linalg.norm(eye - target):
            continue  # up along the view: no orbit axis
        camera = Camera(eye=tuple(eye), target=tuple(target), up=tuple(up))
        views = np.c_[rng.uniform(-7, 7, 64), rng.uniform(-4, 4, 64),
                      rng.uniform(0.2, 3, 64), np.zeros(64)]
        got = run_vertex(body, {"sdc_view": views}, {"sdc_home_eye": tuple(eye),
                                       "sdc_home_target": tuple(target),
                                       "sdc_home_up": tuple(up),
                                       "sdc_orbit_limit": export.ORBIT_LIMIT})
        for view, gpu in zip(views, got, strict=True):
            want = np.array(export.orbit_camera(camera, *view[:3]).eye)
            # llvmpipe's asin, sin and cos in float32 are good to about 1e-4
            # radians: a drift of the orbit (its limit, axes, signs) is far more.
            reach = np.linalg.norm(want - target)
            np.testing.assert_allclose(gpu[:3], want, atol=1e-3 * reach)


def test_curvature_ramp_copies_agree(gl_ready):
    rng = np.random.default_rng(RNG_SEED + 2)
    mean = np.concatenate([rng.normal(0, 3, 500), [0.0, -0.0, 1e6, -1e6]])
    scale = rng.uniform(0.1, 4)
    body = (codegen.shading_code() + "uniform float sdc_curvature_scale;\n"
            + glsl_function(codegen.shader_file("shade.glsl"), "vec3 sdc_curvature_color(")
            + "in vec4 sdc_h;\nvec4 f() { return vec4(sdc_curvature_color(sdc_h.x), 0.0); }\n")
    gpu = run_vertex(body, {"sdc_h": np.c_[mean, np.zeros((len(mean), 3))]},
                     {"sdc_curvature_scale": float(np.float32(scale))})[:, :3]
    ref = reference._curvature_color(mean.astype(np.float32), np.float32(scale))
    out = outputs.curvature_ramp(mean, float(np.float32(scale)))
    np.testing.assert_allclose(ref, gpu, atol=2e-6)
    np.testing.assert_allclose(out, ref, atol=2e-6)
    assert math.isclose(float(out[-2, 0]), 0.86, abs_tol=1e-5)  # convex end


def test_relaxation_constants_are_declared_once():
    """The enhanced tracer's over-relaxation grain and limit come from
    sdfc/core/shading.py in both GLSL tracers and the numpy reference."""
    code = codegen.shading_code()
    steps = shading.RELAX_LIMIT / shading.RELAX_GRAIN
    assert f"const float SDC_RELAX_STEPS = {codegen.value('float', steps)};" in code
    assert f"const float SDC_RELAX_GRAIN = {codegen.value('float', shading.RELAX_GRAIN)};" in code
    for name in codegen.TRACER_FILES.values():
        text = codegen.shader_file(name)
        rule = [line for line in text.splitlines() if "relax = min(sdc_relaxation" in line]
        assert len(rule) == 1 and "SDC_RELAX_STEPS" in rule[0] and "SDC_RELAX_GRAIN" in rule[0]
        assert not re.search(r"\b(32\.0|0\.0625)\b", re.sub(r"//[^\n]*", "", text)), name
    assert reference.RELAX_STEPS == np.float32(steps)
    assert reference.RELAX_GRAIN == np.float32(shading.RELAX_GRAIN)
