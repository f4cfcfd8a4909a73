"""Stage ``run``: the only module that talks to OpenGL (through moderngl).

It creates a headless EGL context (no window system: Mesa llvmpipe on a plain
machine, the vendor driver on a GPU), compiles programs (cached by source, so
frames that differ only in numbers reuse one program), sets the uniforms from
``interface.frame_uniforms`` and reads the images back.

Environment: ``SDFC_DEVICE`` picks the EGL device index on machines with
several GPUs; ``SDFC_LIBEGL`` / ``SDFC_LIBGL`` name the libraries to load;
glcontext's own ``GLCONTEXT_*`` variables, where set, are honoured (see
``context``).
"""

from __future__ import annotations

import hashlib
import os
import sys
import weakref
from collections import OrderedDict
from collections.abc import Callable

import moderngl
import numpy as np

from ..compiler.accel import TEX_WIDTH
from ..compiler.interface import (
    Frame,
    frame_modes,
    frame_uniforms,
    images,
    subpixel_offsets,
    supersample,
    wants_curvature,
)
from ..compiler.linearize import Program
from ..core import lazy
from ..core.errors import GLContextError, ShaderError
from ..frontend.settings import RenderSettings
from ..glsl import codegen as glsl

INSTALL_HINT = ("install Mesa's EGL (Debian/Ubuntu: apt-get install libegl1 libegl-mesa0 "
                "libgl1-mesa-dri) or your GPU vendor's driver")

_contexts: dict[int | None, moderngl.Context] = {}
glcontext_egl = lazy.module("glcontext.egl")  # where it fails to load: exit 3, as any EGL failure
# The EGL and GL libraries' sonames on Linux (what find_library gives there).
DEFAULT_LIBRARIES = {"libegl": "libEGL.so.1", "libgl": "libGL.so.1"}
_programs: dict[bytes, moderngl.Program] = {}


def context(device: int | None = None) -> moderngl.Context:
    """The process's EGL context for ``device`` (default: $SDFC_DEVICE or the
    driver's default), created on first use."""
    if device is None and os.environ.get("SDFC_DEVICE", "").strip():
        try:
            device = int(os.environ["SDFC_DEVICE"])
        except ValueError:
            raise GLContextError(f"SDFC_DEVICE must be an integer, got "
                                 f"{os.environ['SDFC_DEVICE']!r}") from None
    if device in _contexts:
        return _contexts[device]
    given = {key: os.environ[env] for env, key in (("SDFC_LIBEGL", "libegl"),
                                                    ("SDFC_LIBGL", "libgl"))
             if os.environ.get(env)}
    # First the libraries by the names the loader knows them by (glvnd's and
    # Mesa's alike), to glcontext's EGL backend itself: its Python wrapper
    # imports ctypes.util and, for a library left unnamed, runs ldconfig twice
    # through find_library (some 10 ms of every command).  Then, where those do
    # not load or glcontext's own variables are set, as glcontext finds them.
    tries = [given]
    if sys.platform.startswith("linux") and len(given) < len(DEFAULT_LIBRARIES) \
            and not any(k.startswith("GLCONTEXT_") for k in os.environ):
        tries.insert(0, {**DEFAULT_LIBRARIES, **given})
    for k, names in enumerate(tries):
        try:
            ctx = _create(device, names, direct=k + 1 < len(tries))
            break
        except Exception as exc:  # moderngl raises plain Exceptions for loader failures
            if k + 1 < len(tries):
                continue
            detail = str(exc).strip().splitlines()[0] if str(exc).strip() \
                else type(exc).__name__
            raise GLContextError(f"no usable OpenGL 3.3 context through EGL ({detail}); "
                                 f"{INSTALL_HINT}") from None
    _contexts[device] = ctx
    return ctx


