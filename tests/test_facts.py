"""Each fact of sdfc is declared once in the code, and everything that quotes
it quotes that declaration: the command line's help, the JSON Schema that
``sdfc schema`` prints, the generated GLSL, the live view's page, and the
README and docs/ pages.

The facts: the sizes from which ``auto`` builds grids (accel.GROUP_MIN,
BLEND_MIN), the accel strategies, the tracers and shadings (in the order of
the shader constants), the AOV names, the row width of the data textures
(accel.TEX_WIDTH), the default image size and the exit codes.  Where prose
quotes a fact, the tests find every place it is written (by the phrase that
writes it) and compare it with the code; each test also asserts that it found
the places it knows, so that a reworded page cannot make it pass vacuously.
"""

from __future__ import annotations

import json
import re
import signal
from functools import cache
from pathlib import Path

import msgspec
import pytest
from click.testing import CliRunner

import sdfc
from sdfc.batch import runner
from sdfc.compiler import accel
from sdfc.compiler.accel import build
from sdfc.core import errors, outputs
from sdfc.frontend import settings

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# The source that must not restate a fact (its declarations aside).
SOURCES = sorted([*(ROOT / "sdfc").rglob("*.py"), *(ROOT / "shaders").iterdir()])
COMMANDS = ("batch", "check", "compile", "info", "mesh", "ops", "render", "schema", "view")
NUMBERS = {"two": 2, "three": 3, "four": 4, "five": 5, "six": 6}


def rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def flat(text: str) -> str:
    """``text`` with every run of white space one space (help text is wrapped)."""
    return " ".join(text.split())


@cache
def help_text(*command: str) -> str:
    """What ``sdfc COMMAND --help`` prints, white space made single."""
    from sdfc import cli

    res = CliRunner().invoke(cli.main, [*command, "--help"], prog_name="sdfc")
    assert res.exit_code == 0, res.output
    return flat(res.output)


def all_help() -> dict[str, str]:
    return {"sdfc --help": help_text(), **{f"sdfc {c} --help": help_text(c) for c in COMMANDS}}


@cache
def schema() -> dict:
    """The JSON Schema as ``sdfc schema`` prints it."""
    from sdfc import cli

    res = CliRunner().invoke(cli.main, ["schema"], prog_name="sdfc")
    assert res.exit_code == 0, res.output
    return json.loads(res.output)


def render_schema(field: str) -> dict:
    return schema()["properties"]["render"]["properties"][field]


def descriptions(node: object) -> list[str]:
    """Every ``description`` of the schema."""
    if isinstance(node, dict):
        out = [node["description"]] if isinstance(node.get("description"), str) else []
        return out + [d for v in node.values() for d in descriptions(v)]
    if isinstance(node, list):
        return [d for v in node for d in descriptions(v)]
    return []


def page_texts() -> dict[str, str]:
    return {rel(p): p.read_text() for p in PAGES}


def everywhere() -> dict[str, str]:
    """Each text that quotes facts: the help of every command, the schema's
    descriptions, the pages (the pages' prose with white space made single)."""
    return {**all_help(), "sdfc schema": flat(" ".join(descriptions(schema()))),
            **{k: flat(v) for k, v in page_texts().items()}}


def quoted(pattern: str) -> list[tuple[str, str]]:
    """(where, group 1) of every match of ``pattern`` in ``everywhere()``."""
    return [(where, m.group(1)) for where, text in everywhere().items()
            for m in re.finditer(pattern, text)]


def section(text: str, heading: str) -> str:
    """The body of the Markdown section ``heading`` (to the next heading of its level)."""
    m = re.search(rf"^(#+) {re.escape(heading)}\n(.*?)(?=^\1 |\Z)", text, re.M | re.S)
    assert m, f"no section '{heading}'"
    return m.group(2)


def choice_list(names) -> str:
    """How click shows a choice option's values: ``[a|b|c]``."""
    return "[" + "|".join(names) + "]"


