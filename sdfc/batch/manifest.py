"""Batch manifests: what to render, expanded into a deterministic list of jobs.

A manifest is JSON (see docs/batch.md).  ``plan(data, base)``
checks it, with errors that name the file, the JSON path and what was
expected, and expands it into ``Job``s: scenes x cameras x parameter sets x
sizes x frames, in that order, each job one frame of one variant writing one
file per AOV.  A scene that cannot be read becomes a failed job in the plan
(the rest of the batch goes on); a manifest that cannot be read stops
everything before any rendering.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import re
import string
from pathlib import Path
from typing import Any

from msgspec import Struct
from msgspec.structs import replace

from ..core import files
from ..core.errors import ManifestError, SceneError, SdfcError, UsageError, one_line, quote
from ..core.errors import escape as _escape
from ..core.outputs import AOVS, EXTENSIONS, VIDEO_FORMATS
from ..frontend.settings import (
    BACKENDS,
    MAX_SIZE,
    SIZE_FORM,
    Camera,
    RenderSettings,
    SizeError,
    check_size,
)
from ..frontend.settings import parse_size as settings_parse_size
from ..scene import Animation

FIELDS = ("scenes", "frames", "cameras", "params", "sweep", "sizes", "aovs", "bits",
          "compression", "depth_range", "backend", "output", "video", "contact_sheet",
          "report")
SCENE_FIELDS = ("path", "name", "frames")
PLACEHOLDERS = ("scene", "dir", "camera", "params", "size", "width", "height", "frame", "time",
                "aov")
SEQUENCE_PLACEHOLDERS = ("scene", "dir", "camera", "params", "size", "width", "height")
DEFAULT_OUTPUT = "out/{scene}/{frame:04d}.png"
NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._=+,-]*$")
FRAMES_RE = re.compile(r"^\s*(\d+)\s*(?::\s*(\d+)\s*(?::\s*(\d+)\s*)?)?$")


class Job(Struct, frozen=True):
    """One frame of one variant of one scene, and the files it writes.

    ``data`` is the scene file's JSON with the manifest's camera and parameter
    overrides applied (shared by the jobs of a variant; ``key`` identifies it);
    ``error`` is set instead for a scene that could not be read at all.
    """

    index: int
    id: str
    scene: str
    camera: str
    params: str
    frame: int | None
    time: float | None
    size: tuple[int, int] | None
    outputs: tuple[tuple[str, str], ...]
    aovs: tuple[str, ...] = ("color",)
    bits: int = 8
    compression: int = 1
    depth_range: tuple[float, float] | None = None
    backend: str = "gl"
    key: str = ""
    source: str = ""
    data: dict | None = None
    error: str | None = None

    def describe(self) -> dict:
        """The job's identity, as the report lists it."""
        return {"id": self.id, "scene": self.scene, "camera": self.camera,
                "params": self.params, "frame": self.frame, "time": self.time,
                "size": list(self.size) if self.size else None}


class Sequence(Struct, frozen=True):
    """A file made of the colour frames of one variant: a video or a contact sheet."""

    kind: str          # "video" | "contact_sheet"
    output: str
    members: tuple[int, ...]     # job indices, in frame order
    frames: tuple[tuple[int, str], ...]  # (frame number, colour file)
    fps: float = 24.0
    columns: int = 0
    width: int = 160


class Plan(Struct, frozen=True):
    """An expanded manifest: every job, the sequences made of them, the report path."""

    jobs: tuple[Job, ...]
    sequences: tuple[Sequence, ...] = ()
    report: str | None = None
    source: str = "<manifest>"

    def shard(self, k: int, n: int) -> Plan:
        """The K-th of N disjoint slices (jobs whose index is K-1 modulo N); sequences
        are left to a run over the whole batch."""
        if not (1 <= k <= n):
            raise UsageError(f"--shard: expected K/N with 1 <= K <= N, got {k}/{n}")
        return replace(self, jobs=tuple(j for j in self.jobs if j.index % n == k - 1),
                       sequences=())