def _create(device: int | None, names: dict[str, str], direct: bool) -> moderngl.Context:
    """A standalone OpenGL 3.3 context on EGL ``device`` from the libraries
    ``names``: ``direct``, made by glcontext's EGL backend and handed to
    moderngl; else by moderngl through glcontext's wrapper."""
    options = {"device_index": device} if device is not None else {}
    if direct:
        egl = glcontext_egl.create_context(mode="standalone", glversion=330, **names,
                                           **options)
        return moderngl.create_standalone_context(require=330, context=egl)
    return moderngl.create_standalone_context(require=330, backend="egl", **names, **options)


def info(device: int | None = None) -> dict[str, str]:
    """Vendor, renderer and version strings of the context."""
    ctx = context(device)
    return {k: str(ctx.info.get(f"GL_{k.upper()}", "")) for k in ("vendor", "renderer",
                                                                    "version")}


def program(vertex: str, fragment: str | None = None, varyings: tuple[str, ...] = (),
            ctx: moderngl.Context | None = None) -> moderngl.Program:
    """A linked program for these sources, compiled once per process."""
    ctx = ctx or context()
    key = hashlib.sha256(f"{id(ctx)}\0{vertex}\0{fragment}\0{varyings}".encode()).digest()
    if key not in _programs:
        try:
            _programs[key] = ctx.program(vertex_shader=vertex, fragment_shader=fragment,
                                         varyings=list(varyings))
        except moderngl.Error as exc:
            raise ShaderError(f"the GL driver rejected a generated shader: {exc}") from None
    return _programs[key]


def program_count() -> int:
    """Programs compiled and linked by this process so far (one per distinct source
    and context): frames that differ only in numbers add none."""
    return len(_programs)


def _set_uniforms(prog: moderngl.Program, values: dict[str, object]) -> None:
    for name, value in values.items():
        if name not in prog:  # optimised away by the driver
            continue
        if isinstance(value, np.ndarray):
            uniform = prog[name]
            data = np.ascontiguousarray(value, dtype=np.float32)
            if data.ndim > 1 and len(data) > uniform.array_length:
                # Drivers drop the tail of an array no code reads.
                data = data[:uniform.array_length]
            uniform.write(data.tobytes())
        else:
            prog[name].value = value


# Acceleration tables on the GPU, by context and content (shape and a hash of
# the bytes): two scenes with the same numbers share a texture, and a table
# never stands for another one that happened to live at the same address.
# The least recently used textures beyond TABLE_CACHE are released.
TABLE_CACHE = 8
_tables: OrderedDict[tuple[int, tuple[int, ...], bytes], moderngl.Texture] = OrderedDict()


# A program's table hashed once per program (a Program is never changed): a mesh
# binds its program's table at each of some hundred draws, and hashing a
# picture's 3 MB cost as much as a draw.
_digests: dict[int, tuple[weakref.ref, bytes]] = {}


def _digest(owner: Program, data: np.ndarray) -> bytes:
    hit = _digests.get(id(owner))
    if hit is not None and hit[0]() is owner:
        return hit[1]
    digest = hashlib.sha256(memoryview(data).cast("B")).digest()
    key = id(owner)
    _digests[key] = (weakref.ref(owner, lambda _, key=key: _digests.pop(key, None)), digest)
    return digest


def _table_texture(ctx: moderngl.Context, prog_ir: Program) -> moderngl.Texture:
    """The texture of ``prog_ir``'s table."""
    data = np.ascontiguousarray(prog_ir.table, dtype=np.float32)
    # Hashed and uploaded from the array's own memory: a copy of a large table
    # (260 MB at 10,000 children) cost as much as the hash.
    key = (id(ctx), data.shape, _digest(prog_ir, data))
    if key in _tables:
        _tables.move_to_end(key)
        return _tables[key]
    rows, width, _ = data.shape
    tex = ctx.texture((width, rows), 4, data, dtype="f4")
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    _tables[key] = tex
    while len(_tables) > TABLE_CACHE:
        _, old = _tables.popitem(last=False)
        old.release()
    return tex


