"""Stage ``render``: SSA program + target -> GLSL source text (no GL here).

Targets: ``glsl`` (desktop ``#version 330 core``) and ``webgl2`` (GLSL ES
3.00), whose tracer inputs are the uniforms of ``TRACE_UNIFORMS``, and
``shadertoy`` (the body of a Shadertoy Image tab: no ``#version``, every input
a constant, a ``mainImage`` entry point).  All three share the tracer
(``tracer_code``: ``shaders/trace.frag``, a loop per phase, or for very long
scene functions ``shaders/trace_compact.frag``, one call site of the scene):
only the declarations of its inputs and the small entry point differ.
Numbers are read from the packed uniform array ``sdc_p`` unless
``inline=True`` bakes them in as constants.  Every literal goes through
``literal`` so that each has a decimal point and NaN/inf never reach GLSL.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from functools import cache

import numpy as np

from ..compiler.accel import TEX_SHIFT, TEX_WIDTH
from ..core import shading
from ..core.formulas import (
    COMMENT,
    DATA_READER,
    FUNCTION_START,
    HELPER_FILES,
    IDENTIFIER,
    calls,
    chunks,
    shader_file,
)
from ..core.ir import FORMS, LEAF, Callee, Form, Function, Line, Program, Slot, ValueType
from ..core.literals import literal32
from ..frontend.settings import SHADINGS, TRACERS
from . import accel_glsl, literal_forms

TARGETS = ("glsl", "webgl2")

HEADERS = {
    "glsl": "#version 330 core\n",
    "webgl2": "#version 300 es\nprecision highp float;\nprecision highp int;\n",
}

VERTEX_MAIN = """
void main() {
    // One triangle that covers the viewport; no vertex buffer needed.
    vec2 corner = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    gl_Position = vec4(corner, 0.0, 1.0);
}
"""

POINTS_MAIN = """
in vec3 sdc_point;
out vec4 sdc_value;

void main() {
    sdc_value = sdc_scene(sdc_point);
    gl_Position = vec4(0.0, 0.0, 0.0, 1.0);
}
"""

# One fragment per point: its position from the points texture, at the
# fragment's own texel (gl_FragCoord is the texel's centre).
DISTANCE_MAIN = """
uniform highp sampler2D sdc_points;
layout(location = 0) out float sdc_out_distance;

void main() {
    sdc_out_distance = sdc_dist(texelFetch(sdc_points, ivec2(gl_FragCoord.xy), 0).xyz);
}
"""

# One fragment per sample of a set of blocks of side 2^sdc_block_bits (a
# mesh's leaves): fragment i of the sdc_row-wide image is sample s = i (or,
# with sdc_indexed, the i-th of the list in sdc_samples), which is sample
# s & (side^3 - 1) of block s >> 3 bits (its offsets in C order from the
# block's origin, in grid indices, from sdc_blocks), at the grid coordinates
# of the per-axis tables in sdc_coords (axis a's index j at texel
# sdc_data_texel(j) of the rows from a * sdc_coord_rows, TEX_WIDTH a row): the
# caller's float32 coordinates, so the points are the bits it would have
# uploaded.
BLOCKS_MAIN = f"""
uniform highp isampler2D sdc_blocks;
uniform highp sampler2D sdc_coords;
uniform highp isampler2D sdc_samples;
uniform bool sdc_indexed;
uniform bool sdc_clipped;
uniform int sdc_row;
uniform int sdc_block_bits;
uniform int sdc_coord_rows;
layout(location = 0) out float sdc_out_distance;

// Texel i of a data texture of {TEX_WIDTH} texels a row.
ivec2 sdc_data_texel(int i) {{
    return ivec2(i & {TEX_WIDTH - 1}, i >> {TEX_SHIFT});
}}

// Coordinate j along an axis, and |x - centre| - half size of the clip box there.
vec2 sdc_coord(int axis, int j) {{
    return texelFetch(sdc_coords, sdc_data_texel(j) + ivec2(0, axis * sdc_coord_rows), 0).xy;
}}