def load(path: str | os.PathLike, output_root: str | os.PathLike | None = None,
         allow_outside: bool = False) -> Plan:
    """Read and expand a manifest file; relative paths in it are relative to its folder
    (its outputs and report: to ``output_root`` when given), and its outputs and
    report must stay under that folder unless ``allow_outside``."""
    name = str(path)
    text = files.read_text(path)
    try:
        data = files.json_loads(text)
    except json.JSONDecodeError as exc:
        raise ManifestError("/", f"valid JSON (line {exc.lineno}, column {exc.colno}: "
                            f"{exc.msg})", source=name, show_got=False) from None
    except RecursionError:
        raise ManifestError("/", "JSON nested less deeply", source=name,
                            show_got=False) from None
    return plan(data, Path(path).resolve().parent, name, output_root=output_root,
                allow_outside=allow_outside)


def plan(data: Any, base: str | os.PathLike = ".", source: str = "<manifest>", *,
         output_root: str | os.PathLike | None = None, allow_outside: bool = False) -> Plan:
    """Check a parsed manifest and expand it into jobs (see the module docstring).

    Scene paths are relative to ``base``; outputs, videos, contact sheets and the
    report to ``output_root`` (default ``base``), and each, once its pattern is
    formatted, must stay under it: no absolute path, no ``..`` component, no
    symbolic link out of it, unless ``allow_outside``."""
    root = Path(output_root) if output_root is not None else Path(base)
    if output_root is not None and not root.is_dir():
        raise UsageError(f"--output-root: {one_line(root)} is not a folder")
    try:
        return _plan(data, Path(base), source, _Outputs(root, allow_outside))
    except ManifestError as exc:
        raise exc.with_source(source) from None


class _Outputs:
    """Where a manifest's outputs go: under ``root`` unless ``allow_outside``."""

    def __init__(self, root: Path, allow_outside: bool) -> None:
        self.root = root
        self.allow_outside = allow_outside
        self.real_root = root.resolve()

    def place(self, text: str, where: str) -> str:
        """The normalised path of output ``text`` (a formatted pattern), or a
        ManifestError at ``where`` if it would leave the root."""
        path = Path(text)
        if not self.allow_outside:
            if path.is_absolute() or ".." in path.parts or not text.strip():
                raise ManifestError(where, f"an output path inside {self._root_text()} (not "
                                    "absolute, no '..' part; sdfc batch --allow-outside "
                                    f"permits it): the pattern gives {quote(text, 120)}",
                                    show_got=False)
            real = (self.root / path).resolve()
            if not real.is_relative_to(self.real_root):
                raise ManifestError(where, f"an output path inside {self._root_text()}: "
                                    f"{quote(text, 120)} leads out of it through a symbolic "
                                    "link (sdfc batch --allow-outside permits it)",
                                    show_got=False)
        return os.path.normpath(self.root / path)

    def _root_text(self) -> str:
        return f"the output folder {one_line(self.root)}"


def parse_frames(value: Any, where: str = "/frames") -> range | None:
    """A frames value (``"a:b[:step]"``, ``"a"``, ``"all"``, a number, ``[a, b]``,
    ``[a, b, step]``) as a range; None for ``"all"``.  Ranges are half-open:
    ``"0:120"`` is frames 0 to 119."""
    if value == "all":
        return None
    if isinstance(value, bool):
        raise ManifestError(where, _FRAMES_EXPECTED, value)
    if isinstance(value, int):
        parts: list[int] = [value, value + 1]
    elif isinstance(value, str) and FRAMES_RE.match(value):
        m = FRAMES_RE.match(value)
        parts = [int(g) for g in m.groups() if g is not None]
        if len(parts) == 1:
            parts.append(parts[0] + 1)
    elif (isinstance(value, list) and len(value) in (2, 3)
          and all(isinstance(v, int) and not isinstance(v, bool) for v in value)):
        parts = list(value)
    else:
        raise ManifestError(where, _FRAMES_EXPECTED, value)
    start, stop = parts[0], parts[1]
    step = parts[2] if len(parts) == 3 else 1
    if start < 0 or stop <= start or step < 1:
        raise ManifestError(where, "frames start >= 0, stop > start and step >= 1", value)
    return range(start, stop, step)


