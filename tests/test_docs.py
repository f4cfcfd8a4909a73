"""The README and the pages of docs/ as the tests read them.

Every fenced code block runs, or says why it does not:

- ``sh``, ``bash`` or ``shell``: each line is an sdfc command (``sdfc ...`` or
  ``python -m sdfc ...``; a trailing backslash continues a line, ``#`` starts a
  comment).  It runs for real, in a subprocess, in a scratch folder that holds
  copies of scenes/ and examples/, and must exit 0.  To stay quick, the copies'
  render sizes and manifest sizes are shrunk to at most SIDE pixels a side, and so
  is every ``--size`` a command gives; ``sdfc mesh`` gets at most CELLS cells along
  a side (CELLS when it names neither ``--cells`` nor ``--resolution``) and
  ``sdfc check`` a small ``--size``.
- ``python``: executed; the blocks of a page run in order, in one namespace, in
  the scratch folder of the page's commands.
- ``json``: a scene file (a ``"scene"`` key: it must load, animated or not), a
  node (an ``"op"`` key: it must load as a scene's root) or a manifest (a
  ``"scenes"`` key: it must plan).  ``<!-- file: NAME -->`` on the line before it
  writes it (shrunk as above) into the scratch folder for the page's later blocks.
- ``glsl``: a helper in the GLSL subset sdfc translates: it must pass the
  translator's checks (``sdfc.core.formulas``) and glslangValidator (with a
  stub ``main``).  ``<!-- file: NAME -->`` writes it out for the page's later blocks.
- ``text`` or ``output``: what a command prints; not run.
- ``console``, or any block right after ``<!-- not run: REASON -->``: commands
  that are not run here (they need root, a browser, or minutes); the marker's
  reason is required.

Any other block (no language, another language, an indented code block) fails.

Also: every relative link and image of a page exists (and its ``#anchor`` is a
heading or an anchor of the page it points to), every repository path written as
inline code exists, every dotted ``sdfc.`` name written as inline code resolves,
and the generated tables (between ``<!-- begin generated: KEY -->`` and
``<!-- end generated: KEY -->``) are what their generator gives now: the table of
operations as ``sdfc ops --markdown`` prints it, the settings' fields as they
declare them.  ``python tests/test_docs.py --write`` rewrites the generated tables.
"""

from __future__ import annotations

import importlib
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# Pages another part of the project writes: a link to one is accepted while it is
# absent (it is checked like any other once it exists).
PENDING = {"docs/benchmarks.md"}

SIDE = 48          # largest image side of the commands the docs run
CELLS = 32         # most cells along a side of the meshes they make
README_LINES = 420  # the README is a guide, not the reference

RUN_SHELL = {"sh", "bash", "shell"}
OUTPUT = {"text", "output"}
NOT_RUN = {"console"}
REPO_TOP = ("sdfc", "scenes", "examples", "shaders", "tests", "bench", "scripts", "docs", ".ci")
REPO_FILES = ("bootstrap.sh", "pyproject.toml", "README.md")


def rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


# ------------------------------------------------------------------ parsing
@dataclass
class Block:
    page: str
    line: int          # 1-based line of the opening fence
    lang: str
    text: str
    marker: str        # the HTML comment on the line before the fence, if any

    @property
    def where(self) -> str:
        return f"{self.page}:{self.line}"

    @property
    def not_run(self) -> str | None:
        """The reason this block is not run, or None."""
        m = re.fullmatch(r"<!--\s*not run:\s*(.*?)\s*-->", self.marker)
        if m:
            return m.group(1)
        return "console" if self.lang in NOT_RUN else None

    @property
    def file(self) -> str | None:
        m = re.fullmatch(r"<!--\s*file:\s*(\S+)\s*-->", self.marker)
        return m.group(1) if m else None


FENCE = re.compile(r"^(\s*)(`{3,}|~{3,})\s*([\w+-]*)\s*$")


