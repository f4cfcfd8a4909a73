"""The GLSL-to-numpy translation (sdfc/core/formulas): located errors for what is
outside the subset or ill-typed; divergent control flow (early returns, breaks,
per-point array indices, out parameters) against plain Python written per point;
every helper of shaders/ translated, in float32 where given float32, and its dual
form giving the same values and derivatives that match central differences."""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest
from conftest import ROOT

import sdfc
from sdfc.core import ops
from sdfc.core.formulas import (
    HELPER_FILES,
    Helper,
    Library,
    library,
    program_data,
    runtime,
    shader_file,
    split_data,
)
from sdfc.core.formulas.runtime import Dual, seed
from sdfc.core.formulas.syntax import FormulaError
from sdfc.core.formulas.types import Type
from sdfc.core.helpers import HELPERS

# ---------------------------------------------------------------- errors


@pytest.mark.parametrize("text, where, message", [
    ("float f(vec3 p) {\n    return p;\n}", "t.glsl:2", "returns a float, not a vec3"),
    ("float f(float x) {\n  float y = 1.0;\n  return z;\n}", "t.glsl:3", "z is not declared"),
    ("float f(float x) {\n  while (x > 0.0) x -= 1.0;\n  return x;\n}", "t.glsl:2",
     "'while' is not in the subset"),
    ("float f(float x) {\n  float y = length(x, x);\n  return y;\n}", "t.glsl:2",
     "no built-in length"),
    ("float g(vec3 p) { return 1.0; }\nfloat f(float x) {\n  return g(x);\n}", "t.glsl:3",
     "no function g(float)"),
    ("float f(float x) {\n  vec2 v = vec2(x, x, x);\n  return v.x;\n}", "t.glsl:2",
     "vec2 made of 3 components"),
    ("float f(float x) {\n  return x.q;\n}", "t.glsl:2", "unknown swizzle .q"),
    ("float f(float x);\n", "t.glsl:1", "prototypes are not in the subset"),
    ("float f(float x) {\n  return x @ 2.0;\n}", "t.glsl:2", "unexpected character '@'"),
])
def test_errors_name_the_file_and_line(where, text, message):
    with pytest.raises(FormulaError) as info:
        Library({"t.glsl": text})
    assert str(info.value).startswith(where + ": ") and message in str(info.value), info.value


def test_a_loop_bound_that_varies_is_refused_where_it_is_written():
    lib = Library({"t.glsl": "float f(float x) {\n  float s = 0.0;\n"
                             "  for (int i = 0; float(i) < x; i++) s += 1.0;\n  return s;\n}"})
    f = Helper(lib, "f", "numpy")
    assert f(np.float64(2.5)) == 3.0  # a number: the loop is Python's
    with pytest.raises(FormulaError, match=r"t\.glsl:3: a loop's bounds are the same"):
        f(np.array([1.0, 2.0]))


# ---------------------------------------------------------------- divergent control flow

DIVERGENT = """
float classify(float x) {
    if (x < -1.0) return -2.0;
    float y = x * x;
    if (x > 1.0) {
        if (x > 2.0) return 3.0;
        y = -y;
    }
    return y + 0.5;
}

float first_above(float x, float limit) {
    float s = 0.0;
    for (int i = 0; i < 8; i++) {
        s += x;
        if (s > limit) break;
        s *= 1.5;
    }
    return s;
}

int smallest(float a, float b, float c, out float best) {
    float v[3] = float[3](a, b, c);
    int k = 0;
    for (int i = 1; i < 3; i++) {
        if (v[i] < v[k]) k = i;
    }
    best = v[k];
    return k;
}

float counted(float x) {
    float bins[4] = float[4](0.0, 0.0, 0.0, 0.0);
    int n = 0;
    for (int i = 0; i < 6; i++) {
        if (fract(x * float(i + 1)) > 0.5) {
            bins[min(n, 3)] += float(i);
            n++;
        }
    }
    return bins[0] + 10.0 * bins[1] + 100.0 * bins[2] + 1000.0 * bins[3] + 0.25 * float(n);
}

float use_out(float a, float b, float c) {
    float best;
    int k = smallest(a, b, c, best);
    return float(k) + best;
}

uint mixed(float x) {
    uint h = uint(x) * 747796405u + 2891336453u;
    h = (h ^ (h >> 16)) * 2246822519u;
    return h % 1000u;
}
"""


