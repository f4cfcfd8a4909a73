"""``Scene``: a node tree with its camera, lights, background and settings,
and the user-facing entry points (distance, render, compile, JSON); the
loaders of scene files, static (``load``) and animated (``Animation``), which
build it.  This facade sits above every stage: the stages below take a
``Frame`` (``Scene.frame``), never a ``Scene``."""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator
from functools import cached_property
from typing import Any, ClassVar

import numpy as np
from msgspec import Struct, field
from msgspec.structs import force_setattr

from .compiler.interface import GEOMETRY_IMAGES, Frame, compile_program, frame_uniforms
from .core import assets, files, lazy
from .core.errors import GLContextError, SceneError, UsageError
from .core.ir import Program
from .core.nodes import MAX_DEPTH, Node, make
from .core.params import MAX_MAGNITUDE
from .frontend import api, sceneio  # noqa: F401  (api gives Node the builders' methods)
from .frontend.animation import Timeline
from .frontend.settings import BACKENDS, Background, Camera, Light, RenderSettings

# Imported on first use: a render on the GPU reaches none of the mesher, the
# numpy evaluators, the exports or the PNG encoder's imaging library until it
# asks for them (see sdfc/core/lazy.py).
meshing = lazy.module("sdfc.mesh")
outputs = lazy.module("sdfc.core.outputs")
geometry = lazy.module("sdfc.cpu.geometry")
gradient = lazy.module("sdfc.cpu.gradient")
reference = lazy.module("sdfc.cpu.reference")
gl = lazy.module("sdfc.gl.runner")
export = lazy.module("sdfc.glsl.export")

DEFAULT_LIGHTS = (
    Light(direction=(0.6, 0.8, 0.4), color=(1.0, 0.96, 0.9), intensity=1.0),
    Light(direction=(-0.7, 0.3, -0.5), color=(0.5, 0.6, 0.8), intensity=0.4),
)

MAX_LIGHTS = 8  # with the step caps, keeps a pixel's loop within every driver's limits