def table_textures() -> int:
    """Acceleration-table textures this process holds on the GPU now."""
    return len(_tables)


def _bind_table(ctx: moderngl.Context, prog: moderngl.Program, prog_ir: Program) -> None:
    """Upload the program's acceleration table (once per content) and bind it to
    unit 0."""
    if prog_ir.table is None or "sdc_table" not in prog:
        return
    _table_texture(ctx, prog_ir).use(0)
    prog["sdc_table"].value = 0


_point_programs: dict[tuple, tuple[weakref.ref, moderngl.Program]] = {}


def _points_program(prog_ir: Program, kind: str, inline: bool) -> moderngl.Program:
    """The linked program of ``evaluate`` or ``distance`` for ``prog_ir``, its
    GLSL written once per program (a mesh evaluates many batches: writing and
    hashing the source took a millisecond a batch), with the scene's numbers
    and table bound.  A Program holds arrays, so the cache goes by id, checked
    by a weak reference."""
    ctx = context()
    key = (id(prog_ir), kind, inline, id(ctx))
    hit = _point_programs.get(key)
    if hit is not None and hit[0]() is prog_ir:
        prog = hit[1]
    else:
        if kind == "distance":
            prog = program(glsl.vertex(), glsl.distance_fragment(prog_ir, inline=inline))
        elif kind == "blocks":
            prog = program(glsl.vertex(), glsl.blocks_fragment(prog_ir, inline=inline))
        else:
            prog = program(glsl.points_vertex(prog_ir, inline=inline), varyings=("sdc_value",))
        gone = weakref.ref(prog_ir, lambda _, key=key: _point_programs.pop(key, None))
        _point_programs[key] = (gone, prog)
    # Set at every call: programs of the same source share one linked program.
    if prog_ir.slots and not inline:
        _set_uniforms(prog, {"sdc_p": prog_ir.values.astype(np.float32)})
    _bind_table(ctx, prog, prog_ir)
    return prog


def evaluate(prog_ir: Program, points: np.ndarray, inline: bool = False) -> np.ndarray:
    """Distance and colour at each point, computed by the generated GLSL (with
    ``inline``, the GLSL with the numbers baked in, as the exports write it)."""
    ctx = context()
    prog = _points_program(prog_ir, "evaluate", inline)
    pts = np.ascontiguousarray(points, dtype=np.float32)
    # A surfaceless context has no default framebuffer, and without a complete
    # one bound some drivers (Mesa) skip the draw, transform feedback included.
    _scratch_framebuffer(ctx).use()
    # The points go up and the values come back without intermediate bytes
    # objects (two copies of the data fewer).
    src = ctx.buffer(pts)
    dst = ctx.buffer(reserve=max(len(pts), 1) * 16)
    vao = ctx.vertex_array(prog, [(src, "3f", "sdc_point")])
    try:
        vao.transform(dst, mode=moderngl.POINTS, vertices=len(pts))
        out = np.empty((len(pts), 4), np.float32)
        dst.read_into(out, size=out.nbytes)
    finally:
        vao.release()
        src.release()
        dst.release()
    return out


# Points per row of a distance() draw: TEX_WIDTH, the row of every data
# texture; and rows at most per draw (4M points: 64 MiB of positions; every
# driver takes textures of 4,096 texels a side).
POINT_ROWS = 4096


def _data_rows(rows: int) -> int:
    """The height of a data texture of ``rows`` rows: never a power of two (a
    row or two more where it would be), so that every draw of a program finds
    its textures in one state.  llvmpipe compiles a variant of a fragment
    shader for each state of its textures, a power-of-two side or not among it
    (a quarter of a second each for a mesh's program with Mesa's shader cache
    cold)."""
    while rows & (rows - 1) == 0:  # 1, 2, 4, 8...
        rows += 1
    return rows