void main() {{
    ivec2 f = ivec2(gl_FragCoord.xy);
    int i = f.y * sdc_row + f.x;
    if (sdc_indexed) i = texelFetch(sdc_samples, sdc_data_texel(i), 0).x;
    int b = sdc_block_bits;
    int block = i >> (3 * b);
    int side = (1 << b) - 1;
    ivec3 o = texelFetch(sdc_blocks, sdc_data_texel(block), 0).xyz
        + (ivec3(i >> (2 * b), i >> b, i) & side);
    vec2 x = sdc_coord(0, o.x), y = sdc_coord(1, o.y), z = sdc_coord(2, o.z);
    float d = sdc_dist(vec3(x.x, y.x, z.x));
    if (sdc_clipped) {{  // the exact distance to the clip box, as a box's
        vec3 q = vec3(x.y, y.y, z.y);
        d = max(d, min(max(q.x, max(q.y, q.z)), 0.0) + length(max(q, 0.0)));
    }}
    sdc_out_distance = d;
}}
"""

# The uniform interface of the tracer (documented in docs/exports.md).
TRACE_UNIFORMS = """uniform vec2 sdc_resolution;
uniform vec3 sdc_cam_pos;
uniform vec3 sdc_cam_right;
uniform vec3 sdc_cam_up;
uniform vec3 sdc_cam_forward;
uniform float sdc_inv_lipschitz;
uniform float sdc_epsilon;
uniform float sdc_max_distance;
uniform int sdc_max_steps;
uniform int sdc_shadow_steps;
uniform int sdc_ao_samples;
uniform float sdc_ambient;
uniform vec3 sdc_default_color;
uniform vec3 sdc_bg_top;
uniform vec3 sdc_bg_bottom;
uniform vec4 sdc_light_pos[SDC_LIGHT_SLOTS];
uniform vec3 sdc_light_color[SDC_LIGHT_SLOTS];
uniform float sdc_relaxation;
uniform float sdc_march_step;
uniform int sdc_refine_steps;
uniform float sdc_growth;
uniform float sdc_max_segment;
uniform vec3 sdc_box_lo;
uniform vec3 sdc_box_hi;
uniform float sdc_hessian_step;
uniform float sdc_curvature_scale;
uniform vec2 sdc_subpixel;
"""

OUTPUTS = """layout(location = 0) out vec4 sdc_out_color;
layout(location = 1) out vec4 sdc_out_geom;
layout(location = 2) out vec4 sdc_out_stats;
"""

TRACE_MAIN = """
void main() {
    sdc_trace(gl_FragCoord.xy, sdc_out_color, sdc_out_geom, sdc_out_stats);
}
"""

# Tracer inputs that choose which code runs: constants in every target, so
# that the driver compiles the path taken alone (llvmpipe runs both sides of a
# branch on a uniform: the showcase drew 2x slower with these as uniforms).
# sdc_tracer: 0 march, 1 sphere, 2 enhanced, 3 segment (settings.TRACERS);
# sdc_shading: 0 colour, 1 curvature (settings.SHADINGS); sdc_curvature:
# whether the Hessian's taps are taken (curvature shading or AOVs).
MODE_INPUTS = (("int", "sdc_tracer"), ("int", "sdc_shading"), ("bool", "sdc_curvature"))

# Tracer inputs that change from frame to frame in a Shadertoy export (set by
# sdc_setup() in shaders/shadertoy.frag); every other input is a constant.
SHADERTOY_VARIABLES = ("sdc_resolution", "sdc_cam_pos", "sdc_cam_right", "sdc_cam_up",
                       "sdc_cam_forward")

_UNIFORM_RE = re.compile(r"^uniform (\w+) (\w+)(\[\w+\])?;$", re.M)


def _slot(slot: Slot, inline: bool, base: int | None = None) -> str:
    if slot.count:  # an array of vec4s: the index of its first, for sdc_data
        return literal32(float(slot.index))
    if not inline and base is not None:  # numbers past the uniform limit: the table
        return f"sdc_texel({base + slot.index}).{slot.swizzle()}"
    if not inline:
        return f"sdc_p[{slot.index}].{slot.swizzle()}"
    if slot.width == 1:
        return literal32(slot.value[0])
    return f"vec{slot.width}(" + ", ".join(literal32(v) for v in slot.value) + ")"


def _header(head: tuple[tuple[str, Slot], ...], inline: bool,
            base: int | None = None) -> dict[str, str]:
    """GLSL of each field of an acceleration group's header (``Program.headers``)."""
    return {field: _slot(slot, inline, base) for field, slot in head}


def dist_name(name: str) -> str:
    """The name of the distance-only variant of the scene function ``name``."""
    return "sdc_dist" if name == "sdc_scene" else f"{name}_dist"