# ------------------------------------------------------------------ GROUP_MIN and BLEND_MIN
def test_the_grid_thresholds_are_quoted_from_accel():
    assert build.GROUP_MIN == accel.GROUP_MIN and build.BLEND_MIN == accel.BLEND_MIN
    for phrase, value in ((r"(\d+) or more primitives", accel.GROUP_MIN),
                          (r"(\d+) or more point blobs", accel.BLEND_MIN),
                          (r"GROUP_MIN`? is (\d+)", accel.GROUP_MIN),
                          (r"BLEND_MIN`? is (\d+)", accel.BLEND_MIN)):
        found = quoted(phrase)
        wrong = [(where, n) for where, n in found if int(n) != value]
        assert not wrong, f"{phrase} should be {value}: {wrong}"
        if "or more" in phrase:
            places = {where for where, _ in found}
            assert {"sdfc compile --help", "sdfc schema", "docs/large-scenes.md",
                    "docs/scene-format.md"} <= places, places


def test_auto_builds_a_grid_from_the_thresholds_the_help_quotes():
    """What the help says is what the compiler does (no GL: compiling only)."""

    def groups(node) -> int:
        return len(sdfc.Scene(node).program.groups)

    spheres = [sdfc.sphere(radius=0.1).translate((0.3 * i, 0.0, 0.0))
               for i in range(accel.GROUP_MIN)]
    assert groups(sdfc.union(*spheres[:-1])) == 0
    assert groups(sdfc.union(*spheres)) == 1
    blobs = [sdfc.blob(centre=(0.3 * i, 0.0, 0.0), radius=0.5) for i in range(accel.BLEND_MIN)]
    assert groups(sdfc.blend(*blobs[:-1])) == 0
    assert groups(sdfc.blend(*blobs)) == 1


# ------------------------------------------------------------------ accel strategies
def test_the_accel_strategies_are_one_tuple():
    names = accel.STRATEGIES
    assert build.STRATEGIES is names
    (param,) = [p for p in settings.RenderSettings.FIELDS if p.name == "accel"]
    assert tuple(param.choices) == names
    assert render_schema("accel")["enum"] == list(names)
    assert choice_list(names) in help_text("compile")
    # Each strategy's description, in the tuple's order, in the help and the schema.
    described = ", ".join(f"{n} (" for n in names)
    for text in (help_text("compile"), render_schema("accel")["description"]):
        at = [text.find(f"{n} (") for n in names]
        assert -1 not in at and at == sorted(at), (described, text)
    large = section((ROOT / "docs" / "large-scenes.md").read_text(), "What becomes a grid")
    assert re.findall(r"^- `(\w+)`", large, re.M) == list(names)
    fmt = (ROOT / "docs" / "scene-format.md").read_text()
    assert "one of " + ", ".join(f"'{n}'" for n in names) in fmt
    for where, name in quoted(r"--accel (\w+)") + quoted(r"\baccel=\"(\w+)\""):
        assert name in names, f"{where}: --accel {name}"


def test_the_strategies_are_declared_nowhere_else():
    pattern = re.compile(r"auto\W{1,6}(?:inline\W{1,6}grid|grid\W{1,6}inline)\b")
    found = [rel(p) for p in SOURCES if pattern.search(p.read_text())]
    assert not found, f"the accel strategies written out again in {found}"


# ------------------------------------------------------------------ tracers and shadings
def test_the_tracers_and_shadings_are_the_settings():
    for field, names, command in (("tracer", settings.TRACERS, ("render", "check")),
                                  ("shading", settings.SHADINGS, ("render",))):
        assert render_schema(field)["enum"] == list(names)
        for c in command:
            assert f"--{field} {choice_list(names)}" in help_text(c), c
        for where, name in (quoted(rf"--{field} (\w+)") + quoted(rf"\b{field}=\"(\w+)\"")
                            + quoted(rf"\"{field}\": \"(\w+)\"")):
            assert name in names, f"{where}: {field} {name}"
    readme = flat((ROOT / "README.md").read_text())
    assert f"--tracer {'|'.join(settings.TRACERS)}" in readme
    tracers = section((ROOT / "docs" / "rendering.md").read_text(), "Tracers")
    count = re.search(r"The (\w+) tracers", tracers).group(1)
    assert NUMBERS[count] == len(settings.TRACERS)
    assert set(re.findall(r"^- `(\w+)`", tracers, re.M)) == set(settings.TRACERS)


