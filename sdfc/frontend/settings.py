"""Camera, lights, background and render settings of a scene.

Each record declares its fields once, as ``Param`` rows: the scene-file
loader, the JSON Schema and the Python constructors all read them.
"""

from __future__ import annotations

import math
import re
from typing import Any, ClassVar

import numpy as np
from msgspec import Struct
from msgspec.structs import force_setattr

from ..core.errors import SceneError, quote
from ..core.grids import STRATEGIES as ACCEL_STRATEGIES
from ..core.grids import strategies_help
from ..core.params import Param, warn_if_radians

TRACERS = ("march", "sphere", "enhanced", "segment")  # order = the shader constant sdc_tracer
BACKENDS = ("gl", "numpy")  # where a field is evaluated: the compiled GLSL or the reference
SHADINGS = ("color", "curvature")  # order = the shader constant sdc_shading
MAX_SAMPLES = 64  # most supersampling passes of one frame
MAX_SIZE = 8192  # largest image side accepted, in pixels (documented cap)
DEFAULT_SIZE = (640, 480)  # width and height of a scene without its own
SIZE_FORM = "WIDTHxHEIGHT"  # an image size written as text, such as 800x600
_SIZE_TEXT = re.compile(r"\s*([0-9]+)x([0-9]+)\s*")


class SizeError(ValueError):
    """A size that ``parse_size`` or ``check_size`` refuses: ``expected`` says
    what a size is (``malformed``: not of the form at all), the message quotes
    what was given."""

    def __init__(self, expected: str, got: object, malformed: bool = False) -> None:
        super().__init__(f"expected {expected}, got {quote(got)}")
        self.expected = expected
        self.malformed = malformed


def parse_size(text: str) -> tuple[int, int]:
    """``"WIDTHxHEIGHT"`` (such as ``"800x600"``, spaces around allowed) as a
    (width, height) pair of pixel counts, each from 1 to ``MAX_SIZE``; else a
    ``SizeError``."""
    m = _SIZE_TEXT.fullmatch(text)
    if m is None:
        raise SizeError(f"{SIZE_FORM} such as 800x600", text, malformed=True)
    return check_size(int(m.group(1)), int(m.group(2)), text)


def check_size(width: int, height: int, got: object = None) -> tuple[int, int]:
    """(width, height) if each side is from 1 to ``MAX_SIZE`` pixels, else a
    ``SizeError`` quoting ``got`` (by default the pair)."""
    if not (1 <= width <= MAX_SIZE and 1 <= height <= MAX_SIZE):
        raise SizeError(f"each side between 1 and {MAX_SIZE} pixels",
                        (width, height) if got is None else got)
    return width, height


class Record(Struct, frozen=True):
    """A frozen record whose fields are described by ``FIELDS``."""

    FIELDS: ClassVar[tuple[Param, ...]] = ()

    @classmethod
    def from_json(cls, data: Any, path: str) -> Record:
        if not isinstance(data, dict):
            raise SceneError(path, "an object", data)
        known = {p.name: p for p in cls.FIELDS}
        for key in data:
            if key not in known:
                raise SceneError.unknown_field(path, key, tuple(known))
        values = {}
        for p in cls.FIELDS:
            if p.name in data:
                values[p.name] = p.check(data[p.name], f"{path}/{p.name}")
            elif p.required:
                raise SceneError(f"{path}/{p.name}", f"{p.expected()} (required)",
                                 show_got=False)
        try:
            return cls(**values)  # type: ignore[arg-type]
        except SceneError as exc:  # a rule across fields: re-root its path here
            field_name = exc.path.rsplit("/", 1)[-1].rsplit(".", 1)[-1]
            raise exc.moved(f"{path}/{field_name}") from None

    def to_json(self) -> dict:
        known = {p.name: p for p in self.FIELDS}
        out = {}
        for name in self.__struct_fields__:
            value = getattr(self, name)
            if value is not None:
                out[name] = known[name].to_json(value)
        return out

    @classmethod
    def schema(cls) -> dict:
        return {"type": "object", "additionalProperties": False,
                "properties": {p.name: p.schema() for p in cls.FIELDS},
                "required": [p.name for p in cls.FIELDS if p.required]}

    def _checked(self) -> None:
        """Validate values given from Python (the constructor checks no type)."""
        for p in self.FIELDS:
            value = getattr(self, p.name)
            if value is not None:
                force_setattr(self, p.name, p.check(
                    list(value) if isinstance(value, tuple) else value,
                    f"{type(self).__name__}.{p.name}"))