def _expr(line: Line, inline: bool, dist: bool = False, base: int | None = None) -> str:
    a = [f"sdc_v{i}" for i in line.args]
    form = line.form
    if form is Form.TRANSLATE:
        return f"{a[0]} - {_slot(line.slots[0], inline, base)}"
    if form is Form.PERMUTE:
        return permuted(a[0], line.axes)
    if form is not Form.HELPER:  # a function of the program: ir.FORMS[form].callee
        return f"{_callee(line, dist)}({', '.join(a)})"
    s = [_slot(x, inline, base) for x in line.slots]
    call = (inline and literal_forms.form(line.helper, a, [x.value for x in line.slots])
            or f"{line.helper}({', '.join(a + s)})")
    # The distance-only variant leaves a primitive's distance bare (sdc_leaf
    # adds the "no colour" of a distance value).
    return f"{line.wrap}({call})" if line.wrap and not (dist and line.wrap == LEAF) \
        else call


def permuted(point: str, axes: str) -> str:
    """GLSL of ``point``'s coordinates by the signed ``axes`` (``ir.signed_axes``):
    a swizzle, with the negated components written out."""
    if "-" not in axes:
        return f"{point}.{axes[1::2]}"
    return "vec3(" + ", ".join(f"{'-' if s == '-' else ''}{point}.{a}"
                               for s, a in zip(axes[::2], axes[1::2], strict=True)) + ")"


def _callee(line: Line, dist: bool) -> str:
    """The GLSL function a call, group or group bound line calls: in the
    distance-only variant, the callee's own where it has one
    (``FormSpec.dist_variant``)."""
    spec = FORMS[line.form]
    if spec.callee is Callee.BLEND_GROUP:  # accel_glsl.glsl_blend writes it beside the group
        return f"{line.callee}_bound"
    if dist and spec.dist_variant and line.type is ValueType.DIST:
        return (dist_name(line.callee) if spec.callee is Callee.FUNCTION
                else accel_glsl.dist_name(line.callee))
    return line.callee


GLSL_TYPES = {t: t.glsl for t in ValueType}
# The distance-only variant: distance values are floats (the float overloads
# of the helpers in shaders/sdf.glsl).
DIST_TYPES = {**GLSL_TYPES, ValueType.DIST: "float"}

# Helper files every scene function may use, in dependency order.
def trace_inputs() -> list[tuple[str, str, bool]]:
    """(GLSL type, name, is an array) of each input of the tracer, in the
    order of ``TRACE_UNIFORMS``."""
    return [(m.group(1), m.group(2), bool(m.group(3)))
            for m in _UNIFORM_RE.finditer(TRACE_UNIFORMS)]


def value(type_: str, x: object) -> str:
    """A GLSL constant expression of type ``type_`` (``int``, ``float``,
    ``vec2``..``vec4``, or ``T[]`` for an array of T) holding ``x`` (floats
    as 32-bit floats, see ``literal32``)."""
    if type_.endswith("[]"):
        inner = type_[:-2]
        items = list(x)  # type: ignore[call-overload]
        return f"{inner}[{len(items)}](" + ", ".join(value(inner, v) for v in items) + ")"
    if type_ == "int":
        return str(int(x))  # type: ignore[call-overload]
    if type_ == "bool":
        return "true" if x else "false"
    if type_ == "float":
        return literal32(float(x))  # type: ignore[arg-type]
    if type_ in ("vec2", "vec3", "vec4"):
        comps = np.asarray(x, dtype=np.float64).reshape(-1)
        if len(comps) != int(type_[3]):
            raise ValueError(f"{type_} needs {type_[3]} numbers, got {len(comps)}")
        return f"{type_}(" + ", ".join(literal32(v) for v in comps) + ")"
    raise ValueError(f"no GLSL constant of type {type_!r}")


def _function(fn: Function, inline: bool, note: str = "", dist: bool = False,
              base: int | None = None) -> str:
    """The GLSL of ``fn``; with ``dist`` its distance-only variant
    (``dist_name``), which returns the distance alone."""
    glsl_types = DIST_TYPES if dist else GLSL_TYPES
    types = {line.dst: glsl_types[line.type] for line in fn.lines}
    inputs = ", ".join(f"{types[line.dst]} sdc_v{line.dst}" for line in fn.lines
                       if line.form is Form.INPUT)
    name = dist_name(fn.name) if dist else fn.name
    comment = f"{fn.comment}{note}" + (", the distance alone" if dist else "")
    out = [f"// {name}: {comment}", f"{types[fn.result]} {name}({inputs}) {{"]
    for line in fn.lines:
        if line.form is Form.INPUT:
            continue
        out.append(f"    {types[line.dst]} sdc_v{line.dst} = {_expr(line, inline, dist, base)};")
    out.append(f"    return sdc_v{fn.result};")
    out.append("}")
    return "\n".join(out)