def py_classify(x):
    if x < -1:
        return -2.0
    y = x * x
    if x > 1:
        if x > 2:
            return 3.0
        y = -y
    return y + 0.5


def py_first_above(x, limit):
    s = 0.0
    for _ in range(8):
        s += x
        if s > limit:
            break
        s *= 1.5
    return s


def py_counted(x):
    bins, n = [0.0] * 4, 0
    for i in range(6):
        if (x * (i + 1)) % 1.0 > 0.5:
            bins[min(n, 3)] += i
            n += 1
    return bins[0] + 10 * bins[1] + 100 * bins[2] + 1000 * bins[3] + 0.25 * n


def py_use_out(a, b, c):
    v = [a, b, c]
    k = min(range(3), key=lambda i: (v[i], i))
    return k + v[k]


def py_mixed(x):
    h = (int(x) * 747796405 + 2891336453) % 2 ** 32
    h = ((h ^ (h >> 16)) * 2246822519) % 2 ** 32
    return h % 1000


@pytest.fixture(scope="module")
def divergent():
    return Library({"divergent.glsl": DIVERGENT})


@pytest.mark.parametrize("name, oracle, args", [
    ("classify", py_classify, 1), ("first_above", py_first_above, 2),
    ("counted", py_counted, 1), ("use_out", py_use_out, 3), ("mixed", py_mixed, 1),
])
def test_masks_equal_plain_python_per_point(divergent, name, oracle, args):
    """The masked form (arrays of points) equals Python's control flow run point by
    point, and equals the uniform form (one point at a time) of the same helper."""
    rng = np.random.default_rng(len(name))
    cols = [rng.uniform(-3, 3, 400) if name != "mixed" else rng.uniform(0, 1e6, 400)
            for _ in range(args)]
    if name == "first_above":
        cols[0] = np.abs(cols[0]) + 0.1
    f = Helper(divergent, name, "numpy")
    got = f(*cols)
    want = np.array([oracle(*(float(c[i]) for c in cols)) for i in range(400)])
    one = np.array([f(*(np.float64(c[i]) for c in cols)) for i in range(400)])
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(got, one)


def test_out_parameters_come_back_merged(divergent):
    f = Helper(divergent, "smallest", "numpy")
    a, b, c = np.array([3.0, 1.0, 2.0]), np.array([1.0, 2.0, 0.5]), np.array([2.0, 3.0, 4.0])
    k, best = f(a, b, c)
    np.testing.assert_array_equal(k, [1, 0, 1])
    np.testing.assert_array_equal(best, [1.0, 1.0, 0.5])


def test_a_broken_mask_is_caught(divergent, monkeypatch):
    """The comparison has teeth: masks that forget which points left go red."""
    monkeypatch.setitem(divergent.spaces["numpy"], "_M", type(runtime.NUMPY)(
        **{**vars(runtime.NUMPY), "live": lambda entry, *gone: entry}))
    f = Helper(divergent, "classify", "numpy")
    x = np.linspace(-3, 3, 61)
    assert not np.array_equal(f(x), [py_classify(v) for v in x])


# ---------------------------------------------------------------- every helper of shaders/

def _args_for(types: list[Type], n: int, rng: np.random.Generator, varying_first: bool):
    """Plausible arguments: a varying point first, numbers in [0.3, 1.3] after."""
    out = []
    for i, t in enumerate(types):
        if t.array is not None:
            out.append([rng.uniform(0.3, 1.3) if t.width == 1 else rng.uniform(0.3, 1.3, t.width)
                        for _ in range(t.array)])
        elif t.base == "uint":
            out.append(np.uint32(7) if t.width == 1 else np.full(t.width, 7, np.uint32))
        elif t.base == "int":
            out.append(2)
        elif t.base == "bool":
            out.append(False)
        elif i == 0 and varying_first:
            out.append(rng.uniform(-1.5, 1.5, (n, t.width)) if t.width > 1
                       else rng.uniform(-1.5, 1.5, n))
        else:
            out.append(float(rng.uniform(0.3, 1.3)) if t.width == 1
                       else rng.uniform(0.3, 1.3, t.width))
    return out


def _point_helpers():
    lib = library()
    out = []
    for name in lib.names:
        for ov in lib.overloads(name):
            if ov.params and ov.params[0] in (Type("float", 3), Type("float", 4)) and not any(
                    p.out for p in ov.fn.params) and ov.ret.base == "float":
                out.append((name, tuple(t.name for t in ov.params)))
    return out