def parse(text: str, page: str = "<page>") -> tuple[list[Block], list[str], list[str]]:
    """The fenced blocks of a page, its prose lines (code blocks blanked), and the
    problems found while reading it (unclosed fences, indented code blocks)."""
    lines = text.split("\n")
    blocks: list[Block] = []
    prose: list[str] = []
    problems: list[str] = []
    i = 0
    last = ""          # the last non-blank prose line
    last_top = ""      # the last non-blank prose line that is not indented
    blank_before = True
    while i < len(lines):
        line = lines[i]
        m = FENCE.match(line)
        if m:
            indent, fence, lang = m.groups()
            body = []
            j = i + 1
            close = re.compile(re.escape(fence[0]) + "{" + str(len(fence)) + ",}")
            while j < len(lines) and not close.fullmatch(lines[j].strip()):
                body.append(lines[j][len(indent):] if lines[j].startswith(indent) else lines[j])
                j += 1
            if j == len(lines):
                problems.append(f"{page}:{i + 1}: a code fence that is never closed")
            blocks.append(Block(page, i + 1, lang.lower(), "\n".join(body) + "\n",
                                last.strip() if last.strip().startswith("<!--") else ""))
            prose.extend([""] * (j + 1 - i))
            i = j + 1
            last, blank_before = "", False
            continue
        if line.strip():
            indented = len(line) - len(line.lstrip(" \t")) >= 4 or line.startswith("\t")
            in_list = bool(re.match(r"\s*([-*+]|\d+[.)])\s", last_top))
            if indented and blank_before and not in_list:
                problems.append(f"{page}:{i + 1}: an indented code block: fence it with its "
                                "language (see tests/test_docs.py)")
            last = line
            if not line.startswith((" ", "\t")):
                last_top = line
            blank_before = False
        else:
            blank_before = True
        prose.append(line)
        i += 1
    return blocks, prose, problems


def kind(block: Block) -> str:
    """run-shell, run-python, json, output, not-run, or a problem (a sentence)."""
    if block.not_run is not None:
        if not block.not_run:
            return f"{block.where}: a 'not run' marker without its reason"
        return "not-run"
    if block.lang in RUN_SHELL:
        return "run-shell"
    if block.lang == "python":
        return "run-python"
    if block.lang == "json":
        return "json"
    if block.lang == "glsl":
        return "glsl"
    if block.lang in OUTPUT:
        return "output"
    what = f"language '{block.lang}'" if block.lang else "no language"
    return (f"{block.where}: a code block with {what}: make it sh, python or json (run), "
            "glsl (checked), text (output) or console / <!-- not run: REASON --> (not run)")


def check_glsl(block: Block, folder: Path) -> None:
    """A helper: translated by sdfc, accepted by glslangValidator."""
    from sdfc.core.formulas import Library
    from sdfc.glsl.validate import validate

    Library({block.where: block.text})
    validate("#version 330 core\nout vec4 sdc_out;\n" + block.text
             + "\nvoid main() { sdc_out = vec4(0.0); }\n")
    if block.file:
        (folder / block.file).write_text(block.text)


# ------------------------------------------------------------------ commands
def commands(text: str, where: str = "<block>") -> list[list[str]]:
    """The sdfc argument lists of a shell block."""
    out = []
    logical = ""
    for raw in text.split("\n"):
        logical += raw
        if logical.endswith("\\"):
            logical = logical[:-1] + " "
            continue
        tokens = shlex.split(logical, comments=True)
        logical = ""
        if not tokens:
            continue
        if tokens[0] == "sdfc":
            args = tokens[1:]
        elif tokens[:3] == ["python", "-m", "sdfc"]:
            args = tokens[3:]
        else:
            raise AssertionError(f"{where}: `{' '.join(tokens)}` is not an sdfc command: "
                                 "mark the block as not run (console) or write it as one")
        if args and args[0] == "view":
            raise AssertionError(f"{where}: `sdfc view` serves until stopped: mark the "
                                 "block as not run")
        out.append(args)
    return out


def small_size(text: str) -> str:
    m = re.fullmatch(r"(\d+)x(\d+)", text)
    if not m:
        return text
    w, h = int(m.group(1)), int(m.group(2))
    s = min(1.0, SIDE / max(w, h))
    return f"{max(1, round(w * s))}x{max(1, round(h * s))}"


def quick(args: list[str]) -> list[str]:
    """``args`` with the sizes shrunk (see the module docstring)."""
    out: list[str] = []
    it = iter(args)
    for a in it:
        if a == "--size":
            out += [a, small_size(next(it, ""))]
        elif a.startswith("--size="):
            out.append("--size=" + small_size(a[7:]))
        elif a == "--cells":
            out += [a, str(min(CELLS, int(next(it, str(CELLS)))))]
        elif a.startswith("--cells="):
            out.append(f"--cells={min(CELLS, int(a[8:]))}")
        else:
            out.append(a)
    names = {a.split("=")[0] for a in out}
    if out[:1] == ["mesh"] and not names & {"--cells", "--resolution"}:
        out += ["--cells", str(CELLS)]
    if out[:1] == ["check"] and "--size" not in names:
        out += ["--size", f"{SIDE}x{SIDE * 3 // 4}"]
    return out