def scene_code(program: Program, inline: bool = False,
               notes: dict[str, str] | None = None, bound: bool = True,
               dist: bool = False) -> str:
    """Declarations and functions that define ``vec4 sdc_scene(vec3 p)``,
    with ``bound`` ``float sdc_bound(vec3 a, vec3 d, float len)``, and with
    ``dist`` the distance-only ``float sdc_dist(vec3 p)``.

    ``notes`` maps a function name to text appended to the comment above it
    (for example where in the scene file the node is)."""
    notes = notes or {}
    base = None if inline else program.params_base
    functions = [accel_glsl.glsl(g, _header(head, inline, base), dist)
                 for g, head in zip(program.groups, program.headers, strict=True)]
    functions += [_function(fn, inline, notes.get(fn.name, ""), base=base) + "\n"
                  for fn in program.functions + (program.bound if bound else ())]
    if dist:
        functions += [_function(fn, inline, notes.get(fn.name, ""), dist=True, base=base)
                      + "\n" for fn in program.functions]
    parts = []
    if program.slots and not inline and base is None:
        parts.append(f"uniform vec4 sdc_p[{program.slots}];\n")
    if program.groups or base is not None:
        parts.append(accel_glsl.TABLE_DECL)
    used = set(IDENTIFIER.findall("".join(functions)))
    if bound:  # the tracer that follows clips its rays with it
        used.add("sdc_box_span")
    if DATA_READER in _reached(used):
        parts.append(data_reader(program, inline, base))
    parts.extend(helpers(used))
    parts.extend(functions)
    return "\n".join(parts)


def data_reader(program: Program, inline: bool, base: int | None) -> str:
    """The program's ``vec4 sdc_data(float k)``: its k-th vec4 of numbers, through
    which helpers read their array arguments (shaders/shapes2d.glsl) from the
    uniforms, the table, or (inline) constants."""
    if inline:
        rows = ", ".join("vec4(" + ", ".join(literal32(float(v)) for v in row) + ")"
                         for row in program.values)
        return (f"const vec4 sdc_values[{program.slots}] = vec4[{program.slots}]({rows});\n\n"
                f"vec4 {DATA_READER}(float k) {{ return sdc_values[int(k)]; }}\n")
    if base is not None:
        return f"vec4 {DATA_READER}(float k) {{ return sdc_texel({base} + int(k)); }}\n"
    return f"vec4 {DATA_READER}(float k) {{ return sdc_p[int(k)]; }}\n"


@cache
def _helper_chunks(name: str) -> tuple[tuple[str | None, str], ...]:
    """A helper file cut into top-level pieces (``formulas.chunks``)."""
    return chunks(shader_file(name))


def helpers(used: set[str]) -> list[str]:
    """The text of each helper file (``HELPER_FILES``, in order) cut down to
    the functions that the identifiers ``used`` reach, directly or through
    other helpers; a file none of whose functions is reached is left out
    when the rest of it is only comments."""
    files = [_helper_chunks(name) for name in HELPER_FILES]
    reached = _reached(used) - {DATA_READER}  # each program writes its own (data_reader)
    out = []
    for pieces in files:
        kept = [(fn, text) for fn, text in pieces if fn is None or fn in reached]
        if not any(fn for fn, _ in kept) and not any(
                line.strip() and not line.strip().startswith("//")
                for _, text in kept for line in text.splitlines()):
            continue
        out.append(re.sub(r"\n{3,}", "\n\n", "".join(text for _, text in kept)))
    return out


def _reached(used: Iterable[str]) -> set[str]:
    """The helper functions that the identifiers ``used`` reach, directly or
    through other helpers (read from their code, not their comments)."""
    bodies = _helper_bodies()
    reached: set[str] = set()
    todo = [name for name in used if name in bodies]
    while todo:
        name = todo.pop()
        if name in reached:
            continue
        reached.add(name)
        todo.extend(w for w in _helper_calls(name) if w in bodies and w not in reached)
    return reached


@cache
def _helper_calls(name: str) -> frozenset[str]:
    """The names the definitions of helper ``name`` may call (``formulas.calls``)."""
    return frozenset(w for text in _helper_bodies().get(name, ()) for w in calls(text))


@cache
def _helper_code(name: str) -> tuple[str, ...]:
    """The code of each definition of helper ``name``, its comments taken out."""
    return tuple(COMMENT.sub("", text) for text in _helper_bodies().get(name, ()))