_FRAMES_EXPECTED = ('frames as "start:stop[:step]" (stop excluded), a frame number, '
                    '[start, stop(, step)] or "all"')


def check_pattern(pattern: Any, where: str, allowed: tuple[str, ...]) -> str:
    """Check an output pattern's placeholders (``{frame:04d}`` and the like)."""
    if not isinstance(pattern, str) or not pattern.strip():
        raise ManifestError(where, "an output path pattern such as " + DEFAULT_OUTPUT, pattern)
    sample = {"scene": "s", "dir": "d", "camera": "c", "params": "p", "size": "1x1",
              "width": 1, "height": 1, "frame": 1, "time": 0.5, "aov": "color"}
    try:
        fields = [(name, spec, conv) for _, name, spec, conv in
                  string.Formatter().parse(pattern) if name is not None]
    except ValueError as exc:
        raise ManifestError(where, f"a valid pattern ({exc})", pattern) from None
    for name, spec, conversion in fields:
        if name not in allowed:
            braced = ["{" + a + "}" for a in allowed]
            raise ManifestError(where, "placeholders among " + ", ".join(braced),
                                "{" + name + "}", choices=braced)
        m = _SPEC_RE.fullmatch(spec or "")
        kind = _KIND_OF[name]
        if (conversion is not None or m is None or m.group("type") not in _TYPES[kind]
                or int(m.group("width") or 0) > MAX_FORMAT_WIDTH
                or int(m.group("precision") or 0) > MAX_FORMAT_WIDTH):
            raise ManifestError(where, f"a format for {{{name}}} such as {_SPEC_EXAMPLE[kind]}"
                                f": an alignment (< > ^), a 0, a width and a precision of "
                                f"at most {MAX_FORMAT_WIDTH} and a type among "
                                f"{', '.join(t for t in _TYPES[kind] if t)} (the format "
                                f"given is {quote(spec or '')})", show_got=False)
        try:
            format(sample[name], spec or "")
        except ValueError as exc:
            raise ManifestError(where, f"a valid format for {{{name}}} ({exc})",
                                pattern) from None
    return pattern


# Format specs a pattern may use: no fill character (a fill of '/' or '.' would
# make folders), no sign, width and precision at most MAX_FORMAT_WIDTH (a width
# of 400 million builds a 400 MB name), and only the types of numbers or strings
# (':c' would turn frame 46 into '.').
MAX_FORMAT_WIDTH = 32
_SPEC_RE = re.compile(r"(?P<align>[<>^])?(?P<zero>0)?(?P<width>\d{1,3})?"
                      r"(?:\.(?P<precision>\d{1,3}))?(?P<type>[a-zA-Z%]?)")
_TYPES = {"int": ("", "d", "x", "X", "o", "b"), "float": ("", "f", "e", "g", "%"),
          "str": ("", "s")}
_KIND_OF = {"scene": "str", "dir": "str", "camera": "str", "params": "str", "size": "str",
            "aov": "str", "width": "int", "height": "int", "frame": "int", "time": "float"}
_SPEC_EXAMPLE = {"int": "{frame:04d}", "float": "{time:.3f}", "str": "{scene:>12}"}