def shrink(data):
    """A scene file's or a manifest's JSON with its image sizes at most SIDE a side."""
    if not isinstance(data, dict):
        return data
    data = dict(data)
    render = data.get("render")
    if isinstance(render, dict):
        w, h = render.get("width", 640), render.get("height", 480)
        if isinstance(w, int) and isinstance(h, int):
            w, h = map(int, small_size(f"{w}x{h}").split("x"))
            data["render"] = {**render, "width": w, "height": h}
    if isinstance(data.get("sizes"), list):
        data["sizes"] = [small_size(s) if isinstance(s, str)
                         else [int(v) for v in small_size(f"{s[0]}x{s[1]}").split("x")]
                         for s in data["sizes"]]
    sheet = data.get("contact_sheet")
    if isinstance(sheet, dict):
        data["contact_sheet"] = {**sheet, "width": min(sheet.get("width", 160), SIDE)}
    return data


def scratch(folder: Path) -> Path:
    """A folder with shrunk copies of scenes/ and examples/ (their files as they are)."""
    for name in ("scenes", "examples"):
        (folder / name).mkdir(parents=True, exist_ok=True)
        for src in (ROOT / name).iterdir():
            if src.suffix == ".json":
                data = shrink(json.loads(src.read_text()))
                (folder / name / src.name).write_text(json.dumps(data, indent=1))
            elif src.is_file():
                shutil.copyfile(src, folder / name / src.name)
            elif src.is_dir():  # scenes/assets: the fonts, pictures and meshes scenes name
                shutil.copytree(src, folder / name / src.name, dirs_exist_ok=True)
    return folder


def run_command(args: list[str], cwd: Path, where: str) -> None:
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("SDFC_SYNC", None)
    res = subprocess.run([sys.executable, "-m", "sdfc", *quick(args)], cwd=cwd, env=env,
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, (f"{where}: `sdfc {shlex.join(args)}` exited "
                                 f"{res.returncode}:\n{res.stderr[-2000:]}")


def check_json(block: Block, folder: Path) -> None:
    from sdfc.batch import manifest
    from sdfc.scene import Animation

    data = json.loads(block.text)
    if block.file:
        path = folder / block.file
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(shrink(data), indent=1))
    if isinstance(data, dict) and "scene" in data:
        Animation(data).scene(0.0)
    elif isinstance(data, dict) and "op" in data:
        Animation({"scene": data}).scene(0.0)
    elif isinstance(data, dict) and "scenes" in data:
        manifest.plan(data, folder, source=block.where)
    else:
        raise AssertionError(f"{block.where}: a JSON block that is neither a scene, a node "
                             "nor a manifest: mark it as output (text) or not run")


def run_page(blocks: list[Block], folder: Path) -> None:
    """Run the blocks of one page in order in ``folder``."""
    namespace: dict = {"__name__": "__docs__"}
    here = os.getcwd()
    os.chdir(folder)
    try:
        for block in blocks:
            k = kind(block)
            if k == "run-shell":
                for args in commands(block.text, block.where):
                    run_command(args, folder, block.where)
            elif k == "run-python":
                code = compile(block.text, block.where, "exec")
                exec(code, namespace)  # noqa: S102  (the documentation's own examples)
            elif k == "json":
                check_json(block, folder)
            elif k == "glsl":
                check_glsl(block, folder)
            elif k not in ("output", "not-run"):
                raise AssertionError(k)
    finally:
        os.chdir(here)


# ------------------------------------------------------------------ links and names
def slug(heading: str) -> str:
    text = re.sub(r"[`*_]|<[^>]+>", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(text: str) -> set[str]:
    _, prose, _ = parse(text)
    seen: dict[str, int] = {}
    out = set()
    for line in prose:
        m = re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)
        if m:
            s = slug(m.group(1))
            n = seen.get(s, 0)
            seen[s] = n + 1
            out.add(s if n == 0 else f"{s}-{n}")
    out.update(re.findall(r"""<a\s+(?:id|name)=["']([^"']+)["']""", text))
    return out


LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
HTML_LINK = re.compile(r"""<(?:img|a)\s[^>]*?(?:src|href)=["']([^"']+)["']""")
CODE = re.compile(r"(?<!`)`([^`\n]+)`(?!`)")
TOPS = "|".join(re.escape(t) for t in REPO_TOP)
FILES = "|".join(re.escape(f) for f in REPO_FILES)
REPO_PATH = re.compile(rf"(?:\./)?((?:{TOPS})/[\w./+-]*|{FILES})")
DOTTED = re.compile(r"(sdfc(?:\.[A-Za-z_]\w*)+)")