# Tracer structures: "loops" (shaders/trace.frag) inlines the scene at each
# phase's call site (march, normal taps, Hessian taps, each light's shadow
# ray, occlusion, the colour at the hit) and draws like a hand-written shader;
# "compact" (shaders/trace_compact.frag) inlines it once, in one loop whose
# iterations are the phases, and draws 2-5x slower.  Mesa compiles every
# inlined copy, so a scene whose functions are larger than COMPACT_SIZE once
# inlined and unrolled (``scene_size``: 78 for the showcase, 94 to 136 for
# a noise displacement, 8,400 for a cubic Bezier, 18 a child of a smooth
# union written out) gets the compact one: above it the loop structure took
# more than twice as long to compile and no longer drew faster
# (bench/bench_structure.py).
STRUCTURES = ("loops", "compact")
COMPACT_SIZE = 800
TRACER_FILES = {"loops": "trace.frag", "compact": "trace_compact.frag"}


_FOR_RE = re.compile(r"for \(int \w+ = (-?\d+); \w+ (<|<=|>|>=) (-?\d+);")


def _trips(line: str) -> int:
    """The trip count of a `for` loop with literal bounds on ``line`` (1 if
    none, or if its bounds are not literals)."""
    m = _FOR_RE.search(line)
    if m is None:
        return 1
    a, op, b = int(m.group(1)), m.group(2), int(m.group(3))
    return max(1, abs(b - a) + (1 if op in ("<=", ">=") else 0))


@cache
def _helper_bodies() -> dict[str, tuple[str, ...]]:
    """Function name -> the text of each of its definitions (overloads) in the
    helper files."""
    bodies: dict[str, list[str]] = {}
    for file in HELPER_FILES:
        for fn, text in _helper_chunks(file):
            if fn is not None:
                bodies.setdefault(fn, []).append(text)
    return {fn: tuple(texts) for fn, texts in bodies.items()}


@cache
def helper_size(name: str, caller: str = "") -> int:
    """What a call of the helper function ``name`` adds to a shader once every
    call is inlined and every loop of literal bounds unrolled (drivers such as
    Mesa do both): its code lines, each times the trip counts of the loops
    around it and plus the size of the helpers it calls (the largest of its
    overloads; ``caller``: the overload being sized, whose calls of its own
    name reach the others)."""
    bodies = _helper_bodies()
    sizes = [_body_size(text, name) for text in bodies.get(name, ()) if text != caller]
    return max(sizes, default=0)


def _body_size(text: str, name: str) -> int:
    bodies = _helper_bodies()
    lines = [line.split("//")[0].strip() for line in text.splitlines()]
    size, trips, started = 0, [1], False
    for i, (line, code) in enumerate(zip(text.splitlines(), lines, strict=True)):
        if not started:  # the comment lines above the definition, then its first line
            started = bool(FUNCTION_START.match(line))
            if not started:
                continue
            code = code[code.find("("):]  # the name itself is no call
        called = sum(helper_size(w, text if w == name else "")
                     for w in IDENTIFIER.findall(code) if w in bodies)
        if code and code != "}":
            size += trips[-1] * (1 + called)
        opened = code.count("{") - code.count("}")
        if opened > 0:
            trips.append(trips[-1] * _unrolled_trips(lines, i))
        elif opened < 0:
            trips = trips[:max(1, len(trips) + opened)]
    return size


def _unrolled_trips(lines: list[str], i: int) -> int:
    """The trip count of the loop opened on ``lines[i]`` if a driver would
    unroll it: literal bounds and no ``break`` in its body; else 1."""
    trips = _trips(lines[i])
    if trips == 1:
        return 1
    depth = 0
    for code in lines[i:]:
        depth += code.count("{") - code.count("}")
        if "break" in IDENTIFIER.findall(code):
            return 1
        if depth <= 0:
            break
    return trips


def scene_size(program: Program) -> int:
    """The size of the scene's functions once inlined (``helper_size`` of each
    line's helper plus the line; an acceleration group as its GLSL's lines):
    what inlining the scene at one more call site costs."""
    return (sum(1 + helper_size(line.helper) for fn in program.functions for line in fn.lines)
            + sum(accel_glsl.glsl(g, _header(head, False)).count("\n")
                  for g, head in zip(program.groups, program.headers, strict=True)))