# ------------------------------------------------------------------ expansion
def _plan(data: Any, base: Path, source: str, places: _Outputs) -> Plan:
    if not isinstance(data, dict):  # any file: its content is not quoted
        raise ManifestError("/", "a JSON object with a \"scenes\" field", data, summary=True)
    for key in data:
        if key not in FIELDS:
            raise ManifestError.unknown_field("/", key, FIELDS, "manifest field")
    scenes = _scenes(data.get("scenes"))
    frames = parse_frames(data.get("frames", "all"), "/frames")
    cameras = _named_list(data.get("cameras"), "/cameras", "camera overrides", "fields",
                          lambda item, where: _camera(item, where))
    variants = _variants(data)
    sizes = _sizes(data.get("sizes"))
    aovs = _aovs(data.get("aovs", ["color"]))
    bits = data.get("bits", 8)
    if bits not in (8, 16) or isinstance(bits, bool):
        raise ManifestError("/bits", "8 or 16 (bits per channel of colour and normals)", bits)
    compression = data.get("compression", 1)
    if isinstance(compression, bool) or compression not in range(10):
        raise ManifestError("/compression", "a PNG compression level, an integer from 0 "
                            "(none, fastest) to 9 (smallest files)", compression)
    depth_range = _depth_range(data.get("depth_range"))
    backend = data.get("backend", "gl")
    if backend not in BACKENDS:
        raise ManifestError("/backend", "one of " + ", ".join(repr(b) for b in BACKENDS),
                            backend, noun="backend", choices=BACKENDS)
    pattern = check_pattern(data.get("output", DEFAULT_OUTPUT), "/output", PLACEHOLDERS)
    videos = _sequence_specs(data.get("video"), "/video", "video", aovs)
    sheets = _sequence_specs(data.get("contact_sheet"), "/contact_sheet", "contact_sheet", aovs)
    report = data.get("report")
    if report is not None and (not isinstance(report, str) or not report.strip()
                               or not report.endswith(".json")):
        raise ManifestError("/report", "a file name ending in .json for the JSON report",
                            report)

    jobs: list[Job] = []
    groups: dict[tuple, list[Job]] = {}
    common = {"aovs": aovs, "bits": bits, "compression": compression,
              "depth_range": depth_range, "backend": backend}
    for i, entry in enumerate(scenes):
        spath = (base / entry["path"]).resolve() if not Path(entry["path"]).is_absolute() \
            else Path(entry["path"])
        name = entry.get("name") or Path(entry["path"]).stem
        sdir = str(Path(entry["path"]).parent)
        scene_frames = entry.get("frames", frames)
        try:
            raw = Animation.load(spath).data
        except SdfcError as exc:
            jobs.append(_broken(len(jobs), name, str(exc)))
            continue
        for cname, override in cameras:
            for vname, sets in variants:
                try:
                    merged = _apply(raw, override, sets)
                    anim = Animation(merged, str(spath), spath.parent)
                except ManifestError as exc:  # a setting that does not fit this scene
                    jobs.append(_broken(len(jobs), name, f"{exc.with_source(source)} (scene "
                                        f"{entry['path']})", cname, vname))
                    continue
                except SceneError as exc:
                    jobs.append(_broken(len(jobs), name, str(exc), cname, vname))
                    continue
                if not anim.animated:  # a static scene is checked once, not per frame
                    try:
                        anim.scene(0.0)
                    except SceneError as exc:
                        jobs.append(_broken(len(jobs), name, str(exc), cname, vname))
                        continue
                key = _digest(merged)
                numbers = anim.frames if scene_frames is None else scene_frames
                for size in sizes:
                    for frame in numbers:
                        t = anim.time_of(frame)
                        w, h = size or _own_size(anim, t)
                        fields = {"scene": name, "dir": sdir, "camera": cname,
                                  "params": vname, "size": f"{w}x{h}", "width": w,
                                  "height": h, "frame": frame, "time": t}
                        outs = tuple((aov, places.place(_output(pattern, fields, aov),
                                                        "/output"))
                                     for aov in aovs)
                        job = Job(len(jobs), f"{name}/{cname}/{vname}/{w}x{h}/{frame}", name,
                                  cname, vname, frame, t, size, outs, key=key,
                                  source=str(spath), data=merged, **common)
                        jobs.append(job)
                        groups.setdefault((i, cname, vname, size, (w, h)), []).append(job)
    sequences = []
    for (i, cname, vname, _size, (w, h)), members in groups.items():
        members.sort(key=lambda j: j.frame)
        fields = {"scene": members[0].scene, "dir": str(Path(scenes[i]["path"]).parent),
                  "camera": cname, "params": vname, "size": f"{w}x{h}", "width": w,
                  "height": h}
        for spec in videos + sheets:
            out = places.place(spec["output"].format(**fields), spec["where"])
            fps = spec.get("fps") or Animation(members[0].data).fps
            sequences.append(Sequence(spec["kind"], out, tuple(j.index for j in members),
                                      tuple((j.frame, dict(j.outputs)["color"])
                                            for j in members),
                                      fps=float(fps), columns=spec.get("columns", 0),
                                      width=spec.get("width", 160)))
    _check_unique(jobs, sequences)
    report_path = places.place(report, "/report") if report else None
    if report_path:
        check_report(report_path, "/report")
    return Plan(tuple(jobs), tuple(sequences), report_path, source)