def distance(prog_ir: Program, points: np.ndarray, inline: bool = False) -> np.ndarray:
    """The distance at each point (float32), computed by the scene's
    distance-only GLSL (with ``inline``, its numbers baked in).  One fragment
    per point, its position read from a float texture: every rasterizer
    thread takes part, where the transform feedback of ``evaluate`` runs its
    vertex shader on one thread in llvmpipe (900,000 points: 37 ms there)."""
    ctx = context()
    prog = _points_program(prog_ir, "distance", inline)
    if "sdc_points" in prog:
        prog["sdc_points"].value = 1
    pts = np.ascontiguousarray(points, dtype=np.float32).reshape(-1, 3)
    out = np.empty(len(pts), np.float32)
    step = TEX_WIDTH * POINT_ROWS
    for start in range(0, len(pts), step):
        chunk = pts[start:start + step]
        rows, tail = divmod(len(chunk), TEX_WIDTH)
        tex = ctx.texture((TEX_WIDTH, _data_rows(rows + (tail > 0))), 3, dtype="f4")
        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        # The whole rows straight from the points, the last one padded.
        if rows:
            tex.write(chunk[:rows * TEX_WIDTH], viewport=(0, 0, TEX_WIDTH, rows))
        if tail:
            last = np.zeros((TEX_WIDTH, 3), np.float32)
            last[:tail] = chunk[rows * TEX_WIDTH:]
            tex.write(last, viewport=(0, rows, TEX_WIDTH, 1))
        try:
            out[start:start + len(chunk)] = _draw_rows(ctx, prog, tex, rows + (tail > 0))[
                :len(chunk)]
        finally:
            tex.release()
    return out


def _draw_rows(ctx: moderngl.Context, prog: moderngl.Program, source: moderngl.Texture,
               rows: int) -> np.ndarray:
    """One fragment per texel of a TEX_WIDTH x ``rows`` float image, with
    ``source`` on texture unit 1: the values ``prog`` writes, row by row."""
    target = ctx.renderbuffer((TEX_WIDTH, rows), 1, dtype="f4")
    fbo = ctx.framebuffer(color_attachments=[target])
    vao = ctx.vertex_array(prog, [])
    try:
        source.use(1)
        fbo.use()
        ctx.viewport = (0, 0, TEX_WIDTH, rows)
        ctx.scissor = None
        # A blend that keeps each fragment's bits (its value plus the target's
        # -0.0: x + -0.0 is x for every float x, -0.0 and NaN among them)
        # makes the draw not "opaque" to llvmpipe, which then compiles
        # one variant of the program's code instead of two (the second for
        # whole blocks of pixels): with Mesa's shader cache off the blocks
        # program of fogleman/sdf's README example compiled in 75-80 ms
        # instead of 100-115, for some 1.5 ns more a point in the draw (6 ms
        # of 100 for 4M points of that scene).  Other drivers draw the same
        # values.
        fbo.clear(-0.0)
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        try:
            vao.render(moderngl.TRIANGLES, vertices=3)
        finally:
            ctx.disable(moderngl.BLEND)
        values = np.empty(rows * TEX_WIDTH, np.float32)
        fbo.read_into(values, components=1, dtype="f4")
        return values
    finally:
        vao.release()
        fbo.release()
        target.release()



