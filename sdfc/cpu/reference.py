"""Stage ``reference``: the numpy interpreter of the SSA program and the same
tracing loop as ``shaders/trace.frag``, phase by phase over all pixels.

``evaluate`` runs the lowered program (the lines the GPU runs), in float32 to
compare with the GPU or float64 to compare with ``eval_tree``, which walks the
original tree straight from the operation table (no lowering): the two
agreeing is what tests ``lower`` and ``linearize``.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable

import numpy as np

from ..compiler.interface import Frame, frame_uniforms, images, supersample, wants_curvature
from ..compiler.lower import clip_info, clip_value, clips, lowered_nodes
from ..core import ops, shading, threads
from ..core.formulas import Helper, program_data, split_data
from ..core.helpers import HELPERS
from ..core.ir import Function, Program, axes_indices
from ..core.nodes import Node, build
from ..frontend.sceneio import deep_recursion
from ..frontend.settings import SHADINGS, TRACERS, RenderSettings
from . import accel_numpy

SHADOW_REACH = np.float32(shading.SHADOW_REACH)
RELAX_STEPS = np.float32(shading.RELAX_LIMIT / shading.RELAX_GRAIN)
RELAX_GRAIN = np.float32(shading.RELAX_GRAIN)


# ------------------------------------------------------------ field evaluation

def evaluate(program: Program, points: np.ndarray) -> np.ndarray:
    """(N, 4) distance and colour at ``points``, in the points' dtype."""
    return _blocks(_plan(program, points.dtype).scene, points)


def _callees(program: Program) -> dict:
    """What a line may call by name: functions and accelerated groups."""
    return {**{f.name: f for f in program.functions + program.bound},
            **{g.name: g for g in program.groups}}


def local_bound(program: Program, start: np.ndarray, direction: np.ndarray,
                length: np.ndarray) -> np.ndarray:
    """(N,) local Lipschitz bound of the field along start + u direction,
    0 <= u <= length (``sdc_bound``), in the dtype of ``start``."""
    dtype = start.dtype
    return _blocks(_plan(program, dtype).bound, start, np.asarray(direction, dtype),
                   np.asarray(length, dtype))


# Every line is elementwise over the points, so a large input is evaluated in
# blocks of BLOCK rows: each block's temporaries stay in the CPU caches, and the
# (N, 3) @ (3, 3) products of the affine lines stay under OpenBLAS's threading
# threshold (its threads, spinning on a busy machine, made one such product
# cost 100x its single-threaded time).  A block never has one row: numpy
# computes a one-row product by another BLAS routine, with other roundings.
BLOCK = 16384