def link_problems(page: Path, text: str) -> list[str]:
    _, prose, _ = parse(text)
    body = "\n".join(prose)
    problems = []
    for target in LINK.findall(body) + HTML_LINK.findall(body):
        if re.match(r"[a-z][a-z0-9+.-]*:", target):   # http:, https:, mailto:
            continue
        path, _, anchor = target.partition("#")
        if not path:
            if anchor not in anchors(text):
                problems.append(f"{rel(page)}: link {target}: no such heading in the page")
            continue
        dest = (page.parent / path).resolve()
        try:
            shown = rel(dest)
        except ValueError:
            problems.append(f"{rel(page)}: link {target} leaves the repository")
            continue
        if not dest.exists():
            if shown not in PENDING:
                problems.append(f"{rel(page)}: link {target}: {shown} does not exist")
            continue
        if anchor and dest.suffix == ".md" and anchor not in anchors(dest.read_text()):
            problems.append(f"{rel(page)}: link {target}: no heading #{anchor} in {shown}")
    return problems


def name_problems(page: Path, text: str) -> list[str]:
    """Repository paths and dotted sdfc names written as inline code."""
    _, prose, _ = parse(text)
    problems = []
    for span in CODE.findall("\n".join(prose)):
        span = span.strip()
        m = REPO_PATH.fullmatch(span)
        if m and "{" not in span and "*" not in span:
            if not (ROOT / m.group(1).rstrip("/")).exists() and m.group(1) not in PENDING:
                problems.append(f"{rel(page)}: `{span}` does not exist")
            continue
        m = DOTTED.match(span)
        if m and not resolves(m.group(1)):
            problems.append(f"{rel(page)}: `{span}`: {m.group(1)} does not resolve")
    return problems