def structure_for(program: Program, structure: str | None = None) -> str:
    """The tracer structure for ``program``: ``structure`` if given, else
    "compact" for a scene function larger than COMPACT_SIZE (``scene_size``), else
    "loops"."""
    if structure is not None:
        if structure not in STRUCTURES:
            raise ValueError(f"unknown tracer structure {structure!r}; expected one of "
                             f"{', '.join(STRUCTURES)}")
        return structure
    return "compact" if scene_size(program) > COMPACT_SIZE else "loops"


def tracer_code(program: Program, lights: int, inline: bool = False,
                notes: dict[str, str] | None = None, structure: str | None = None,
                target: str = "glsl") -> str:
    """The scene's code (``scene_code``; with the distance-only variant for the
    loop-per-phase structure), the shading rules and the tracer for
    ``program`` (see ``structure_for``), with the normal taps and the lights
    written out or as loops as suits ``target``'s drivers
    (``taps_written_out``, ``WRITTEN_OUT_LIGHTS``)."""
    chosen = structure_for(program, structure)
    parts = [scene_code(program, inline, notes, dist=chosen == "loops"),
             shading_code(), shader_file("shade.glsl"), shader_file(TRACER_FILES[chosen])]
    if chosen == "loops" and probes_for(program, target):
        parts.append(shader_file("hit_probes.glsl"))
    elif chosen == "loops":
        parts += [shader_file("hit_phases.glsl"),
                  _lighting(lights, target in WRITTEN_OUT_LIGHTS),
                  _normal_taps(taps_written_out(program, target))]
    return "\n".join(parts)


# Targets whose normal taps are six calls written out rather than a loop, for
# scene functions of straight-line code (``has_loops``): the browser's (webgl2,
# and the Shadertoy export).  SwiftShader keeps the loop as a loop; written
# out, the showcase, twisted column and blend of twelve drew 5-9% faster there
# (bench/bench_handwritten.py --targets chromium), while the noisy rock (an fBm
# loop) and the grid of 1,000 (a cell-list loop) drew 3-9% slower.  llvmpipe
# unrolls the loop itself, and compiled the written-out taps 15-55% slower, so
# the render programs keep it.
WRITTEN_OUT_TAPS = ("webgl2", "shadertoy")


# Targets whose lights are written out, a call of sdc_lit_by each (the
# light's index a constant), rather than a loop over them: the browser's
# (SwiftShader keeps the loop and indexes the lights' uniforms by it).  The
# render programs loop: llvmpipe unrolls the loop where the scene function is
# short, and where it is long the loop holds one copy of it, not one per light
# (bench/bench_compile.py: 8-21% faster to compile on the noise scenes and the
# colonnade, frames equal or faster; bench/bench_structure.py).
WRITTEN_OUT_LIGHTS = ("webgl2", "shadertoy")


# Scene functions of at least PROBE_SIZE (``scene_size``: 94 for the
# displaced sphere, 124 the colonnade, 136 the noisy rock, 241 the warped
# noise; 78 the showcase, 71 the twisted column) are shaded at the hit in one
# loop over "probes" with one call of the scene, on the PROBE_TARGETS (the
# render programs): the normal taps, the shadow rays and the occlusion samples
# (shaders/hit_probes.glsl; the others: hit_phases.glsl, a loop per phase).
# Against a loop per phase, on llvmpipe, those four scenes compiled 10-45%
# faster and drew as fast (within the runs' spread), with the same pictures
# bit for bit; the showcase drew as fast too, the twisted column 10-13%
# slower, so the line lies between them (bench/bench_structure.py --probes,
# bench/bench_compile.py).  The browser's targets keep a loop per phase, the
# lights written out (see WRITTEN_OUT_LIGHTS).
PROBE_SIZE = 85
PROBE_TARGETS = ("glsl",)


def probes_for(program: Program, target: str) -> bool:
    """Whether the loop-per-phase tracer of ``target`` shades the hit of
    ``program`` in one loop over probes (see ``PROBE_SIZE``; the compact
    tracer has one call of the scene in all)."""
    return target in PROBE_TARGETS and scene_size(program) >= PROBE_SIZE


def taps_written_out(program: Program, target: str) -> bool:
    """Whether ``target``'s tracer writes the normal taps out for ``program``
    (see ``WRITTEN_OUT_TAPS``)."""
    return target in WRITTEN_OUT_TAPS and not has_loops(program)


def has_loops(program: Program) -> bool:
    """Whether the scene's functions hold a loop: an acceleration group's, or
    one in a helper they call (directly or through other helpers)."""
    used = {line.helper for fn in program.functions for line in fn.lines}
    return bool(program.groups) or any(_LOOP_RE.search(code) for name in _reached(used)
                                       for code in _helper_code(name))