def test_the_shader_constants_are_the_settings_order():
    """The generated constants number the tuples; every name a shader uses is
    one of them, and every numbered list of them in a comment is their order."""
    src = sdfc.compile(sdfc.Scene(sdfc.sphere()), target="glsl")
    for kind, names in (("TRACER", settings.TRACERS), ("SHADING", settings.SHADINGS)):
        for i, name in enumerate(names):
            assert f"const int SDC_{kind}_{name.upper()} = {i};" in src
    used = {"TRACER": set(), "TRACING": set(), "SHADING": set()}
    lists = []
    for path in SOURCES:
        text = path.read_text()
        for kind, name in re.findall(r"\bSDC_(TRACER|TRACING|SHADING)_([A-Z]+)\b", text):
            used[kind].add(name.lower())
        for mode, items in re.findall(r"sdc_(tracer|shading):? \(?(\d \w+(?:, \d \w+)+)",
                                      flat(re.sub(r"^\s*(//|#)", " ", text, flags=re.M))):
            lists.append((rel(path), mode, items))
    assert used["TRACER"] | used["TRACING"] <= set(settings.TRACERS), used
    assert used["SHADING"] <= set(settings.SHADINGS), used
    assert len(lists) >= 3, lists
    for where, mode, items in lists:
        names = settings.TRACERS if mode == "tracer" else settings.SHADINGS
        for item in items.split(", "):
            i, name = item.split(" ")
            assert names[int(i)] == name.replace("colour", "color"), (where, mode, items)


def test_the_view_receives_the_tracers_and_shadings():
    from sdfc.view import page

    html = page.page({"id": 0, "base": None, "build": None, "controls": [], "error": None},
                     "facts")
    config = json.loads(re.search(r"const SDC = (\{.*?\});\n", html).group(1))
    assert config["tracers"] == list(settings.TRACERS)
    assert config["shadings"] == list(settings.SHADINGS)
    template = (ROOT / "shaders" / "view.html").read_text()
    options = set(re.findall(r"<option[^>]*>(\w+)</option>", template))
    assert not options & {*settings.TRACERS, *settings.SHADINGS}, options


def test_the_tracers_are_declared_nowhere_else():
    names = settings.TRACERS
    pattern = re.compile(r"\b" + r"\W{1,20}".join(names) + r"\b")
    found = [rel(p) for p in SOURCES if pattern.search(p.read_text())]
    assert found == ["sdfc/frontend/settings.py"], found


# ------------------------------------------------------------------ AOVs
def test_the_aov_names_are_the_outputs():
    accepted = {"color", *outputs.AOV_GROUPS, *outputs.AOVS}
    single = [a for a in outputs.AOVS if a not in ("color", "normal", *outputs.AOV_GROUPS)]
    text = help_text("render")
    aov_help = text[text.index("--aov"):]
    for name in accepted:
        assert re.search(rf"\b{name}\b", aov_help), name
    assert "single files: " + ", ".join(single) in aov_help
    files = re.findall(r"OUT\.(\w+)\.(png|npy)", aov_help)
    assert files and all(outputs.EXTENSIONS[n] == f".{ext}" for n, ext in files), files
    # docs/batch.md: one row per AOV.
    batch = section((ROOT / "docs" / "batch.md").read_text(), "AOVs")
    rows = re.findall(r"^\| `(\w+)` \|", batch, re.M)
    assert sorted(rows) == sorted(outputs.AOVS)
    # docs/rendering.md: the --aov names, the files each writes, the single files.
    aovs = section((ROOT / "docs" / "rendering.md").read_text(), "AOVs")
    table = re.findall(r"^\| `(\w+)` \| (.*) \|$", aovs, re.M)
    assert {n for n, _ in table} == {"color", "normal", *outputs.AOV_GROUPS}, table
    for name, cell in table:
        files = re.findall(r"`OUT((?:\.\w+)?)\.(?:png|npy)`", cell)
        assert sorted(f.lstrip(".") or "color" for f in files) == sorted(
            outputs.AOV_GROUPS.get(name, (name,))), (name, files)
    sentence = re.search(r"The single files (.*?) may be", flat(aovs)).group(1)
    assert re.findall(r"`(\w+)`", sentence) == single
    for _where, names in quoted(r"--aov ([a-z_,]+)"):
        outputs.expand_aovs(names.split(","))  # raises on a name it does not know