def resolves(dotted: str) -> bool:
    parts = dotted.split(".")
    for n in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:n]))
        except ImportError:
            continue
        for attr in parts[n:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


# ------------------------------------------------------------------ generated tables
def _cell(text: str) -> str:
    return str(text).replace("|", "\\|")


def field_table(params) -> str:
    from sdfc.frontend import optable

    rows = ["| field | accepts | default | meaning |", "| --- | --- | --- | --- |"]
    for p in params:
        if p.required:
            default = "required"
        elif p.default is None:
            default = "-"
        else:
            default = optable._value(p.default)
        rows.append(f"| `{p.name}` | {_cell(p.expected())} | {_cell(default)} | "
                    f"{_cell(p.doc)} |")
    return "\n".join(rows) + "\n"


def ops_markdown() -> str:
    """The table of operations as ``sdfc ops --markdown`` prints it."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    res = subprocess.run([sys.executable, "-m", "sdfc", "ops", "--markdown"], cwd=ROOT,
                         env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    return res.stdout


def generators() -> dict:
    from sdfc.frontend import animation, settings

    return {
        "sdfc ops --markdown": ops_markdown,
        "camera": lambda: field_table(settings.Camera.FIELDS),
        "lights": lambda: field_table(settings.Light.FIELDS),
        "background": lambda: field_table(settings.Background.FIELDS),
        "render": lambda: field_table(settings.RenderSettings.FIELDS),
        "animation": lambda: field_table(settings.ANIMATION_FIELDS),
        "camera.path": lambda: field_table(animation.PATH_FIELDS),
    }


GENERATED = re.compile(r"<!-- begin generated: (.+?) -->\n(.*?)<!-- end generated: \1 -->",
                       re.S)


def generated_sections(text: str) -> list[tuple[str, str]]:
    return GENERATED.findall(text)


def write_generated() -> None:
    gens = generators()
    for page in PAGES:
        text = page.read_text()
        new = GENERATED.sub(lambda m: (f"<!-- begin generated: {m.group(1)} -->\n"
                                       f"{gens[m.group(1)]()}"
                                       f"<!-- end generated: {m.group(1)} -->"), text)
        if new != text:
            page.write_text(new)
            print(f"rewrote {rel(page)}")


# ------------------------------------------------------------------ tests
def page_ids(pages):
    return [rel(p) for p in pages]


@pytest.mark.parametrize("page", PAGES, ids=page_ids(PAGES))
def test_every_code_block_says_how_it_is_tested(page):
    blocks, _, problems = parse(page.read_text(), rel(page))
    problems += [k for k in map(kind, blocks)
                 if k not in ("run-shell", "run-python", "json", "glsl", "output", "not-run")]
    for block in blocks:
        if kind(block) == "run-shell":
            try:
                commands(block.text, block.where)
            except AssertionError as exc:
                problems.append(str(exc))
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("page", PAGES, ids=page_ids(PAGES))
def test_code_blocks_run(page, tmp_path, gl_ready):
    blocks, _, _ = parse(page.read_text(), rel(page))
    if not any(kind(b) in ("run-shell", "run-python", "json", "glsl") for b in blocks):
        return
    run_page(blocks, scratch(tmp_path))


@pytest.mark.parametrize("page", PAGES, ids=page_ids(PAGES))
def test_links_and_paths_exist(page):
    text = page.read_text()
    problems = link_problems(page, text) + name_problems(page, text)
    assert not problems, "\n".join(problems)


def test_generated_tables_are_current():
    gens = generators()
    found = {}
    for page in PAGES:
        for key, body in generated_sections(page.read_text()):
            assert key in gens, f"{rel(page)}: no generator named '{key}'"
            found[key] = rel(page)
            assert body == gens[key](), (f"{rel(page)}: the generated table '{key}' is out of "
                                         "date: run python tests/test_docs.py --write")
    assert found.get("sdfc ops --markdown") == "docs/operations.md", found
    assert set(found) == set(gens), f"tables no page carries: {set(gens) - set(found)}"


def test_the_readme_is_a_guide():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= README_LINES, "move reference material to docs/"
    for page in (ROOT / "docs").glob("*.md"):
        if rel(page) not in PENDING | {"docs/adding-an-operation.md"}:
            assert f"(docs/{page.name}" in text, f"the README does not link {rel(page)}"
    assert "./bootstrap.sh showcase" in text and "./bootstrap.sh test" in text


def test_facts_quoted_in_the_docs_are_the_code_s():
    from sdfc.compiler.accel import build
    from sdfc.glsl import codegen

    large = (ROOT / "docs" / "large-scenes.md").read_text()
    assert f"{build.GROUP_MIN} or more primitives" in large
    assert f"{build.BLEND_MIN} or more point blobs" in large
    assert f"{build.TEX_WIDTH} texels a row" in (ROOT / "docs" / "exports.md").read_text()
    design = (ROOT / "docs" / "design.md").read_text()
    assert f"`PROBE_SIZE` ({codegen.PROBE_SIZE})" in design
    assert f"`COMPACT_SIZE` ({codegen.COMPACT_SIZE})" in design


# The checks above, shown to fail on pages that break them.
BROKEN = """# A page

```python
from sdfc import batch, manifest
```

```
sdfc render scenes/showcase.json
```

    sdfc render scenes/showcase.json

See [the spin](../examples/spin.json), [nothing](missing.md) and [a part](#no-such-part);
`scenes/spin.json` and `sdfc.no_such_name`.

```sh
ls scenes
```
"""


def test_the_checks_catch_what_they_are_for(tmp_path):
    page = ROOT / "docs" / "broken-example.md"   # never written: only its text is read
    blocks, _, problems = parse(BROKEN, "broken.md")
    assert any("indented code block" in p for p in problems)
    assert "no language" in kind(blocks[1])
    with pytest.raises(AssertionError, match="not an sdfc command"):
        commands(blocks[2].text)
    with pytest.raises(ImportError, match="manifest"):
        run_page(blocks[:1], tmp_path)
    links = link_problems(page, BROKEN)
    assert len(links) == 2 and "missing.md" in links[0] and "#no-such-part" in links[1]
    names = name_problems(page, BROKEN)
    assert len(names) == 2 and "scenes/spin.json" in names[0] and "no_such_name" in names[1]
    with pytest.raises(AssertionError, match="exited 2"):
        run_command(["render", "scenes/no_such_scene.json"], scratch(tmp_path), "here")
    assert quick(["render", "a.json", "--size", "800x600"])[-1] == "48x36"
    assert quick(["mesh", "a.json", "-o", "a.stl"])[-2:] == ["--cells", str(CELLS)]
    assert shrink({"sizes": ["256x256", [640, 480]]})["sizes"] == ["48x48", [48, 36]]


if __name__ == "__main__":
    if sys.argv[1:] == ["--write"]:
        sys.path.insert(0, str(ROOT))
        write_generated()
    else:
        sys.exit(__doc__)