POINT_HELPERS = _point_helpers()


def test_every_helper_file_translates():
    lib = library()
    assert set(HELPER_FILES) <= {ov.fn.file for name in lib.names for ov in lib.overloads(name)}
    for name in lib.names:
        for ov in lib.overloads(name):
            for varying in (False, True):  # all uniform; the first (the point) varying
                spec = tuple(varying and i == 0 and not p.out and t.array is None
                             for i, (p, t) in enumerate(zip(ov.fn.params, ov.params,
                                                            strict=True)))
                assert callable(lib.function("numpy", ov, spec))
                assert callable(lib.function("dual", ov, spec))


def test_the_helpers_are_the_files_functions():
    """Every function defined in a helper file is translated, under its own name."""
    import re

    lib = library()
    for file in HELPER_FILES:
        for name in re.findall(r"^\w+ (sdc_\w+)\(", shader_file(file), re.M):
            assert name in lib.names, (file, name)


def test_a_function_is_parsed_when_its_name_is_first_asked_for():
    """The shipped library reads a function when its name is needed, after the
    functions it calls, and the helpers then are those of the whole library."""
    files = {name: shader_file(name) for name in HELPER_FILES}
    lib = Library(files, eager=False)
    assert lib.parsed == set()
    lib.overloads("sdc_sphere")
    assert lib.parsed_files == {"sdf.glsl"} and len(lib.parsed) < 4
    lib.overloads("sdc_text")
    assert {"text.glsl", "shapes2d.glsl"} <= lib.parsed_files  # text calls the 2D helpers
    whole = Library(files)
    assert sorted(lib.names) == sorted(whole.names)
    for name in whole.names:
        assert [o.params for o in lib.overloads(name)] == \
            [o.params for o in whole.overloads(name)]


def test_a_lazy_library_reports_a_broken_function_where_it_is_written():
    lib = Library({"a.glsl": "float a(float x) {\n  return x;\n}\n"
                             "// b: broken\nfloat b(float x) {\n  return q;\n}\n"}, eager=False)
    assert Helper(lib, "a", "numpy")(np.float64(2.0)) == 2.0
    with pytest.raises(FormulaError, match=r"a\.glsl:6: q is not declared"):
        lib.overloads("b")


@pytest.mark.parametrize("name, types", POINT_HELPERS, ids=[f"{n}({','.join(t)})"
                                                             for n, t in POINT_HELPERS])