_LOOP_RE = re.compile(r"\bfor\s*\(")


def _normal_taps(written_out: bool) -> str:
    """``sdc_normal_taps`` of shaders/trace.frag: the loop over the taps, or the
    six calls written out with the same offsets and sums (the loop's values)."""
    head = "void sdc_normal_taps(vec3 pos, float hs, out vec3 grad, out vec3 fsum) {\n"
    if not written_out:
        return head + """    grad = vec3(0.0);
    fsum = vec3(0.0);
    for (int k = 0; k < 6; k++) {
        float f = sdc_dist(pos + sdc_tap(k) * hs);
        grad = sdc_add_at(grad, k >> 1, (k & 1) == 0 ? f : -f);
        fsum = sdc_add_at(fsum, k >> 1, f);
    }
}
"""
    taps = "".join(f"    float f{k} = sdc_dist(pos + sdc_tap({k}) * hs);\n" for k in range(6))
    return (head + taps + "    grad = vec3(f0 - f1, f2 - f3, f4 - f5);\n"
            "    fsum = vec3(f0 + f1, f2 + f3, f4 + f5);\n}\n")


def _lighting(lights: int, written_out: bool) -> str:
    """``sdc_lighting`` of shaders/trace.frag: a call of sdc_lit_by per light,
    or a loop over the lights (see ``WRITTEN_OUT_LIGHTS``); in order, the same sum."""
    terms = ("".join(f"    lit += sdc_lit_by({k}, pos, spos, nrm, rd, base, evals);\n"
                     for k in range(lights)) if written_out else
             "    for (int k = 0; k < SDC_LIGHTS; k++) "
             "lit += sdc_lit_by(k, pos, spos, nrm, rd, base, evals);\n")
    return ("vec3 sdc_lighting(vec3 pos, vec3 spos, vec3 nrm, vec3 rd, vec3 base, "
            "inout int evals) {\n    vec3 lit = vec3(0.0);\n" + terms + "    return lit;\n}\n")


def _light_defs(lights: int) -> str:
    return (f"const int SDC_LIGHTS = {lights};\n"
            f"#define SDC_LIGHT_SLOTS {max(lights, 1)}\n")


def mode_code(modes: Mapping[str, object]) -> str:
    """The declarations of ``MODE_INPUTS`` with their values in ``modes``
    (``interface.frame_modes``), and as macros the tracer's name
    (``SDC_TRACING_SPHERE`` ..) and ``SDC_CURVATURE`` (curvature taken), for
    the code that only they compile."""
    missing = [name for _, name in MODE_INPUTS if name not in modes]
    if missing:
        raise ValueError(f"no value for the tracer mode {', '.join(missing)}")
    return "".join(f"const {type_} {name} = {value(type_, modes[name])};\n"
                   for type_, name in MODE_INPUTS) \
        + f"#define SDC_TRACING_{TRACERS[int(modes['sdc_tracer'])].upper()}\n" \
        + ("#define SDC_CURVATURE\n" if modes["sdc_curvature"] else "")


def shading_code() -> str:
    """The tracer's shared constants: the numbers of ``settings.TRACERS`` and
    ``settings.SHADINGS`` (``SDC_TRACER_MARCH`` .., ``SDC_SHADING_COLOR`` ..)
    and ``shading.GLSL_CONSTANTS``, the values the numpy reference reads."""
    enums = [("TRACER", TRACERS), ("SHADING", SHADINGS)]
    lines = [f"const int SDC_{kind}_{name.upper()} = {i};\n"
             for kind, names in enums for i, name in enumerate(names)]
    lines += [f"const {type_} {name} = {value(type_, x)};\n"
              for type_, name, x in shading.GLSL_CONSTANTS]
    return "// The tracer's constants (sdfc/core/shading.py, sdfc/frontend/settings.py).\n" \
        + "".join(lines)


def fragment(program: Program, lights: int, modes: Mapping[str, object],
             target: str = "glsl", inline: bool = False,
             notes: dict[str, str] | None = None, structure: str | None = None) -> str:
    """The tracing fragment shader for ``target`` (``glsl`` or ``webgl2``):
    the uniforms of ``TRACE_UNIFORMS`` in, three colour outputs out; the
    tracer, shading and curvature ``modes`` are constants of it
    (``MODE_INPUTS``); ``structure`` picks the tracer's (default:
    ``structure_for``)."""
    _check_target(target)
    return "\n".join([HEADERS[target] + "// Generated by sdfc: sphere tracing of a signed "
                      "distance field.\n", _light_defs(lights), mode_code(modes),
                      TRACE_UNIFORMS, OUTPUTS,
                      tracer_code(program, lights, inline, notes, structure, target),
                      TRACE_MAIN])