def check_report(path: str | os.PathLike, where: str = "--report") -> None:
    """Refuse a report path that would overwrite a file other than an earlier sdfc
    report (a JSON object with the report's fields), or whose name does not end
    in ``.json``."""
    name = quote(str(path), 120)
    if not str(path).endswith(".json"):
        raise ManifestError(where, f"a report file name ending in .json, not {name}",
                            show_got=False)
    target = Path(path)
    if not (target.exists() or target.is_symlink()):
        return
    ok = False
    if target.is_file() and not target.is_symlink():
        try:
            data = files.json_loads(files.read_text(target))
            ok = isinstance(data, dict) and _REPORT_KEYS <= set(data)
        except (SdfcError, ValueError):
            ok = False
    if not ok:
        raise ManifestError(where, f"a report path that is new or holds an earlier sdfc "
                            f"report: {name} is another file, which sdfc does not overwrite",
                            show_got=False)


_REPORT_KEYS = {"status", "manifest", "summary", "jobs"}


def _broken(index: int, scene: str, error: str, camera: str = "-", params: str = "-") -> Job:
    return Job(index, f"{scene}/{camera}/{params}", scene, camera, params, None, None, None, (),
               error=error)


def _output(pattern: str, fields: dict, aov: str) -> str:
    text = pattern.format(aov=aov, **fields)
    path = Path(text)
    ext = EXTENSIONS[aov]
    if "{aov" not in pattern and aov != "color":
        return str(path.with_name(f"{path.stem}.{aov}{ext}"))
    return str(path.with_suffix(ext)) if path.suffix.lower() != ext else text


def _own_size(anim: Animation, time: float) -> tuple[int, int]:
    render = anim.at(time).get("render", {})
    defaults = RenderSettings()
    out = []
    for key in ("width", "height"):
        value = render.get(key, getattr(defaults, key)) if isinstance(render, dict) else None
        out.append(value if isinstance(value, int) and not isinstance(value, bool) else
                   getattr(defaults, key))
    return out[0], out[1]


def _apply(raw: dict, camera: dict, sets: dict[str, tuple[Any, str]]) -> dict:
    """The scene data with a camera override and parameter settings applied (copies
    only what changes)."""
    merged = dict(raw)
    if camera:
        cam = dict(merged.get("camera", {})) if isinstance(merged.get("camera"), dict) else {}
        for key, value in camera.items():
            if value is None:
                cam.pop(key, None)
            else:
                cam[key] = value
        merged["camera"] = cam
    for pointer, (value, where) in sets.items():
        _set_pointer(merged, pointer, value, f"{where}/{_escape(pointer)}")
    return merged