class Scene(Struct, frozen=True, dict=True):
    """A complete scene. ``root`` is the distance-field tree.

    Two scenes are equal where their tree, camera, lights, background and
    settings are (``source`` and ``animated`` say where the scene came from and
    how the compiler treats it, not what it is)."""

    root: Node
    camera: Camera = field(default_factory=Camera)
    lights: tuple[Light, ...] = DEFAULT_LIGHTS
    background: Background = field(default_factory=Background)
    settings: RenderSettings = field(default_factory=RenderSettings)
    # The file the scene came from (errors of rules checked while compiling name it).
    source: str | None = None
    # Digests of the nodes whose numbers an animation moves: the compiler folds no
    # constant of theirs, so every frame has the same program (``Animation.scene``).
    animated: frozenset[bytes] = frozenset()

    def __post_init__(self) -> None:
        force_setattr(self, "root", api.as_node(self.root))  # sdfc.fogleman's shapes
        if not isinstance(self.root, Node):
            raise SceneError("scene", "an sdfc node", self.root)
        if self.root.spec.category == "field":
            raise SceneError("/scene/op", "a shape (a blob field goes under blend)",
                             self.root.op)
        if self.root.dim != 3:
            raise SceneError("/scene", f"a 3D shape at the root, got the {self.root.dim}D shape "
                             f"{self.root.op} (extrude or revolve a 2D shape to make a solid)",
                             show_got=False)
        if self.root.depth > MAX_DEPTH:
            raise SceneError("/scene", f"nesting at most {MAX_DEPTH} nodes deep (this tree "
                             f"is {self.root.depth} deep)", show_got=False)
        force_setattr(self, "lights", tuple(self.lights))
        if len(self.lights) > MAX_LIGHTS:
            raise SceneError("/lights", f"at most {MAX_LIGHTS} lights", len(self.lights))

    # What a scene is, which its equality, hash and repr read.
    WHAT: ClassVar[tuple[str, ...]] = ("root", "camera", "lights", "background", "settings")

    def _what(self) -> tuple:
        return tuple(getattr(self, k) for k in self.WHAT)

    def __eq__(self, other: object) -> bool:
        return self._what() == other._what() if type(other) is type(self) else NotImplemented

    def __hash__(self) -> int:
        return hash(self._what())

    def __repr__(self) -> str:
        return "Scene({})".format(", ".join(f"{k}={getattr(self, k)!r}" for k in self.WHAT))

    # ------------------------------------------------------------ compiler
    @cached_property
    def program(self) -> Program:
        """The lowered, linearized scene (cached), large unions accelerated as
        the ``accel`` setting says."""
        return compile_program(self.root, self.settings.accel, self.source, self.animated)

    @property
    def frame(self) -> Frame:
        """What the runners and exports read: the tree, the program, the view."""
        return Frame(self.root, self.program, self.camera, self.lights, self.background,
                     self.settings, self.source, self.animated)

    @property
    def lipschitz(self) -> float:
        """Lipschitz bound of the whole field, as computed by the compiler."""
        return self.program.lipschitz

    @property
    def exact(self) -> bool:
        """True if the field is an exact distance (outside the surface at least)."""
        return self.program.exact

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounding box (lo, hi); infinite for unbounded scenes."""
        return self.program.bounds

    def compile(self, target: str = "glsl", inline: bool = False) -> str:
        """The scene compiled for ``target``: ``glsl`` or ``webgl2`` (fragment
        shader), ``shadertoy`` (Image-tab code) or ``html`` (a WebGL2 page);
        see ``sdfc.glsl.export``."""
        return export.compile(self.frame, target, inline)

    # ------------------------------------------------------------ evaluation
    def distance(self, points: Any, backend: str = "numpy") -> np.ndarray:
        """Field values at ``points`` ((N, 3) array), float32.

        ``backend="numpy"`` runs the numpy reference, ``"gl"`` the generated GLSL
        (its distance-only variant, ``sdfc.gl.runner.distance``).
        """
        if backend == "gl":
            return gl.distance(self.program, _points(points))
        return self.evaluate(points, backend)[:, 0]

    def evaluate(self, points: Any, backend: str = "numpy") -> np.ndarray:
        """Distance and colour at ``points``: an (N, 4) float32 array (colour -1
        where no node paints)."""
        pts = _points(points)
        _check_backend(backend)
        if backend == "gl":
            return gl.evaluate(self.program, pts)
        return reference.evaluate(self.program, pts.astype(np.float32))

    def gradient(self, points: Any, method: str = "auto") -> np.ndarray:
        """grad f at ``points`` ((N, 3)), float64.  ``method="analytic"`` (and
        ``"auto"``, the default) differentiates the compiled lines in forward mode,
        each helper's own formula run on dual numbers (exact up to rounding);
        ``"central"`` takes central differences of step 1e-5; see ``sdfc.cpu.gradient``."""
        return gradient.scene_gradient(self.frame, _points(points), method)

    def normals(self, points: Any, method: str = "auto") -> np.ndarray:
        """Unit outward normals grad f / |grad f| at ``points`` ((N, 3)), float64, the
        gradient taken by ``method`` as in ``gradient``; 0 where it vanishes."""
        return gradient.unit_normals(self.gradient(points, method))

    def project(self, points: Any) -> tuple[np.ndarray, np.ndarray]:
        """Newton steps from each point ((N, 3)) onto the surface: the points
        on it and their residual |f| (float64); see ``sdfc.cpu.geometry``."""
        return geometry.project(self.frame, _points(points))

    def curvature(self, points: Any) -> tuple[np.ndarray, np.ndarray]:
        """Gaussian and mean curvature of the level set of f through each point
        (Hessian by finite differences; a sphere of radius r gives 1/r^2 and
        1/r, see ``sdfc.cpu.geometry`` for the sign convention)."""
        return geometry.curvature(self.frame, _points(points))

    def render(self, width: int | None = None, height: int | None = None,
               backend: str = "gl", curvature: bool = False,
               offset: tuple[float, float] | None = None, geometry: bool = True,
               **settings: Any) -> Render:
        """Trace the scene. Returns a dict of arrays, rows top to bottom:
        ``color`` (H, W, 3) float in [0, 1], ``depth`` (H, W) ray distance (inf
        on misses), ``normal`` (H, W, 3), ``steps`` (H, W) tracing steps,
        ``evals`` (H, W) field evaluations, ``hit`` (H, W) bool, ``t`` (H, W)
        the ray distance where tracing stopped; ``.save("out.png")`` writes the
        colour as a PNG (a ``Render``, a dict).  With ``curvature`` (or
        ``shading="curvature"``) also ``mean_curvature`` and
        ``gauss_curvature`` (H, W), NaN on misses.  Keyword arguments override
        the scene's render settings: ``samples=N`` averages the colour of N
        sub-pixel passes in linear light (the other images come from the pass
        through the pixel centres); ``offset=(dx, dy)`` instead traces the one
        pass with the rays moved by that many pixels (x right, y up).
        ``geometry=False`` leaves ``depth``, ``normal`` and ``t`` out (the GPU
        does not read them back): what a caller that writes the colour needs."""
        _check_backend(backend)
        opts = self.settings.replace(width=width, height=height, **settings)
        if offset is not None:
            off = np.asarray(offset, dtype=np.float64)
            if off.shape != (2,) or not np.all(np.isfinite(off)):
                raise UsageError(f"offset must be two finite numbers (pixels), got {offset!r}")
            offset = (float(off[0]), float(off[1]))
        scene = self if opts.accel == self.settings.accel else self.replace(settings=opts)
        if backend == "gl":
            return Render(gl.render(scene.frame, opts, curvature=curvature, offset=offset,
                                    geometry=geometry))
        image = reference.render(scene.frame, opts, curvature=curvature, offset=offset)
        return Render(image if geometry else
                      {k: v for k, v in image.items() if k not in GEOMETRY_IMAGES})

    def mesh(self, resolution: float | None = None, cells: int | None = None,
             bounds: Any = None, method: str = "marching-cubes", colors: bool = False,
             backend: str = "gl", **options: Any) -> meshing.Mesh:
        """A watertight, outward-oriented triangle mesh of the surface (a
        ``sdfc.mesh.Mesh``: vertices, faces, colors, normals, ``.save(path)``);
        see ``sdfc.mesh.mesh`` for the arguments."""
        return meshing.mesh(self, resolution, cells, bounds, method, colors, backend,
                            **options)

    # ------------------------------------------------------------ notebooks
    # (the interactive page, ``_repr_html_`` and ``show``, comes from
    # sdfc/view/notebook.py, which sits above this module and adds them)
    def _repr_png_(self, width: int = 320) -> bytes | None:
        """A PNG at most ``width`` pixels wide, so that a notebook shows a
        scene as a picture; None where no GL context can be had (the notebook
        then shows the next representation)."""
        w0, h0 = self.settings.width, self.settings.height
        w = min(w0, width)
        try:
            image = self.render(w, max(1, round(h0 * w / w0)))
        except GLContextError:
            return None
        return outputs.png(image["color"])

    # ------------------------------------------------------------ JSON
    def to_dict(self) -> dict:
        """The scene-file form of this scene, as a dict."""
        return {
            "scene": sceneio.node_to_json(self.root),
            "camera": self.camera.to_json(),
            "lights": [light.to_json() for light in self.lights],
            "background": self.background.to_json(),
            "render": self.settings.to_json(),
        }

    def to_json(self) -> str:
        """The scene-file text of this scene."""
        return sceneio.dumps(self.to_dict())

    def replace(self, **changes: Any) -> Scene:
        """A copy with some of root, camera, lights, background, settings changed."""
        values = {k: getattr(self, k) for k in self.__struct_fields__}
        values.update(changes)
        return Scene(**values)


class Render(dict):
    """What ``Scene.render`` returns: the dict of images it always was (``color``,
    ``depth``, ``normal``...), plus ``save``."""

    def save(self, path: str | os.PathLike, bits: int = 8) -> None:
        """Write the colour image as a PNG of ``bits`` (8 or 16) bits per channel
        (atomically: see ``sdfc.core.files``)."""
        save_png(self, path, bits)


def save_png(image: Any, path: str | os.PathLike, bits: int = 8) -> None:
    """Write ``image`` (a render's dict, its ``color``, or any (H, W, 3) float array
    in [0, 1], rows top to bottom) to ``path`` as an RGB PNG of ``bits`` (8 or 16)
    bits per channel."""
    rgb = np.asarray(image["color"] if isinstance(image, dict) else image, dtype=np.float64)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise UsageError(f"save_png: expected an (H, W, 3) colour image, got shape {rgb.shape}")
    if bits not in (8, 16):
        raise UsageError(f"save_png: bits is 8 or 16, got {bits!r}")
    files.write_bytes(path, outputs.png(rgb, bits))


def load(source: str | os.PathLike | dict) -> Scene:
    """Load a scene from a JSON file path or from an already parsed dict."""
    if isinstance(source, dict):
        return _build(source, "<dict>")
    with assets.scene_folder(os.path.dirname(os.path.abspath(source))):
        return loads(files.read_text(source), str(source))


def loads(text: str, source: str = "<string>") -> Scene:
    """Load a scene from JSON text; ``source`` names it in errors."""
    return _build(sceneio.parse(text, source), source)


def _build(data: Any, source: str) -> Scene:
    fields = sceneio.scene_fields(data, source)
    try:
        return Scene(**fields)
    except SceneError as exc:
        raise exc.with_source(source) from None


class Animation(Timeline):
    """An animated (or static) scene file: its timeline (see
    ``sdfc.frontend.animation``) and the validated ``Scene`` of each instant."""

    def scene(self, time: float = 0.0) -> Scene:
        """The validated ``Scene`` at ``time``; errors name the file and the time."""
        try:
            with self.files():
                scene = _build(self.at(time), self.where(time))  # warnings name the file too
        except SceneError as exc:
            raise self.renamed(exc, time) from None
        if not self.animated:
            return scene
        return scene.replace(animated=self.animated_nodes(scene.root))

    def frame(self, frame: int) -> Scene:
        """The validated ``Scene`` of frame number ``frame``."""
        return self.scene(self.time_of(frame))

    def uniform_table(self, frames: range | None = None, width: int | None = None,
                      height: int | None = None) -> dict[str, Any]:
        """Every uniform of the tracer at each frame (shader code is the same for
        every frame: only numbers move).  Returns ``{"time": (F,) array,
        "source": the GLSL, name: (F, ...) array}``; raises ``SceneError`` if
        the scene's shape (its GLSL or its grids) changes during the animation."""
        frames = self.frames if frames is None else frames
        rows: dict[str, list] = {}
        source = None
        for _, scene in self._scenes(frames, None, "glsl"):
            source = source or scene.compile()
            opts = scene.settings.replace(width=width, height=height)
            for name, value in frame_uniforms(scene.frame, opts).items():
                rows.setdefault(name, []).append(value)
        table: dict[str, Any] = {k: np.array(v) for k, v in rows.items()}
        table["time"] = np.array([self.time_of(f) for f in frames])
        table["source"] = source
        return table

    def page_frames(self, adjust: Callable[[Scene], Scene] | None = None,
                    limit: int | None = None) -> dict[str, Any] | None:
        """What the html export and the live view play (``export.animation_table``):
        the moving uniforms and the camera of every frame, of every k-th frame
        when there are more than ``limit`` (default ``export.PAGE_FRAMES``;
        played at fps / k), each frame's
        scene passed through ``adjust``; None for a still scene.  Raises
        ``SceneError`` if the scene's shape changes during the animation."""
        if not self.animated:
            return None
        limit = export.PAGE_FRAMES if limit is None else limit
        step = max(1, math.ceil(self.frame_count / limit))
        rows = [(self.time_of(f), scene.frame)
                for f, scene in self._scenes(self.frames[::step], adjust, "webgl2")]
        return export.animation_table(rows, self.fps / step, self.duration)

    def _scenes(self, frames: range, adjust: Callable[[Scene], Scene] | None,
                target: str) -> Iterator[tuple[int, Scene]]:
        """(frame, scene) of each of ``frames``, checked to compile to the code
        (for ``target``) and the acceleration table of the first: a table of
        numbers plays such an animation."""
        first: tuple[str, np.ndarray | None] | None = None
        for f in frames:
            scene = self.frame(f) if adjust is None else adjust(self.frame(f))
            here = (scene.compile(target), scene.program.table)
            if first is None:
                first = here
            elif here[0] != first[0] or not _same_table(here[1], first[1]):
                what = "other code" if here[0] != first[0] else "other acceleration grids"
                raise SceneError("/", "a scene whose shape stays the same in every frame "
                                 f"(frame {f} compiles to {what} than frame {frames[0]})",
                                 source=self.source, show_got=False)
            yield f, scene