def test_helper_in_float32_and_on_duals(request, name, types):
    lib = library()
    ov = next(o for o in lib.overloads(name) if tuple(t.name for t in o.params) == types)
    # Seeded by the name (crc32: str's hash() differs from process to process).
    rng = np.random.default_rng(zlib.crc32(f"{name}{types}".encode()))
    args = _args_for(list(ov.params), 300, rng, varying_first=True)
    if name == "sdc_polygon":  # a hexagon, two vertices a vec4, read by sdc_data from row 0
        ring = [(np.cos(a), np.sin(a)) for a in np.linspace(0, 2 * np.pi, 7)[:-1]]
        hexagon = np.array([[*ring[2 * k], *ring[2 * k + 1]] for k in range(3)])
        args[1], args[2] = 0.0, 6.0
        scope = program_data(hexagon)
        scope.__enter__()
        request.addfinalizer(lambda: scope.__exit__(None, None, None))
    if name in ("sdc_mesh_file", "sdc_mesh_grid"):  # a sphere's distance on 7 x 6 x 5 samples
        cells = np.array([6.0, 5.0, 4.0])
        k, j, i = np.meshgrid(*(np.arange(n) for n in (5, 6, 7)), indexing="ij")
        d = np.linalg.norm(np.stack([i, j, k], -1) * 0.4 - 1.0, axis=-1) - 0.8
        lines = np.concatenate([d, d[:, :, -1:]], axis=2)  # 8 a line of x: two vec4s
        scope = program_data(lines.reshape(-1, 4))
        scope.__enter__()
        request.addfinalizer(lambda: scope.__exit__(None, None, None))
        if name == "sdc_mesh_file":
            args[1:] = [0.0, np.full(3, -1.0), cells, 2.5, 2.0, 0.1]
        else:  # grid units within [0, cells]
            args[0], args[1:] = (args[0] + 1.5) / 3 * cells, [0.0, cells, 2.0]
    if name == "sdc_picture":  # a 5 x 4 grid of texels, four to a vec4 from row 0
        texels = np.hypot(*np.meshgrid(np.arange(5.0) - 2, np.arange(4.0) - 1.5)) * 0.5 - 0.6
        args[1:] = [0.0, np.array([5.0, 4.0]), np.array([-1.0, -0.9]), np.array([0.5, 0.6])]
        scope = program_data(texels.reshape(-1, 4))
        scope.__enter__()
        request.addfinalizer(lambda: scope.__exit__(None, None, None))
    if name == "sdc_text":  # the text row's own cells and segments of "o8" in the example font
        node = sdfc.text("o8", font=str(ROOT / "scenes" / "assets" / "DejaVuSans-ASCII.ttf"))
        prepared, data = split_data(ops.get("text").prepare(node.param_dict(), []))
        args[1:] = [np.asarray(a, np.float64) if isinstance(a, tuple) else float(a)
                    for a in prepared]
        scope = program_data(data)
        scope.__enter__()
        request.addfinalizer(lambda: scope.__exit__(None, None, None))
    plain = Helper(lib, name, "numpy", ov)
    dual = Helper(lib, name, "dual", ov)
    # float32 in, float32 out: no helper silently computes in float64.
    args32 = [a.astype(np.float32) if isinstance(a, np.ndarray) and a.dtype.kind == "f"
              else np.float32(a) if isinstance(a, float) else a for a in args]
    out32 = np.asarray(plain(*args32))
    assert out32.dtype == np.float32, (name, out32.dtype)
    # Duals: the same values, and derivatives in the first argument's components
    # that match central differences where the field is smooth.
    value = np.asarray(plain(*args))
    p0 = args[0]
    width = p0.shape[-1]
    d = dual(Dual(p0, np.broadcast_to(np.eye(width), p0.shape + (width,)).copy()), *args[1:])
    dv = d.v if isinstance(d, Dual) else np.asarray(d)
    np.testing.assert_array_equal(dv, value)
    if not isinstance(d, Dual):
        return  # a result that does not depend on the point (a uint hash, a constant)
    grads = []
    for h in (1e-6, 1e-4):
        cols = []
        for k in range(width):
            e = np.zeros(width)
            e[k] = h
            hi = np.asarray(plain(p0 + e, *args[1:]))
            lo = np.asarray(plain(p0 - e, *args[1:]))
            cols.append((hi - lo) / (2 * h))
        grads.append(np.stack(cols, -1))
    fine, wide = grads
    with np.errstate(invalid="ignore"):
        smooth = np.all(np.abs(fine - wide) < 1e-5, axis=tuple(range(1, fine.ndim)))
        smooth &= np.all(np.isfinite(fine), axis=tuple(range(1, fine.ndim)))
    assert smooth.mean() > 0.5, f"{name}: only {smooth.mean():.0%} of points are smooth"
    err = np.max(np.abs(d.d[smooth] - fine[smooth]))
    assert err < 1e-5 * max(1.0, float(np.max(np.abs(fine[smooth])))), (name, err)


def test_points_of_one_row_keep_their_float32_rounding():
    """A float32 point gives the bits numpy gives the same expression in float32."""
    p = np.random.default_rng(0).normal(size=(1000, 3)).astype(np.float32)

    want = np.sqrt((p * p)[:, 0] + (p * p)[:, 1] + (p * p)[:, 2]) - np.float32(0.7)
    np.testing.assert_array_equal(HELPERS["sdc_sphere"](p, np.float32(0.7)), want)


def test_uniform_points_are_one_point():
    """One point given as a (3,) vector runs the uniform form: Python control flow."""
    p = np.array([0.3, -1.2, 0.4])
    many = HELPERS["sdc_round_cone"](p[None], np.zeros(3), np.array([0, 1.0, 0]), 0.5, 0.2)
    one = HELPERS["sdc_round_cone"](p, np.zeros(3), np.array([0, 1.0, 0]), 0.5, 0.2)
    assert np.ndim(one) == 0 and math.isclose(float(one), float(many[0]), rel_tol=0, abs_tol=0)


def test_seeded_points_carry_the_identity():
    s = seed(np.ones((4, 3)))
    assert s.d.shape == (4, 3, 3) and np.array_equal(s.d[1], np.eye(3))