def _set_pointer(data: dict, pointer: str, value: Any, where: str) -> None:
    tokens = [t.replace("~1", "/").replace("~0", "~") for t in pointer.split("/")[1:]]
    container: Any = data
    for depth, token in enumerate(tokens):
        last = depth == len(tokens) - 1
        if isinstance(container, dict):
            if not last and token not in container:
                if depth == 0 and token in _BLOCKS:  # a block the scene leaves out
                    container[token] = {}
                else:
                    raise ManifestError(where, f"a pointer to a value of the scene (no "
                                        f"{quote('/' + '/'.join(tokens[:depth + 1]))} in it)",
                                        pointer)
            key: Any = token
        elif isinstance(container, list) and token.isdigit() and int(token) < len(container):
            key = int(token)
        else:
            raise ManifestError(where, f"a pointer to a value of the scene (no "
                                f"{quote('/' + '/'.join(tokens[:depth + 1]))} in it)", pointer)
        if last:
            container[key] = value
        else:
            child = container[key]
            copy = dict(child) if isinstance(child, dict) else list(child) \
                if isinstance(child, list) else child
            container[key] = copy
            container = copy


_BLOCKS = ("camera", "background", "render", "animation")


def _digest(data: dict) -> str:
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.blake2b(text.encode(), digest_size=12).hexdigest()


def _check_unique(jobs: list[Job], sequences: list[Sequence]) -> None:
    seen: dict[str, str] = {}
    for job in jobs:
        for _, path in job.outputs:
            if path in seen:
                raise ManifestError("/output", f"a pattern that gives each job its own files "
                                    f"(jobs {seen[path]} and {job.id} both write {path}: add "
                                    "placeholders such as {scene}, {camera}, {params}, {size}"
                                    ", {frame})", show_got=False)
            seen[path] = job.id
    for seq in sequences:
        if seq.output in seen:
            raise ManifestError(f"/{seq.kind}", f"an output of its own for each sequence "
                                f"({seq.output} is written twice: add placeholders such as "
                                "{scene}, {camera}, {params}, {size})", show_got=False)
        seen[seq.output] = seq.kind


# ------------------------------------------------------------------ fields
def _scenes(value: Any) -> list[dict]:
    if not isinstance(value, list) or not value:
        raise ManifestError("/scenes", "a non-empty array of scene files (required)", value,
                            show_got=value is not None)
    out = []
    names: set[str] = set()
    for i, item in enumerate(value):
        where = f"/scenes/{i}"
        if isinstance(item, str):
            item = {"path": item}
        if not isinstance(item, dict):
            raise ManifestError(where, "a scene file path or {\"path\": ..., \"name\": ..., "
                                "\"frames\": ...}", item)
        for key in item:
            if key not in SCENE_FIELDS:
                raise ManifestError.unknown_field(where, key, SCENE_FIELDS)
        if not isinstance(item.get("path"), str) or not item["path"].strip():
            raise ManifestError(f"{where}/path", "a scene file path (required)",
                                item.get("path"), show_got="path" in item)
        entry = {"path": item["path"]}
        if "name" in item:
            entry["name"] = _name(item["name"], f"{where}/name")
        if "frames" in item:
            entry["frames"] = parse_frames(item["frames"], f"{where}/frames")
        name = entry.get("name") or Path(item["path"]).stem
        if name in names:
            raise ManifestError(f"{where}/name" if "name" in item else where,
                                f"a scene name of its own ({quote(name)} is used twice: give one "
                                "a \"name\")", item)
        names.add(name)
        out.append(entry)
    return out


def _name(value: Any, where: str) -> str:
    if not isinstance(value, str) or not NAME_RE.match(value):
        raise ManifestError(where, "a name of letters, digits and . _ = + , - (it becomes "
                            "part of file names)", value)
    return value