# ------------------------------------------------------------------ TEX_WIDTH
TEXEL_SPLIT = re.compile(r"\b(\w+) & (\d+), \1 >> (\d+)\b")


def test_the_row_width_is_tex_width():
    assert build.TEX_WIDTH == accel.TEX_WIDTH == 1 << accel.TEX_SHIFT
    found = quoted(r"(\d[\d,]*) texels a row")
    assert not [f for f in found if int(f[1].replace(",", "")) != accel.TEX_WIDTH], found
    assert {"sdfc compile --help", "docs/exports.md"} <= {w for w, _ in found}, found
    # Nothing in the source writes the mask or the shift as a number.
    literal = re.compile(rf"&\s*{accel.TEX_WIDTH - 1}\b|>>\s*{accel.TEX_SHIFT}\b")
    found = [rel(p) for p in SOURCES if literal.search(p.read_text())]
    assert not found, f"TEX_WIDTH's mask or shift written as a number in {found}"


def test_the_generated_glsl_splits_texel_indices_by_tex_width(tmp_path):
    from sdfc import cli
    from sdfc.glsl import codegen

    spheres = [sdfc.sphere(radius=0.1).translate((0.3 * i, 0.0, 0.0)) for i in range(30)]
    scene = sdfc.Scene(sdfc.union(*spheres))
    assert scene.program.groups and scene.program.table.shape[1:] == (accel.TEX_WIDTH, 4)
    sources = {"glsl": scene.compile("glsl"), "webgl2": scene.compile("webgl2"),
               "blocks": codegen.BLOCKS_MAIN}
    for name, src in sources.items():
        splits = TEXEL_SPLIT.findall(src)
        assert splits, name
        assert {(int(m), int(s)) for _, m, s in splits} == {(accel.TEX_WIDTH - 1,
                                                             accel.TEX_SHIFT)}, name
    path = tmp_path / "grid.json"
    path.write_text(scene.to_json())
    res = CliRunner().invoke(cli.main, ["compile", str(path), "--no-validate", "-o",
                                        str(tmp_path / "grid.frag"), "--table",
                                        str(tmp_path / "grid.table")], prog_name="sdfc")
    assert res.exit_code == 0, res.output
    assert (tmp_path / "grid.table").stat().st_size % (accel.TEX_WIDTH * 16) == 0


# ------------------------------------------------------------------ default size
def test_the_default_size_is_the_settings():
    w, h = settings.DEFAULT_SIZE
    assert (settings.RenderSettings().width, settings.RenderSettings().height) == (w, h)
    assert (render_schema("width")["default"], render_schema("height")["default"]) == (w, h)
    assert f"else {w}x{h}" in help_text("render")
    fmt = (ROOT / "docs" / "scene-format.md").read_text()
    for field, value in (("width", w), ("height", h)):
        assert re.search(rf"^\| `{field}` \| [^|]* \| {value} \|", fmt, re.M), field
    scene = sdfc.loads(json.dumps({"scene": {"op": "sphere"}}))
    assert (scene.settings.width, scene.settings.height) == (w, h)


def test_one_parser_of_sizes(tmp_path):
    """WIDTHxHEIGHT is read by settings.parse_size alone: the CLI's --size and a
    manifest's sizes refuse what it refuses, with its words."""
    from sdfc import cli
    from sdfc.batch import manifest

    assert settings.parse_size(" 800x600 ") == (800, 600)
    for bad in ("800", "800x", "x600", "800X600", "8e2x600", "-8x6", "800x600x2"):
        with pytest.raises(settings.SizeError, match=settings.SIZE_FORM):
            settings.parse_size(bad)
    top = settings.MAX_SIZE
    for bad in ("0x600", f"{top + 1}x1"):
        with pytest.raises(settings.SizeError, match=f"between 1 and {top} pixels"):
            settings.parse_size(bad)
    assert settings.parse_size(f"{top}x1") == (top, 1)
    for text in ("800X600", f"{top + 1}x1"):
        with pytest.raises(settings.SizeError) as exc:
            settings.parse_size(text)
        res = CliRunner().invoke(cli.main, ["render", "a.json", "--size", text],
                                 prog_name="sdfc")
        assert res.exit_code == errors.UsageError.exit_code
        assert f"--size: {exc.value}" in res.output
        if not exc.value.malformed:
            with pytest.raises(errors.ManifestError, match=exc.value.expected):
                manifest.parse_size(text, "/sizes/0")
    assert manifest.parse_size([3, 4], "/sizes/0") == (3, 4)
    pattern = re.compile(r"""split\(["']x["']\)|\(\\d\+\)x\(\\d\+\)|\[0-9\]\+\)x\(""")
    scripts = [*(ROOT / "bench").glob("*.py"), *(ROOT / "scripts").glob("*.py")]
    found = [rel(p) for p in [*SOURCES, *scripts] if pattern.search(p.read_text())]
    assert found == ["sdfc/frontend/settings.py"], found