def _blocks(run, *inputs: np.ndarray) -> np.ndarray:
    """``run(*inputs)`` block by block; the inputs with a row per point are cut,
    the others (a shared direction, a scalar) passed whole."""
    n = len(inputs[0])
    if n <= BLOCK:
        with deep_recursion():  # calls nest as deep as the scene's functions
            return run(*inputs)
    cuts = np.linspace(0, n, -(-n // BLOCK) + 1).astype(np.int64)  # blocks of >= BLOCK / 2
    per_point = [x.ndim > 0 and len(x) == n for x in inputs]
    spans = list(zip(cuts[:-1].tolist(), cuts[1:].tolist(), strict=True))

    def block(span: tuple[int, int]) -> np.ndarray:
        a, b = span
        return run(*(x[a:b] if cut else x for x, cut in zip(inputs, per_point, strict=True)))

    with deep_recursion():
        first = block(spans[0])
        out = np.empty((n,) + first.shape[1:], first.dtype)
        out[:spans[0][1]] = first
        parts = threads.parallel_map(block, spans[1:])
        for (a, b), r in zip(spans[1:], parts, strict=True):
            out[a:b] = r
    return out


class _Plan:
    """A program made ready to run in one dtype: per line, the callable and its
    numbers already converted, so a call re-plans nothing (see ``_plan``)."""

    def __init__(self, program: Program, dtype: np.dtype) -> None:
        self.dtype = dtype
        self.values = program.values
        self.callees = _callees(program)
        self.bodies: dict[str, Callable[..., np.ndarray]] = {}
        self.scene = self._function(program.functions[-1])
        self.bound = self._function(program.bound[-1])

    def _function(self, fn: Function) -> Callable[..., np.ndarray]:
        if fn.name in self.bodies:
            return self.bodies[fn.name]
        dtype = self.dtype
        steps = tuple(self._line(line) for line in fn.lines if line.op != "input")
        n_inputs = len(fn.lines) - len(steps)
        result = fn.result

        def run(*inputs: np.ndarray) -> np.ndarray:
            vals: dict[int, np.ndarray] = dict(enumerate(inputs[:n_inputs]))
            with np.errstate(all="ignore"):  # as the GPU: no floating-point exceptions
                for dst, call, args, consts, wrap in steps:
                    out = call(*[vals[i] for i in args], *consts)
                    if wrap is not None:
                        out = wrap(np.asarray(out, dtype))
                    vals[dst] = np.asarray(out, dtype)
            return vals[result]

        self.bodies[fn.name] = run
        return run

    def _line(self, line) -> tuple:
        dtype = self.dtype
        # An array's slot comes in as the index of its first vec4 (sdc_data).
        consts = tuple(dtype.type(s.index) if s.count else np.asarray(s.value, dtype)
                       if s.width > 1 else dtype.type(s.value[0]) for s in line.slots)
        wrap = _bound(HELPERS[line.wrap], 1, (), dtype) if line.wrap else None
        if line.op == "call":
            call = self._function(self.callees[line.callee])
        elif line.op == "group_bound":
            group = self.callees[line.callee]

            def call(*args, group=group):
                return accel_numpy.evaluate_blend_bound(group, *args, HELPERS)
        elif line.op == "group":
            group = self.callees[line.callee]

            def call(p, group=group):
                return accel_numpy.evaluate(group, p, HELPERS)
        elif line.op == "translate":
            call, consts, wrap = _RowVector(consts[0]).subtract_from, (), None
        elif line.op == "permute":
            def call(p, axes=line.axes):
                return permute_points(p, axes)
        elif line.helper == "sdc_affine" and not wrap:
            call, consts = _Affine.of(consts, dtype), ()
        else:
            call = _bound(HELPERS[line.helper], len(line.args), consts, dtype)
            if any(s.count for s in line.slots):  # it reads the arrays' numbers
                call = _with_data(call, self.values.astype(dtype))
        return line.dst, call, line.args, consts, wrap


def _with_data(call: Callable, values: np.ndarray) -> Callable:
    """``call`` reading ``values`` as the program's numbers (formulas.program_data)."""
    def run(*args):
        with program_data(values):
            return call(*args)
    return run


def _bound(helper: Callable, n_points: int, numbers: tuple, dtype: np.dtype) -> Callable:
    """A line's helper made ready for its arguments: per point values, then the
    line's numbers (a helper put in place by a test is taken as it is)."""
    if isinstance(helper, Helper):
        return helper.bound((True,) * n_points + (False,) * len(numbers), dtype, numbers)
    return helper


def permute_points(p, axes: str):
    """(N, 3) points (or duals of them) with their coordinates taken by the
    signed ``axes`` (``ir.signed_axes``), as a permute line's GLSL takes them:
    a negation by -1, which is exact."""
    index, sign = axes_indices(axes)
    q = p[:, index]
    return q * np.asarray(sign, dtype=p.dtype) if "-" in axes else q


class _RowVector:
    """(N, k) points +- one k-vector.  numpy broadcasts a (k,) operand with an
    inner loop of k elements per row, ~6x slower than a flat loop: the vector
    is tiled once (grown on demand) and the rows handled as one flat array.
    Each element is the same single operation, so the same bits."""

    def __init__(self, v: np.ndarray) -> None:
        self.v = v
        self.tiled = np.tile(v, 1024)

    def _flat(self, p: np.ndarray) -> np.ndarray | None:
        k = len(self.v)
        if p.ndim != 2 or p.shape[1] != k or p.dtype != self.v.dtype or not p.flags.c_contiguous:
            return None
        if len(self.tiled) < p.size:
            self.tiled = np.tile(self.v, len(p))
        return self.tiled[:p.size]

    def subtract_from(self, p: np.ndarray) -> np.ndarray:
        t = self._flat(p)
        return p - self.v if t is None else (p.reshape(-1) - t).reshape(p.shape)

    def add_to(self, p: np.ndarray) -> np.ndarray:
        t = self._flat(p)
        return p + self.v if t is None else (p.reshape(-1) + t).reshape(p.shape)


class _Affine:
    """sdc_affine as one matrix product (BLAS) plus the offset added by
    _RowVector: the fused transforms' point, by the same product in the planned
    and the plain interpreter."""

    def __init__(self, matrix: np.ndarray, offset: _RowVector) -> None:
        self.matrix, self.offset = matrix, offset

    @classmethod
    def of(cls, rows: list, dtype: np.dtype) -> _Affine:
        stacked = np.stack(rows).astype(dtype)
        return cls(stacked[:, :3].T, _RowVector(stacked[:, 3]))

    def __call__(self, p: np.ndarray) -> np.ndarray:
        return self.offset.add_to(p @ self.matrix)


_plans: dict[tuple[int, str], tuple[weakref.ref, _Plan]] = {}


def _plan(program: Program, dtype: np.dtype) -> _Plan:
    """The program's plan for ``dtype``, made once per program (a Program holds
    arrays, so it is not hashable: the cache goes by id, checked by a weak
    reference, and an entry leaves with its program)."""
    dtype = np.dtype(dtype)
    key = (id(program), dtype.str)
    hit = _plans.get(key)
    if hit is not None and hit[0]() is program:
        return hit[1]
    with deep_recursion():
        plan = _Plan(program, dtype)
    _plans[key] = (weakref.ref(program, lambda _, key=key: _plans.pop(key, None)), plan)
    return plan


def _run(fns: dict[str, Function], fn: Function, *inputs: np.ndarray) -> np.ndarray:
    """One function of the program, line by line, re-planned at each call: the
    plain interpreter the planned, blockwise ``evaluate`` must equal."""
    dtype = inputs[0].dtype
    vals: dict[int, np.ndarray] = dict(enumerate(inputs))
    for line in fn.lines[len(inputs):]:
        args = [vals[i] for i in line.args]
        consts = [dtype.type(s.index) if s.count else np.asarray(s.value, dtype)
                  if s.width > 1 else dtype.type(s.value[0]) for s in line.slots]
        if line.op == "call":
            out = _run(fns, fns[line.callee], *args)
        elif line.op == "group_bound":
            out = accel_numpy.evaluate_blend_bound(fns[line.callee], *args, HELPERS)
        elif line.op == "group":
            out = accel_numpy.evaluate(fns[line.callee], args[0], HELPERS)
        elif line.op == "translate":
            out = args[0] - consts[0]
        elif line.op == "permute":
            out = permute_points(args[0], line.axes)
        elif line.helper == "sdc_affine" and not line.wrap:
            out = _Affine.of(consts, dtype)(args[0])
        else:
            out = HELPERS[line.helper](*args, *consts)
            if line.wrap:
                out = HELPERS[line.wrap](np.asarray(out, dtype))
        vals[line.dst] = np.asarray(out, dtype)
    return vals[fn.result]


def evaluate_plain(program: Program, points: np.ndarray) -> np.ndarray:
    """``evaluate`` by the plain interpreter, all points at once (for tests)."""
    with deep_recursion(), program_data(program.values.astype(points.dtype)):
        return _run(_callees(program), program.functions[-1], points)


def eval_tree(root: Node, points: np.ndarray, posts: bool = True) -> np.ndarray:
    """(N, 4) field of the tree as written, float64, straight from the table: no
    fusion, no deduplication, each node's own row (the numbers a row derives
    from its children's bounds come from the compiler's annotations).  With
    ``posts`` False the warps' second helpers are left out: each warp's value is
    its child's at the warped point, whose sign is an inside test independent
    of the bounding rules."""
    info = lowered_nodes(root)
    work: list[tuple[Node, np.ndarray, bool]] = [(root, np.asarray(points, np.float64), False)]
    results: list[np.ndarray] = []
    while work:
        node, p, expanded = work.pop()
        spec, params = node.spec, node.param_dict()
        kids_info = [info[c.digest] for c in node.children]
        clipped = posts and bool(kids_info) and clips(spec, kids_info[0])
        if clipped:  # the child clipped to its box (sdfc.compiler.lower)
            kids_info = [clip_info(kids_info[0])]
        args = () if spec.category == "transform" or spec.expand else \
            spec.shader_args(params, kids_info)
        if spec.expand is not None:
            d = eval_tree(build(spec.expand(params, node.children)), p, posts)
        elif spec.category == "primitive":
            args, data = split_data(args)  # an array argument (a polygon's vertices)
            with program_data(data):
                d = ops.leaf(spec.numpy(p, *args))
        elif spec.category == "field":
            d = spec.numpy(p, *args)
        elif not expanded:
            work.append((node, p, True))
            if spec.category == "transform":
                inv = np.linalg.inv(spec.affine(params))
                work.append((node.children[0], p @ inv[:3, :3].T + inv[:3, 3], False))
            elif spec.category == "warp":
                work.append((node.children[0], spec.numpy(p, *args), False))
            else:
                work.extend((c, p, False) for c in reversed(node.children))
            continue
        else:
            n = len(node.children)
            kids = results[len(results) - n:]
            del results[len(results) - n:]
            if clipped:
                kids[0] = clip_value(kids_info[0].bounds, spec.numpy(p, *args), kids[0])
            d = _combine(spec, params, p, args, kids, posts)
        if node.color is not None:
            d = HELPERS["sdc_paint"](d, np.asarray(node.color, d.dtype))
        results.append(d)
    return results[0]


def _combine(spec: ops.Op, params: dict, p: np.ndarray, args: tuple, kids: list,
             posts: bool = True) -> np.ndarray:
    """A node's value from its children's, in the tree walk."""
    if spec.category == "combinator":
        d = kids[0]
        for k in kids[1:]:
            d = spec.numpy(d, k, p, *args) if spec.point else spec.numpy(d, k, *args)
        return d
    if spec.category == "modifier":
        return spec.numpy(kids[0], p, *args)
    if spec.category == "blend":
        total = kids[0]
        for k in kids[1:]:
            total = HELPERS["sdc_field_add"](total, k)
        return ops.leaf(spec.numpy(total, *args))
    if spec.category == "warp":
        if spec.post is None or not posts:
            return kids[0]
        bound = spec.post.numpy(p, *args)
        return HELPERS[f"sdc_{spec.post.mode}_dist"](kids[0], bound)
    if spec.scales:
        sv = np.linalg.svd(spec.affine(params)[:3, :3], compute_uv=False)
        return HELPERS["sdc_scale_dist"](kids[0], sv[-1])
    return kids[0]


# ------------------------------------------------------------ tracing

def render(scene: Frame, opts: RenderSettings, curvature: bool = False,
           offset: tuple[float, float] | None = None) -> dict[str, np.ndarray]:
    """Trace ``scene`` in numpy (float32), mirroring shaders/trace.frag and the
    GL runner: ``opts.samples`` passes (see ``interface.supersample``), or
    the one pass with the rays moved by ``offset`` pixels; ``curvature`` adds
    the mean and Gaussian curvature at the hits."""
    if offset is not None:
        return _trace(scene, opts, curvature, offset)
    return supersample(lambda off, _: _trace(scene, opts, curvature, off), opts)


def _trace(scene: Frame, opts: RenderSettings, curvature: bool,
           offset: tuple[float, float]) -> dict[str, np.ndarray]:
    """One pass of shaders/trace.frag over every pixel."""
    u = frame_uniforms(scene, opts, curvature, offset)
    f32 = np.float32
    w, h = opts.width, opts.height
    scene_fn = _plan(scene.program, np.dtype(f32)).scene

    def field(q: np.ndarray) -> np.ndarray:
        return _blocks(scene_fn, q.astype(f32))

    def bound(q: np.ndarray, d: np.ndarray, length: np.ndarray) -> np.ndarray:
        return local_bound(scene.program, q.astype(f32), d, length)

    ys, xs = np.mgrid[0:h, 0:w].astype(f32)
    frag = np.stack([xs + f32(0.5), ys + f32(0.5)], -1).reshape(-1, 2) + u["sdc_subpixel"]
    res = u["sdc_resolution"]
    uv = (f32(2.0) * frag - res) / res[1]
    rd = u["sdc_cam_forward"] + uv[:, :1] * u["sdc_cam_right"] + uv[:, 1:] * u["sdc_cam_up"]
    rd = _normalize(rd)
    ro = u["sdc_cam_pos"]
    n = len(rd)
    eps, tmax, inv_l = u["sdc_epsilon"], u["sdc_max_distance"], u["sdc_inv_lipschitz"]

    # March (every tracer), then the normal taps and shading of the hits.
    t, steps, hit, surf = _march(field, bound, ro, rd, u)
    evals = steps.copy()

    # Normals: central differences, h = max(eps * t, 1e-4); the taps are hs
    # apart, sdc_hessian_step if that is larger (curvature).
    hits = np.flatnonzero(hit)
    pos = ro + rd[hits] * t[hits, None]
    hstep = np.maximum(eps * t[hits], f32(1e-4))
    hs = np.maximum(hstep, u["sdc_hessian_step"])
    grad = np.zeros((len(hits), 3), f32)
    fsum = np.zeros((len(hits), 3), f32)
    for k in range(6):
        tap = np.zeros(3, f32)
        tap[k // 2] = 1.0 if k % 2 == 0 else -1.0
        r = field(pos + tap * hs[:, None])
        grad[:, k // 2] += r[:, 0] if k % 2 == 0 else -r[:, 0]
        fsum[:, k // 2] += r[:, 0]
    evals[hits] += 6
    glen = np.sum(grad * grad, -1)
    nrm = np.where(glen[:, None] > 0, _normalize(grad), -rd[hits])
    hmean = np.zeros(n, f32)
    kgauss = np.zeros(n, f32)
    if u["sdc_curvature"]:
        mixed = np.zeros((len(hits), 3), f32)
        for k in range(12):
            r = field(pos + _mixed_tap(k) * hs[:, None])
            c = k % 4
            mixed[:, k // 4] += r[:, 0] if c in (0, 3) else -r[:, 0]
        evals[hits] += 12
        hmean[hits], kgauss[hits] = _curvature(grad, fsum, mixed, surf[hits, 0], hs)
    if u["sdc_shading"] == SHADINGS.index("curvature"):
        base = _curvature_color(hmean[hits], u["sdc_curvature_scale"])
    else:
        base = np.where(surf[hits, 1:2] < 0, u["sdc_default_color"], surf[hits, 1:])

    # Lights with soft shadows.
    lit = np.zeros((len(hits), 3), f32)
    n_lights = len(scene.lights)
    shadow_steps = u["sdc_shadow_steps"]
    spos = pos + nrm * (f32(2.0) * hstep[:, None])
    for k in range(n_lights):
        if shadow_steps > 0:
            shade, used = _shadow(field, bound, spos, k, u, eps, tmax, inv_l)
            evals[hits] += used
        else:
            shade = np.ones(len(hits), f32)
        lit += _light_term(u, k, pos, nrm, rd[hits], base, shade)

    # Ambient occlusion.
    ao = np.ones(len(hits), f32)
    samples = u["sdc_ao_samples"]
    if samples > 0:
        occ = np.zeros(len(hits), f32)
        weight = f32(1.0)  # AO_DECAY^k, a running product as in the shader
        for k in range(samples):
            hk = f32(shading.AO_START) + f32(shading.AO_SPAN) * f32(k) / f32(max(samples - 1, 1))
            r = field(pos + nrm * hk)
            occ += (hk - r[:, 0]) * weight
            weight = f32(weight * f32(shading.AO_DECAY))
        evals[hits] += samples
        ao = np.clip(f32(1.0) - f32(shading.AO_STRENGTH) * occ, 0, 1)

    color = (u["sdc_bg_bottom"] + (u["sdc_bg_top"] - u["sdc_bg_bottom"])
             * (f32(0.5) + f32(0.5) * rd[:, 1:2])).astype(f32)
    c = base * u["sdc_ambient"] * ao[:, None] + lit
    color[hits] = np.clip(c, 0, 1) ** f32(1.0 / shading.GAMMA)
    normal = np.zeros((n, 3), f32)
    normal[hits] = nrm

    def layer(a: np.ndarray) -> np.ndarray:
        return a.reshape(h, w, -1)[::-1]

    out_color = np.concatenate([color, hit[:, None].astype(f32)], -1)
    out_geom = np.concatenate([normal, t[:, None]], -1)
    out_stats = np.stack([steps, evals, hmean, kgauss], -1).astype(f32)
    return images(layer(out_color), layer(out_geom), layer(out_stats),
                  wants_curvature(opts, curvature))


def _mixed_tap(k: int) -> np.ndarray:
    """sdc_mixed_tap: the offset of mixed tap k of the Hessian (pair of axes
    k // 4: xy, xz, yz; signs k % 4: ++, +-, -+, --)."""
    m, c = divmod(k, 4)
    tap = np.zeros(3, np.float32)
    tap[1 if m == 2 else 0] = 1.0 if c < 2 else -1.0
    tap[1 if m == 0 else 2] = 1.0 if c % 2 == 0 else -1.0
    return tap


def _curvature(grad, fsum, mixed, f0, hs):
    """Mean and Gaussian curvature from the taps, as in shaders/trace.frag:
    g = grad / 2hs, the Hessian's diagonal (f+ + f- - 2 f0) / hs^2 and its
    mixed terms / 4hs^2, then K = g^T adj(Hf) g / |g|^4 and
    H = (|g|^2 tr(Hf) - g^T Hf g) / (2 |g|^3) (0 where g = 0)."""
    f32 = np.float32
    g = grad / (f32(2.0) * hs)[:, None]
    d = (fsum - f32(2.0) * f0[:, None]) / (hs * hs)[:, None]
    m = mixed / (f32(4.0) * hs * hs)[:, None]
    gx, gy, gz = g.T
    dx, dy, dz = d.T
    mx, my, mz = m.T
    n2 = gx * gx + gy * gy + gz * gz
    ghg = gx * gx * dx + gy * gy * dy + gz * gz * dz \
        + f32(2.0) * (gx * gy * mx + gx * gz * my + gy * gz * mz)
    axx = dy * dz - mz * mz
    ayy = dx * dz - my * my
    azz = dx * dy - mx * mx
    axy = my * mz - mx * dz
    axz = mx * mz - my * dy
    ayz = mx * my - dx * mz
    gag = gx * gx * axx + gy * gy * ayy + gz * gz * azz \
        + f32(2.0) * (gx * gy * axy + gx * gz * axz + gy * gz * ayz)
    ok = n2 > 0
    safe = np.where(ok, n2, f32(1.0))
    gauss = np.where(ok, gag / (safe * safe), f32(0.0))
    mean = np.where(ok, (safe * (dx + dy + dz) - ghg) / (f32(2.0) * safe * np.sqrt(safe)),
                    f32(0.0))
    return mean.astype(f32), gauss.astype(f32)


def _curvature_color(hmean: np.ndarray, scale: np.float32) -> np.ndarray:
    """sdc_curvature_color: the ramp of curvature shading."""
    f32 = np.float32
    v = hmean * scale
    v = (v / (f32(1.0) + np.abs(v)))[:, None]
    flat = np.array(shading.CURVATURE_FLAT, f32)
    convex = flat + (np.array(shading.CURVATURE_CONVEX, f32) - flat) * v
    concave = flat + (np.array(shading.CURVATURE_CONCAVE, f32) - flat) * -v
    return np.where(v >= 0, convex, concave).astype(f32)


def _march(field, bound, ro, rd, u):
    """The march phase of shaders/trace.frag for every pixel at once: the
    tracer ``u["sdc_tracer"]`` (march with bisection, sphere, enhanced,
    segment) with the shared termination rule.  Returns t, steps, hit and the
    field at the hit points."""
    f32 = np.float32
    n = len(rd)
    eps, tmax, inv_l = u["sdc_epsilon"], u["sdc_max_distance"], u["sdc_inv_lipschitz"]
    max_steps, tracer = u["sdc_max_steps"], u["sdc_tracer"]
    step, refine_max = u["sdc_march_step"], u["sdc_refine_steps"]
    t = np.zeros(n, f32)
    steps = np.zeros(n, np.int32)
    hit = np.zeros(n, bool)
    surf = np.zeros((n, 4), f32)
    tprev = np.zeros(n, f32)
    fprev = np.zeros(n, f32)
    relax = np.ones(n, f32)
    lo = np.zeros(n, f32)
    hi = np.zeros(n, f32)
    flo = np.zeros(n, f32)
    refined = np.zeros(n, np.int32)
    refining = np.zeros(n, bool)
    tend = np.full(n, tmax, f32)
    seg = np.zeros(n, f32)
    active = np.arange(n)
    if tracer == TRACERS.index("segment"):
        span = HELPERS["sdc_box_span"](ro, rd, tmax, u["sdc_box_lo"], u["sdc_box_hi"])
        t, tend = span[:, 0], span[:, 1]
        seg = np.clip(tend - t, f32(1e-6), u["sdc_max_segment"]).astype(f32)
        active = np.flatnonzero(t <= tend)
    while len(active):
        a = active
        r = field(ro + rd[a] * t[a, None])
        d = r[:, 0]
        steps[a] += 1
        ta = t[a]
        rad = np.abs(d) * inv_l
        kb = np.ones(len(a), f32)
        if tracer == TRACERS.index("segment"):
            kb = bound(ro + rd[a] * ta[:, None], rd[a], seg[a])
        found = np.abs(d) < eps * ta * np.minimum(kb, f32(1))
        ref = refining[a]
        overshot = np.zeros(len(a), bool)
        found = np.where(ref, found | (hi[a] - lo[a] < eps * ta) | (refined[a] >= refine_max)
                         | (steps[a] >= max_steps), found)
        if tracer == TRACERS.index("enhanced"):
            first = a[steps[a] == 1]
            flo[first] = d[steps[a] == 1]
            overshot = ~ref & (relax[a] > 1) & ((rad + fprev[a] < ta - tprev[a])
                                                | ((d < 0) != (flo[a] < 0)))
            found &= ~overshot
        hit[a[found]] = True
        surf[a[found]] = r[found]
        # Bisection of a bracket.
        b = ~found & ref
        keep = (d < 0) == (flo[a] < 0)
        lo[a[b & keep]] = ta[b & keep]
        flo[a[b & keep]] = d[b & keep]
        hi[a[b & ~keep]] = ta[b & ~keep]
        t[a[b]] = f32(0.5) * (lo[a[b]] + hi[a[b]])
        refined[a[b]] += 1
        go = ~found & ~ref
        if tracer == TRACERS.index("march"):
            change = go & (steps[a] > 1) & ((d < 0) != (fprev[a] < 0))
            c = a[change]
            refining[c] = True
            lo[c], flo[c], hi[c] = tprev[c], fprev[c], ta[change]
            t[c] = f32(0.5) * (lo[c] + hi[c])
            m = a[go & ~change]
            tprev[m] = t[m]
            fprev[m] = d[go & ~change]
            t[m] += step
        elif tracer == TRACERS.index("enhanced"):
            o = a[go & overshot]
            relax[o] = 1.0
            t[o] = tprev[o] + fprev[o]
            sel = go & ~overshot
            m = a[sel]
            gap = t[m] - tprev[m]
            moved = gap > 0
            with np.errstate(divide="ignore", invalid="ignore"):
                c = np.clip((fprev[m] - rad[sel]) / np.where(moved, gap, f32(1)), f32(0), f32(1))
            w = np.minimum(u["sdc_relaxation"], np.floor(RELAX_STEPS / (f32(1) + c)) * RELAX_GRAIN)
            relax[m] = np.where(moved, w, f32(1)).astype(f32)
            tprev[m] = t[m]
            fprev[m] = rad[sel]
            t[m] += relax[m] * rad[sel]
        elif tracer == TRACERS.index("segment"):
            m = a[go]
            fa = np.abs(d[go])
            with np.errstate(divide="ignore", invalid="ignore"):
                stride = np.where(kb[go] > fa / seg[m], fa / kb[go], seg[m]).astype(f32)
            t[m] += stride
            seg[m] = np.minimum(u["sdc_growth"] * stride, u["sdc_max_segment"])
        else:
            t[a[go]] += rad[go]
        marching = ~found & ~refining[a]
        done = marching & ((t[a] > tend[a]) | (steps[a] >= max_steps))
        active = a[~found & ~done]
    return t, steps, hit, surf


def _shadow(field, bound, spos, k, u, eps, tmax, inv_l):
    """Soft-shadow factor towards light k and the evaluations it used."""
    f32 = np.float32
    lp = u["sdc_light_pos"][k]
    point = lp[3] > 0.5
    ldir = _normalize(lp[:3] - spos) if point else np.broadcast_to(_normalize(lp[:3]), spos.shape)
    ldist = np.sqrt(np.sum((lp[:3] - spos) ** 2, -1)) if point else np.full(len(spos), tmax)
    m = len(spos)
    st = np.full(m, f32(shading.SHADOW_START))
    shade = np.ones(m, f32)
    used = np.zeros(m, np.int32)
    active = np.arange(m)
    while len(active):
        q = spos[active] + ldir[active] * st[active, None]
        r = field(q)[:, 0]
        used[active] += 1
        est, stride = r, np.abs(r) * inv_l
        if u["sdc_tracer"] == TRACERS.index("segment"):
            kb = bound(q, ldir[active], np.full(len(active), SHADOW_REACH, f32))
            with np.errstate(divide="ignore", invalid="ignore"):
                est = np.where(kb * SHADOW_REACH > np.abs(r), r / kb,
                               SHADOW_REACH * np.sign(r)).astype(f32)
            stride = np.abs(est)
        shade[active] = np.minimum(shade[active], f32(shading.SHADOW_K) * est / st[active])
        st[active] += np.clip(stride, f32(shading.SHADOW_MIN_STEP), SHADOW_REACH)
        blocked = est < eps * st[active]
        end = blocked | (st[active] > ldist[active]) | (used[active] >= u["sdc_shadow_steps"])
        shade[active[blocked]] = 0.0
        active = active[~end]
    return np.clip(shade, 0, 1), used


def _light_term(u, k, pos, nrm, rd, base, shade):
    f32 = np.float32
    lp = u["sdc_light_pos"][k]
    l = _normalize(lp[:3] - pos) if lp[3] > 0.5 else np.broadcast_to(_normalize(lp[:3]), pos.shape)
    diffuse = np.maximum(np.sum(nrm * l, -1), 0)
    hv = _normalize(l - rd)
    spec = (f32(shading.SPECULAR) * np.maximum(np.sum(nrm * hv, -1), 0)
            ** f32(shading.SPECULAR_EXPONENT))
    return (base * diffuse[:, None] + spec[:, None]) * u["sdc_light_color"][k] * shade[:, None]


def _normalize(v: np.ndarray) -> np.ndarray:
    return (v / np.sqrt(np.sum(v * v, -1, keepdims=True))).astype(np.float32)