def _named_list(value: Any, where: str, what: str, noun: str, parse) -> list[tuple[str, Any]]:
    if value is None:
        return [("default", parse({}, where))]
    if not isinstance(value, list) or not value:
        raise ManifestError(where, f"a non-empty array of {what}", value)
    out: list[tuple[str, Any]] = []
    for i, item in enumerate(value):
        here = f"{where}/{i}"
        if not isinstance(item, dict):
            raise ManifestError(here, f"an object with a \"name\" and {noun}", item)
        if "name" not in item:
            raise ManifestError(f"{here}/name", "a name (required)", show_got=False)
        name = _name(item["name"], f"{here}/name")
        if name in [n for n, _ in out]:
            raise ManifestError(f"{here}/name", f"a name of its own ({quote(name)} is used twice)",
                                name)
        out.append((name, parse({k: v for k, v in item.items() if k != "name"}, here)))
    return out


def _camera(item: dict, where: str) -> dict:
    fields = {p.name: p for p in Camera.FIELDS}
    for key, value in item.items():
        if key == "path":
            if value is not None and not isinstance(value, dict):
                raise ManifestError(f"{where}/path", "a camera path object, or null to drop "
                                    "the scene's", value)
        elif key not in fields:
            raise ManifestError.unknown_field(where, key, [*fields, "path"], "camera field")
        elif value is not None and not _animated(value):
            try:
                fields[key].check(value, f"{where}/{key}")
            except SceneError as exc:
                raise ManifestError(exc.path, exc.expected, exc.got, show_got=exc.show_got,
                                    noun=exc.noun, choices=exc.choices) from None
    return item


def _animated(value: Any) -> bool:
    return isinstance(value, dict) or (isinstance(value, list)
                                       and any(isinstance(v, (dict, list)) for v in value))


def _variants(data: dict) -> list[tuple[str, dict[str, tuple[Any, str]]]]:
    """(name, {pointer: (value, manifest path of the setting)}) of every parameter set."""
    def parse(item: dict, where: str) -> dict:
        """The settings of one parameter set."""
        for key in item:
            if key != "set":
                raise ManifestError.unknown_field(where, key, ("name", "set"))
        sets = item.get("set", {})
        if not isinstance(sets, dict):
            raise ManifestError(f"{where}/set", "an object of JSON pointer -> value", sets)
        for pointer in sets:
            _check_pointer(pointer, f"{where}/set")
        return sets

    named = [(n, {k: (v, f"/params/{i}/set") for k, v in s.items()}) for i, (n, s) in
             enumerate(_named_list(data.get("params"), "/params", "parameter sets",
                                   "\"set\"", parse))]
    sweep = data.get("sweep")
    if sweep is None:
        return named
    if not isinstance(sweep, dict) or not sweep:
        raise ManifestError("/sweep", "an object of JSON pointer -> array of values", sweep)
    axes = []
    for pointer, values in sweep.items():
        where = f"/sweep/{_escape(pointer)}"
        _check_pointer(pointer, "/sweep")
        if not isinstance(values, list) or not values:
            raise ManifestError(where, "a non-empty array of values", values)
        label = pointer.rsplit("/", 1)[-1]
        axes.append([(f"{label}={_label(v)}", pointer, v) for v in values])
    out = []
    for name, sets in named:
        for combo in itertools.product(*axes):
            merged = dict(sets)
            merged.update({pointer: (v, "/sweep") for _, pointer, v in combo})
            label = ",".join(lbl for lbl, _, _ in combo)
            out.append((label if name == "default" else f"{name},{label}", merged))
    return out


def _check_pointer(pointer: str, where: str) -> None:
    if not isinstance(pointer, str) or not pointer.startswith("/") or pointer == "/":
        raise ManifestError(where, "JSON pointers into the scene file such as "
                            "/scene/children/1/radius", pointer)


def _label(value: Any) -> str:
    if isinstance(value, list):
        return "_".join(_label(v) for v in value)
    if isinstance(value, float):
        text = f"{value:g}"
    else:
        text = json.dumps(value, separators=(",", ":"))
    return re.sub(r"[^A-Za-z0-9._+-]", "-", text)