@pytest.mark.parametrize("record", [settings.Camera, settings.Light, settings.Background,
                                    settings.RenderSettings], ids=lambda r: r.__name__)
def test_each_record_s_defaults_are_its_fields(record):
    """The record's defaults (Python) are its Param rows' (files, schema, docs)."""
    params = {p.name: p for p in record.FIELDS}
    fields = msgspec.structs.fields(record)
    assert [f.name for f in fields] == list(params)
    for f in fields:
        assert f.default == params[f.name].default, f.name


# ------------------------------------------------------------------ exit codes
def _error_classes() -> list[type]:
    import sdfc.compiler.verify  # noqa: F401  (the classes the CLI can meet)
    import sdfc.core.formulas  # noqa: F401
    import sdfc.view.build  # noqa: F401

    out, todo = [], [errors.SdfcError]
    while todo:
        cls = todo.pop()
        out.append(cls)
        todo += cls.__subclasses__()
    return out


def test_the_exit_codes_are_the_table():
    codes = errors.EXIT_CODES
    for cls in _error_classes():
        assert cls.exit_code in codes, cls
    assert errors.CHECK_FAILED in codes and 0 in codes
    text = help_text()
    for code, meaning in codes.items():
        assert f"{code} {flat(meaning)}" in text, code
    signals = (f"Ctrl-C: {errors.SIGNAL_BASE + signal.SIGINT}, "
               f"SIGTERM: {errors.SIGNAL_BASE + signal.SIGTERM}")
    assert f"{errors.SIGNAL_BASE} + N stopped by signal N ({signals})" in text
    readme = section((ROOT / "README.md").read_text(), "Exit codes")
    table = re.search(r"^\| code \| meaning \|\n\|[- |]+\|\n((?:\|.*\n)+)", readme, re.M)
    rows = re.findall(r"^\| ([\w +]+?) \| (.*) \|$", table.group(1), re.M)
    assert [c for c, _ in rows] == [*map(str, codes), f"{errors.SIGNAL_BASE} + N"]
    assert f"({signals})" in rows[-1][1]
    # Every "exit code N" of the help and the pages is a code of the table.
    found = quoted(r"\b[Ee]xit(?:s| code| status|s with code|s with| with)? (\d+)\b(?! \+)")
    assert not [f for f in found if int(f[1]) not in codes], found
    assert len({w for w, _ in found}) >= 4, found
    for where, listed in quoted(r"Exit codes: ([^.]*)"):
        numbers = [int(n) for n in re.findall(r"(?:^|, )(\d+) (?!\+)", listed)]
        assert numbers and set(numbers) <= set(codes), (where, listed)


def test_the_commands_exit_with_the_table_s_codes(tmp_path):
    from sdfc import cli

    def run(*args: str) -> int:
        return CliRunner().invoke(cli.main, list(args), prog_name="sdfc").exit_code

    assert run("ops") == 0
    assert run("render", str(tmp_path / "missing.json")) == errors.SdfcError.exit_code
    assert run("render", str(ROOT / "scenes" / "showcase.json"), "--size", "0x9",
               "-o", str(tmp_path / "x.png")) == errors.UsageError.exit_code


def test_the_reap_time_is_quoted_from_the_batch_runner():
    found = re.findall(r"get (\d+(?:\.\d+)?) s to end", (ROOT / "docs" / "batch.md").read_text())
    assert found == [f"{runner.REAP_SECONDS:g}"]