def _same_table(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    return (a is None and b is None) or (a is not None and b is not None
                                         and np.array_equal(a, b))


def _node_field(node: Node, points: Any) -> np.ndarray:
    """The field at ``points`` (an (N, 3) array): distances, shape (N,), float32,
    from the numpy reference, as ``sdfc.Scene(node).distance(points)``; like
    ``f(points)`` of fogleman/sdf (which returns (N, 1)).  A 2D shape's field is
    the same at every z: its points may be (N, 2)."""
    if node.dim == 2:  # through an extrusion longer than any distance, at z = 0
        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim == 2 and pts.shape[1] in (2, 3):
            pts = np.concatenate([pts[:, :2], np.zeros((len(pts), 1))], axis=1)
        return Scene(make("extrude", {"height": MAX_MAGNITUDE}, (node,))).distance(pts)
    return Scene(node).distance(points)


# A node is callable as its field; the call is set here, above the evaluators,
# because nodes sit below every stage that could evaluate them.
Node.__call__ = _node_field


def _points(points: Any) -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise UsageError(f"points must be an (N, 3) array, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise UsageError("points must be finite")
    return pts


def _check_backend(backend: str) -> None:
    if backend not in BACKENDS:
        raise UsageError(f"unknown backend {backend!r}; expected one of {', '.join(BACKENDS)}")