def _sizes(value: Any) -> list[tuple[int, int] | None]:
    if value is None:
        return [None]
    if not isinstance(value, list) or not value:
        raise ManifestError("/sizes", "a non-empty array of sizes (\"WIDTHxHEIGHT\" or "
                            "[width, height])", value)
    out: list[tuple[int, int] | None] = []
    for i, item in enumerate(value):
        size = parse_size(item, f"/sizes/{i}")
        if size in out:
            raise ManifestError(f"/sizes/{i}", "a size listed once", item)
        out.append(size)
    return out


def parse_size(item: Any, where: str) -> tuple[int, int]:
    """``"WIDTHxHEIGHT"`` (``settings.parse_size``) or ``[w, h]`` as a (w, h)
    pair of pixel counts."""
    pair = (isinstance(item, list) and len(item) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) for v in item))
    try:
        if pair:
            return check_size(item[0], item[1], item)
        if isinstance(item, str):
            return settings_parse_size(item)
    except SizeError as exc:
        if not exc.malformed:
            raise ManifestError(where, exc.expected, item) from None
    raise ManifestError(where, f"a size \"{SIZE_FORM}\" or [width, height]", item)


def _aovs(value: Any) -> tuple[str, ...]:
    if not isinstance(value, list) or not value:
        raise ManifestError("/aovs", "a non-empty array of AOVs among " + ", ".join(AOVS),
                            value)
    for i, item in enumerate(value):
        if item not in AOVS:
            raise ManifestError(f"/aovs/{i}", "one of " + ", ".join(AOVS), item, noun="AOV",
                                choices=AOVS)
        if item in value[:i]:
            raise ManifestError(f"/aovs/{i}", "an AOV listed once", item)
    return tuple(value)


def _depth_range(value: Any) -> tuple[float, float] | None:
    if value is None:
        return None
    ok = (isinstance(value, list) and len(value) == 2
          and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
          and 0 <= value[0] < value[1])
    if not ok:
        raise ManifestError("/depth_range", "[near, far] with 0 <= near < far (ray distances "
                            "mapped to 0 and 65535)", value)
    return float(value[0]), float(value[1])


def _sequence_specs(value: Any, where: str, kind: str, aovs: tuple[str, ...]) -> list[dict]:
    if value is None:
        return []
    items = value if isinstance(value, list) else [value]
    allowed = ("output", "fps") if kind == "video" else ("output", "columns", "width")
    out = []
    for i, item in enumerate(items):
        here = f"{where}/{i}" if isinstance(value, list) else where
        if not isinstance(item, dict):
            raise ManifestError(here, "an object with an \"output\" pattern", item)
        for key in item:
            if key not in allowed:
                raise ManifestError.unknown_field(here, key, allowed)
        if "color" not in aovs:
            raise ManifestError(here, "\"color\" among the aovs (it is made of the colour "
                                "frames)", show_got=False)
        pattern = check_pattern(item.get("output"), f"{here}/output", SEQUENCE_PLACEHOLDERS)
        spec: dict = {"kind": kind, "output": pattern, "where": f"{here}/output"}
        suffix = Path(pattern).suffix.lower()
        if kind == "video" and suffix not in VIDEO_FORMATS:
            raise ManifestError(f"{here}/output", "a file name ending in "
                                + " or ".join(VIDEO_FORMATS), pattern)
        if kind == "contact_sheet" and suffix != ".png":
            raise ManifestError(f"{here}/output", "a file name ending in .png", pattern)
        for key, ok, want in _SEQUENCE_NUMBERS:
            if key in item:
                v = item[key]
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not ok(v):
                    raise ManifestError(f"{here}/{key}", want, v)
                spec[key] = v
        out.append(spec)
    return out


_SEQUENCE_NUMBERS = (
    ("fps", lambda v: 0 < v <= 1000, "frames per second, > 0 and <= 1000"),
    ("columns", lambda v: isinstance(v, int) and v >= 1, "an integer >= 1"),
    ("width", lambda v: isinstance(v, int) and 8 <= v <= MAX_SIZE,
     f"a thumbnail width in pixels, an integer >= 8 and <= {MAX_SIZE}"),
)