def shadertoy(program: Program, lights: int, constants: dict[str, object],
              notes: dict[str, str] | None = None, preamble: str = "",
              structure: str | None = None) -> str:
    """The text of a Shadertoy Image tab tracing ``program``.

    ``constants`` holds the value of every tracer input that is not in
    ``SHADERTOY_VARIABLES`` (names and types as in ``TRACE_UNIFORMS``) and of
    the scene's camera for ``shaders/shadertoy.frag`` (``sdc_home_eye``,
    ``sdc_home_target``, ``sdc_home_up``, ``sdc_home_right``,
    ``sdc_home_cam_up``, ``sdc_home_forward``: vec3; ``sdc_tan_half_fov``:
    float) and the mouse's orbit (``sdc_orbit_limit``, ``sdc_orbit_turn``,
    ``sdc_orbit_tilt``: float).  ``preamble`` is a comment put first; ``structure`` as for
    ``fragment``."""
    decls = ["// Render settings, background and lights of the scene, baked in.",
             mode_code(constants)]
    variables = ["// Set for each frame by sdc_setup() (see the end of the file)."]
    for type_, name, is_array in trace_inputs():
        if name in SHADERTOY_VARIABLES:
            variables.append(f"{type_} {name};")
            continue
        if name not in constants:
            raise ValueError(f"no value for the tracer input {name}")
        if is_array:
            decls.append(f"const {type_} {name}[SDC_LIGHT_SLOTS] = "
                         f"{value(type_ + '[]', constants[name])};")
        else:
            decls.append(f"const {type_} {name} = {value(type_, constants[name])};")
    decls.append("")
    decls.append("// The scene's camera (what the view is with the mouse untouched).")
    for name in ("sdc_home_eye", "sdc_home_target", "sdc_home_up", "sdc_home_right",
                 "sdc_home_cam_up", "sdc_home_forward"):
        decls.append(f"const vec3 {name} = {value('vec3', constants[name])};")
    decls.append(f"const float sdc_tan_half_fov = "
                 f"{value('float', constants['sdc_tan_half_fov'])};")
    decls.append("// The mouse's orbit (sdfc.glsl.export.ORBIT_LIMIT, ORBIT_TURN, ORBIT_TILT).")
    for name in ("sdc_orbit_limit", "sdc_orbit_turn", "sdc_orbit_tilt"):
        decls.append(f"const float {name} = {value('float', constants[name])};")
    return "\n".join([preamble, _light_defs(lights), "\n".join(decls) + "\n",
                      "\n".join(variables) + "\n",
                      tracer_code(program, lights, True, notes, structure, "shadertoy"),
                      shader_file("shadertoy.frag")])


def vertex(target: str = "glsl") -> str:
    """The full-screen vertex shader that goes with ``fragment``."""
    _check_target(target)
    return HEADERS[target] + VERTEX_MAIN


def points_vertex(program: Program, target: str = "glsl", inline: bool = False) -> str:
    """A vertex shader that writes ``sdc_scene(sdc_point)`` to ``sdc_value``
    (read back with transform feedback); ``inline`` bakes the numbers in."""
    _check_target(target)
    return "\n".join([HEADERS[target], scene_code(program, inline, bound=False), POINTS_MAIN])


def distance_fragment(program: Program, target: str = "glsl", inline: bool = False) -> str:
    """A fragment shader that writes ``sdc_dist`` (the distance-only variant of
    the scene) at the point in ``sdc_points`` under each fragment, for
    ``vertex()``'s full-screen triangle; ``inline`` bakes the numbers in."""
    _check_target(target)
    return "\n".join([HEADERS[target], scene_code(program, inline, bound=False, dist=True),
                      DISTANCE_MAIN])


def blocks_fragment(program: Program, inline: bool = False) -> str:
    """A fragment shader that writes ``sdc_dist`` at the samples of blocks of
    a grid (see ``BLOCKS_MAIN``), for ``vertex()``'s full-screen triangle."""
    return "\n".join([HEADERS["glsl"], scene_code(program, inline, bound=False, dist=True),
                      BLOCKS_MAIN])


def _check_target(target: str) -> None:
    if target not in TARGETS:
        raise ValueError(f"unknown target {target!r}; expected one of {', '.join(TARGETS)}")