class Camera(Record):
    """A pinhole camera: ``fov`` is the vertical field of view in degrees."""

    eye: tuple = (0.0, 1.5, 4.0)
    target: tuple = (0.0, 0.0, 0.0)
    up: tuple = (0.0, 1.0, 0.0)
    fov: float = 45.0

    FIELDS = (
        Param("eye", "vec3", "camera position", (0.0, 1.5, 4.0)),
        Param("target", "vec3", "point the camera looks at", (0.0, 0.0, 0.0)),
        Param("up", "vec3", "approximate up direction", (0.0, 1.0, 0.0), nonzero=True),
        Param("fov", "float", "vertical field of view in degrees", 45.0, minimum=0.0,
              maximum=179.0, exclusive=True),
    )

    def __post_init__(self) -> None:
        self._checked()
        warn_if_radians(self.fov, "Camera.fov")
        # As the shader holds them (32-bit floats): an eye and a target that differ
        # only beyond float32's precision give a zero view direction, NaN rays.
        forward = np.subtract(np.float32(self.target), np.float32(self.eye), dtype=np.float64)
        if not np.linalg.norm(forward) > 0:
            raise SceneError("Camera.target", "a point other than the eye (as 32-bit floats)",
                             self.target)
        if np.linalg.norm(np.cross(forward, self.up)) < 1e-9 * np.linalg.norm(forward):
            raise SceneError("Camera.up", "a direction not parallel to the view", self.up)

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Right, up and forward unit vectors; up and right are scaled by tan(fov/2)."""
        f = np.subtract(self.target, self.eye, dtype=np.float64)
        f /= np.linalg.norm(f)
        r = np.cross(f, self.up)
        r /= np.linalg.norm(r)
        u = np.cross(r, f)
        k = math.tan(math.radians(self.fov) / 2)
        return r * k, u * k, f


class Light(Record):
    """A directional light (``direction`` points from the scene towards the
    light) or a point light (``position``); exactly one of the two."""

    direction: tuple | None = None
    position: tuple | None = None
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0

    FIELDS = (
        Param("direction", "vec3", "directional light: direction towards the light",
              None, nonzero=True),
        Param("position", "vec3", "point light: its position", None),
        Param("color", "color", "light colour", (1.0, 1.0, 1.0)),
        Param("intensity", "float", "multiplier of the colour", 1.0, minimum=0.0),
    )

    def __post_init__(self) -> None:
        self._checked()
        if (self.direction is None) == (self.position is None):
            raise SceneError("Light.direction", "exactly one of direction or position", None,
                             show_got=False)


class Background(Record):
    """A vertical gradient behind the scene, from ``bottom`` to ``top``."""

    top: tuple = (0.55, 0.7, 0.9)
    bottom: tuple = (0.9, 0.92, 0.95)

    FIELDS = (
        Param("top", "color", "colour looking straight up", (0.55, 0.7, 0.9)),
        Param("bottom", "color", "colour looking straight down", (0.9, 0.92, 0.95)),
    )

    def __post_init__(self) -> None:
        self._checked()


class RenderSettings(Record):
    """How rays are traced and shaded."""

    width: int = DEFAULT_SIZE[0]
    height: int = DEFAULT_SIZE[1]
    max_steps: int = 256
    epsilon: float = 1e-3
    max_distance: float = 100.0
    shadow_steps: int = 48
    ao_samples: int = 5
    ambient: float = 0.25
    default_color: tuple = (0.8, 0.8, 0.8)
    tracer: str = "sphere"
    relaxation: float = 2.0
    march_step: float = 0.02
    refine_steps: int = 16
    growth: float = 2.0
    shading: str = "color"
    curvature_step: float = 0.01
    curvature_scale: float = 1.0
    samples: int = 1
    accel: str = "auto"

    FIELDS = (
        Param("width", "int", "image width in pixels", DEFAULT_SIZE[0], minimum=1,
              maximum=MAX_SIZE),
        Param("height", "int", "image height in pixels", DEFAULT_SIZE[1], minimum=1,
              maximum=MAX_SIZE),
        Param("max_steps", "int", "most tracing steps per ray; a ray still short of the "
              "surface then counts as a miss", 256, minimum=1, maximum=10000),
        Param("epsilon", "float", "a ray hits where |f| < epsilon * t (t: distance along "
              "the ray)", 1e-3, minimum=0.0, maximum=0.1, exclusive=True),
        Param("max_distance", "float", "rays miss beyond this distance", 100.0,
              minimum=0.0, exclusive=True),
        Param("shadow_steps", "int", "steps of each soft-shadow ray (0: no shadows)", 48,
              minimum=0, maximum=256),
        Param("ao_samples", "int", "ambient-occlusion samples along the normal (0: none)", 5,
              minimum=0, maximum=32),
        Param("ambient", "float", "ambient light level", 0.25, minimum=0.0, maximum=1.0),
        Param("default_color", "color", "colour of surfaces no node paints",
              (0.8, 0.8, 0.8)),
        Param("tracer", "enum", "how rays find the surface: march (fixed steps of "
              "march_step, then bisection), sphere (steps of the field over its Lipschitz "
              "bound), enhanced (over-relaxed sphere steps with the safe fallback), segment "
              "(steps of the field over a local bound of its slope along a candidate "
              "segment of the ray, inside the scene's bounding box)", "sphere",
              choices=TRACERS),
        Param("relaxation", "float", "enhanced tracer: largest over-relaxation factor of "
              "its steps (1: sphere tracing)", 2.0, minimum=1.0, maximum=2.0),
        Param("march_step", "float", "march tracer: length of each fixed step", 0.02,
              minimum=0.0, exclusive=True),
        Param("refine_steps", "int", "march tracer: most bisection steps refining a sign "
              "change", 16, minimum=0, maximum=64),
        Param("growth", "float", "segment tracer: the next candidate segment is this "
              "times the last step", 2.0, minimum=1.0, maximum=16.0, exclusive=True),
        Param("shading", "enum", "surface colour: color (the scene's colours, lit) or "
              "curvature (the mean curvature H on a ramp from blue, concave, through grey, "
              "flat, to red, convex, lit)", "color", choices=SHADINGS),
        Param("curvature_step", "float", "curvature (shading or AOV): finite-difference "
              "step of the Hessian's taps, also used by the normal taps then", 0.01,
              minimum=0.0, maximum=1.0, exclusive=True),
        Param("curvature_scale", "float", "curvature shading: H is shown as u = H s / "
              "(1 + |H s|), s this scale (u = 0.5 on a sphere of radius 1 / s)", 1.0,
              minimum=0.0, exclusive=True),
        Param("samples", "int", "supersampling: traced sub-pixel positions per pixel, "
              "colour averaged in linear light (1: the pixel centre only)", 1, minimum=1,
              maximum=MAX_SAMPLES),
        Param("accel", "enum", "large unions and blends (acceleration grids of per-cell "
              f"child lists): {strategies_help()}", "auto", choices=ACCEL_STRATEGIES),
    )

    def __post_init__(self) -> None:
        self._checked()

    def replace(self, **changes: Any) -> RenderSettings:
        """A copy with some fields changed (validated)."""
        values = {name: getattr(self, name) for name in self.__struct_fields__}
        values.update({k: v for k, v in changes.items() if v is not None})
        return RenderSettings(**values)


# The top-level ``animation`` object of a scene file: checked by the static
# loader (which ignores it otherwise) and read by sdfc.frontend.animation.
DEFAULT_FPS = 24.0

ANIMATION_FIELDS = (
    Param("duration", "float", "length of the animation in seconds (default: the last key "
          "time or the camera path's period)", None, minimum=0.0, exclusive=True),
    Param("fps", "float", "frames per second; frame f is at time f / fps", DEFAULT_FPS,
          minimum=0.0, maximum=1000.0, exclusive=True),
)


def check_block(data: Any, path: str = "/animation") -> dict:
    """Validate the top-level ``animation`` object; returns its checked fields."""
    return check_fields(data, path, ANIMATION_FIELDS)


def check_fields(data: Any, path: str, params: tuple[Param, ...]) -> dict:
    """The fields of the object ``data`` at ``path``, each checked by its row of ``params``."""
    if not isinstance(data, dict):
        raise SceneError(path, "an object", data)
    known = {p.name: p for p in params}
    for key in data:
        if key not in known:
            raise SceneError.unknown_field(path, key, tuple(known))
    return {k: known[k].check(v, f"{path}/{k}") for k, v in data.items()}