def block_distance(prog_ir: Program, origins: np.ndarray, coords: list[np.ndarray],
                   bits: int, out: np.ndarray | None = None,
                   samples: np.ndarray | None = None,
                   clip: list[np.ndarray] | None = None) -> np.ndarray:
    """The distance at every sample of blocks of side s = 2^bits of a grid,
    computed by the scene's distance-only GLSL: ``origins`` (n, 3) the blocks'
    first samples as indices into the per-axis float32 ``coords``, the result
    (n * s^3,) in block order and C order within a block (``out``, if given,
    filled).  With ``samples`` (sorted flat indices into those n * s^3), only
    those, in their order.  The points are made on the GPU from the tables,
    one fragment per sample: the same float32 points as coords[a][origin +
    offset], without their positions built and uploaded.  With ``clip`` (per
    axis, |coords - centre| - half size of a box, float32), each value is
    max(distance, the box's exact distance) (a mesh's clip, see mesh.grid)."""
    ctx = context()
    prog = _points_program(prog_ir, "blocks", False)
    per_block = 1 << (3 * bits)
    wanted = None if samples is None else np.asarray(samples, np.int64)
    count = len(origins) * per_block if wanted is None else len(wanted)
    out = np.empty(count, np.float32) if out is None else out
    if count == 0:
        return out
    rows = -(-max(len(c) for c in coords) // TEX_WIDTH)
    table = np.zeros((3 * rows, TEX_WIDTH, 2), np.float32)
    for a, c in enumerate(coords):
        table[a * rows:(a + 1) * rows].reshape(-1, 2)[:len(c), 0] = c
        if clip is not None:
            table[a * rows:(a + 1) * rows].reshape(-1, 2)[:len(c), 1] = clip[a][:len(c)]
    coord_tex = ctx.texture((TEX_WIDTH, 3 * rows), 2, table, dtype="f4")
    coord_tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    for name, value in (("sdc_blocks", 1), ("sdc_coords", 2), ("sdc_samples", 3),
                        ("sdc_indexed", wanted is not None),
                        ("sdc_clipped", clip is not None), ("sdc_row", TEX_WIDTH),
                        ("sdc_block_bits", bits), ("sdc_coord_rows", rows)):
        if name in prog:
            prog[name].value = value
    try:
        coord_tex.use(2)
        for done, first, last, local in _block_draws(len(origins), per_block, wanted):
            texs = [_int_texture(ctx, origins[first:last], 3)]
            # Unit 3 holds a texture of the one state in every draw (see _data_rows).
            texs.append(_int_texture(ctx, np.zeros(1, np.int32) if local is None else local, 1))
            texs[1].use(3)
            try:
                size = (last - first) * per_block if local is None else len(local)
                out[done:done + size] = _draw_rows(ctx, prog, texs[0], -(-size // TEX_WIDTH))[
                    :size]
            finally:
                for tex in texs:
                    tex.release()
    finally:
        coord_tex.release()
    return out


def _block_draws(n: int, per_block: int, wanted: np.ndarray | None):
    """The draws of block_distance: (first output, first block, end block, the
    samples' indices from the first block's or None for all), each at most
    TEX_WIDTH * POINT_ROWS samples of at most as many samples' worth of blocks."""
    step = max(1, TEX_WIDTH * POINT_ROWS // per_block)
    if wanted is None:
        for first in range(0, n, step):
            yield first * per_block, first, min(n, first + step), None
        return
    start = 0
    while start < len(wanted):
        first = int(wanted[start]) // per_block
        stop = min(start + TEX_WIDTH * POINT_ROWS,
                   int(np.searchsorted(wanted, (first + step) * per_block)))
        last = int(wanted[stop - 1]) // per_block + 1
        yield start, first, last, (wanted[start:stop] - first * per_block).astype(np.int32)
        start = stop


def _int_texture(ctx: moderngl.Context, data: np.ndarray, components: int) -> moderngl.Texture:
    """Integers in texels (components each), TEX_WIDTH a row, the last row padded."""
    flat = np.ascontiguousarray(data, np.int32).reshape(-1, components)
    rows = _data_rows(max(1, -(-len(flat) // TEX_WIDTH)))
    padded = np.zeros((rows * TEX_WIDTH, components), np.int32)
    padded[:len(flat)] = flat
    tex = ctx.texture((TEX_WIDTH, rows), components, padded, dtype="i4")
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    return tex


_scratch: dict[int, moderngl.Framebuffer] = {}


def _scratch_framebuffer(ctx: moderngl.Context) -> moderngl.Framebuffer:
    if id(ctx) not in _scratch:
        _scratch[id(ctx)] = ctx.simple_framebuffer((1, 1), components=4)
    return _scratch[id(ctx)]


def render_sources(scene: Frame, opts: RenderSettings, curvature: bool = False,
                   structure: str | None = None) -> tuple[str, str]:
    """The vertex and fragment shaders ``render`` draws ``scene`` with."""
    return glsl.vertex(), glsl.fragment(scene.program, len(scene.lights),
                                        frame_modes(opts, curvature), structure=structure)


def render(scene: Frame, opts: RenderSettings,
           progress: Callable[[int, int], None] | None = None, curvature: bool = False,
           offset: tuple[float, float] | None = None,
           structure: str | None = None, geometry: bool = True) -> dict[str, np.ndarray]:
    """Trace ``scene`` on the GPU; see ``Scene.render`` for the result.

    ``opts.samples`` passes of one program, each with its sub-pixel offset
    uniform (see ``interface.supersample``), or with ``offset`` the one pass
    with the rays moved by that many pixels; ``curvature`` adds the mean and
    Gaussian curvature at the hits.  ``progress(rows done, rows)`` counts the
    rows of every pass.  ``structure`` forces the tracer's structure
    (``glsl.STRUCTURES``; default: chosen by the scene function's size).
    ``geometry`` False leaves ``depth``, ``normal`` and ``t`` out of the
    result, unread: what a caller that writes the colour needs."""
    prog = program(*render_sources(scene, opts, curvature, structure))
    if offset is not None:
        return _trace(prog, scene, opts, curvature, offset, progress, 0, opts.height,
                      geometry)
    passes = 1 + (len(subpixel_offsets(opts.samples)) if opts.samples > 1 else 0)
    done = [0]

    def trace(off: tuple[float, float], wanted: bool) -> dict[str, np.ndarray]:
        image = _trace(prog, scene, opts, curvature, off, progress, done[0] * opts.height,
                       passes * opts.height, geometry and wanted)
        done[0] += 1
        return image

    return supersample(trace, opts)


def _trace(prog: moderngl.Program, scene: Frame, opts: RenderSettings, curvature: bool,
           offset: tuple[float, float], progress: Callable[[int, int], None] | None,
           rows_before: int, rows: int, geometry: bool = True) -> dict[str, np.ndarray]:
    """One pass of the tracer over the whole image (the geometry layer read
    back only with ``geometry``)."""
    ctx = context()
    _set_uniforms(prog, frame_uniforms(scene, opts, curvature, offset))
    _bind_table(ctx, prog, scene.program)
    w, h = opts.width, opts.height
    textures = [ctx.texture((w, h), 4, dtype="f4") for _ in range(3)]
    fbo = ctx.framebuffer(color_attachments=textures)
    vao = ctx.vertex_array(prog, [])
    try:
        fbo.use()
        ctx.viewport = (0, 0, w, h)
        # Draw in bands so one draw call stays short (GPU watchdogs) and the
        # caller can show progress on big frames.
        band = max(1, min(h, 65536 // max(w, 1)))
        ctx.scissor = None
        for y0 in range(0, h, band):
            ctx.scissor = (0, y0, w, min(band, h - y0))
            vao.render(moderngl.TRIANGLES, vertices=3)
            ctx.finish()
            if progress:
                progress(rows_before + min(y0 + band, h), rows)
        ctx.scissor = None
        layers = [np.frombuffer(fbo.read(components=4, attachment=i, dtype="f4"),
                                dtype=np.float32).reshape(h, w, 4)[::-1]
                  if geometry or i != 1 else None for i in range(3)]
    finally:
        vao.release()
        fbo.release()
        for t in textures:
            t.release()
    return images(*layers, curvature=wants_curvature(opts, curvature))
