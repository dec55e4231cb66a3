"""Every code block of README.md and docs/**/*.md runs, against the files the repository ships.

The rules (written for authors in docs/checks/docs.md):

- ```` ```python ```` blocks run in order, one namespace per Markdown file, in a temporary copy of
  the repository's ``models/``, ``examples/`` and ``tasks/`` (so ``"examples/my_excavator.urdf"``
  resolves and written files land there), matplotlib on Agg.
- ```` ```console ```` blocks: a line ``$ excavator-pin ARGS`` runs ``excavator_pin.cli.main(ARGS)``
  in that folder (a trailing ``\\`` continues the line, ``#`` starts a comment); the lines after it
  up to the next ``$`` are what it prints (stdout and stderr). The exit code must be 0, or 2 when
  the shown output starts with ``error:``.
- ```` ```bash ```` blocks: every line that is not blank or a comment is ``excavator-pin ARGS``;
  each runs and must exit 0.
- a ```` ```text ```` block right after a python block is what that block prints.
- Shown output is compared line by line (trailing spaces ignored): ``...`` inside a line stands
  for any text, a line that is only ``...`` for any number of lines. Everything else is exact.
- ``<!-- no-run: reason -->`` on the line before a block: not run, counted here, and at most
  :data:`MAX_NO_RUN` of them in all.
- ``<!-- file: PATH -->`` on the line before a block: the block is an excerpt of the shipped file
  PATH (relative to the repository root) and must appear in it verbatim.

Any other block fails :func:`test_every_block_is_accounted_for`, so nothing is skipped silently.
"""

from __future__ import annotations

import contextlib
import io
import linecache
import re
import shlex
import shutil
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import pytest
from urdf_text import assert_same_text, assert_same_urdf

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
SHIPPED = ("models", "examples", "tasks")
#: the no-run blocks allowed in all pages together (make, pip, the live viewer, ...)
MAX_NO_RUN = 5

FENCE = re.compile(r"^(?P<indent> *)(?P<fence>```+)(?P<info>[^`\n]*)$")
MARK = re.compile(r"^\s*<!--\s*(?P<kind>no-run|file):\s*(?P<arg>.*?)\s*-->\s*$")


@dataclass(frozen=True)
class Block:
    page: Path
    line: int  # 1-based line of the opening fence
    lang: str
    code: str
    mark: tuple[str, str] | None  # ("no-run", reason) or ("file", path)
    follows: Block | None  # the block right before, when only blank lines separate them

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def blocks(page: Path) -> list[Block]:
    """The fenced blocks of a Markdown page, with their marks."""
    lines = page.read_text(encoding="utf-8").splitlines()
    out: list[Block] = []
    i = 0
    last_end = None  # line index after the previous block's closing fence
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        fence, indent = m["fence"], len(m["indent"])
        lang = m["info"].strip().split(" ")[0] if m["info"].strip() else ""
        j = i + 1
        while j < len(lines) and lines[j].strip() != fence:
            j += 1
        if j == len(lines):
            raise AssertionError(f"{page}:{i + 1}: unclosed code fence")
        code = "\n".join(line[indent:] for line in lines[i + 1 : j]) + "\n"
        k = i - 1
        while k >= 0 and not lines[k].strip():
            k -= 1
        mark = MARK.match(lines[k]) if k >= 0 else None
        adjacent = last_end is not None and all(not s.strip() for s in lines[last_end:i])
        out.append(
            Block(
                page,
                i + 1,
                lang,
                code,
                (mark["kind"], mark["arg"]) if mark else None,
                out[-1] if adjacent and out else None,
            )
        )
        last_end = j + 1
        i = j + 1
    return out


def kind(block: Block) -> str:
    """run, output, no-run or file; anything else is an error."""
    if block.mark is not None:
        return block.mark[0]
    if block.lang == "python":
        return "run"
    if block.lang in ("console", "bash"):
        return "run"
    if block.lang == "text" and block.follows is not None and block.follows.lang == "python":
        if block.follows.mark is None:
            return "output"
    return "unaccounted"


def matches(expected: str, actual: str) -> bool:
    """``...`` in a line: any text; a line of only ``...``: any lines."""
    parts = []
    for line in expected.rstrip("\n").splitlines():
        if line.strip() == "...":
            parts.append(r"(?:[^\n]*\n)*?")
        else:
            parts.append(".*".join(re.escape(p) for p in line.rstrip().split("...")) + r"\n")
    text = "".join(line.rstrip() + "\n" for line in actual.rstrip("\n").splitlines())
    return re.fullmatch("".join(parts), text) is not None


def check_output(block: Block, expected: str, actual: str) -> None:
    assert matches(expected, actual), (
        f"{block.where}: the output differs from the page.\n"
        f"--- shown\n{expected}\n--- got\n{actual}"
    )


def commands(block: Block) -> list[tuple[list[str], str | None]]:
    """(argv, shown output or None) for each command of a console or bash block."""
    out: list[tuple[list[str], str | None]] = []
    logical: list[str] = []
    buf = ""
    for line in block.code.splitlines():
        if buf:
            buf += " " + line.strip()
        else:
            buf = line
        if buf.rstrip().endswith("\\"):
            buf = buf.rstrip()[:-1]
            continue
        logical.append(buf)
        buf = ""
    if block.lang == "bash":
        for line in logical:
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            out.append((_argv(block, line), None))
        return out
    shown: list[str] = []
    for line in logical:
        if line.startswith("$ "):
            if out:
                out[-1] = (out[-1][0], "\n".join(shown))
            out.append((_argv(block, line[2:]), None))
            shown = []
        else:
            assert out, f"{block.where}: a console block must start with '$ excavator-pin'"
            shown.append(line)
    if out:
        out[-1] = (out[-1][0], "\n".join(shown))
    return out


def _argv(block: Block, line: str) -> list[str]:
    words = shlex.split(line, comments=True)
    assert words and words[0] == "excavator-pin", (
        f"{block.where}: only excavator-pin commands run in the docs' tests, got {line!r}; "
        "mark the block <!-- no-run: reason --> if it cannot run"
    )
    return words[1:]


def run_cli(block: Block, argv: list[str], shown: str | None) -> None:
    from excavator_pin.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
        code = main(argv)
    printed = buf.getvalue()
    want = 2 if shown is not None and shown.lstrip().startswith("error:") else 0
    assert code == want, (
        f"{block.where}: excavator-pin {shlex.join(argv)} exited {code}, expected {want}:\n"
        f"{printed}"
    )
    if shown is not None and shown.strip():
        check_output(block, shown, printed)


def run_python(block: Block, namespace: dict) -> str:
    buf = io.StringIO()
    code = compile(block.code, block.where, "exec")
    # the block's lines in tracebacks
    linecache.cache[block.where] = (len(block.code), None, block.code.splitlines(True), block.where)
    with contextlib.redirect_stdout(buf):
        exec(code, namespace)
    import matplotlib.pyplot as plt

    plt.close("all")
    return buf.getvalue()


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """A folder holding copies of the shipped models/, examples/ and tasks/."""
    path = tmp_path_factory.mktemp("docs")
    for name in SHIPPED:
        shutil.copytree(ROOT / name, path / name)
    return path


def test_every_block_is_accounted_for():
    counts = {"run": 0, "output": 0, "no-run": 0, "file": 0}
    bad = []
    for page in PAGES:
        for block in blocks(page):
            k = kind(block)
            if k == "unaccounted":
                bad.append(f"{block.where}: ```{block.lang} block")
                continue
            counts[k] += 1
            if k == "no-run":
                assert block.mark[1], f"{block.where}: no-run needs a reason"
    assert not bad, "blocks that neither run nor are marked:\n" + "\n".join(bad)
    assert counts["no-run"] <= MAX_NO_RUN, counts
    assert counts["run"] > 0
    print(f"doc blocks: {counts}")


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_page_runs(page, workdir, monkeypatch):
    monkeypatch.chdir(workdir)
    namespace: dict = {"__name__": "__docs__"}
    outputs: dict[Block, str] = {}
    for block in blocks(page):
        k = kind(block)
        if k == "file":
            text = (ROOT / block.mark[1]).read_text(encoding="utf-8")
            assert block.code in text, f"{block.where}: not an excerpt of {block.mark[1]}"
        elif k == "output":
            check_output(block, block.code, outputs[block.follows])
        elif k == "run" and block.lang == "python":
            outputs[block] = run_python(block, namespace)
        elif k == "run":
            for argv, shown in commands(block):
                run_cli(block, argv, shown)


def test_links_in_readme_resolve():
    """Relative links and images of README.md point to files in the repository."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
        if re.match(r"[a-z]+://", target):
            continue
        assert (ROOT / target).exists(), f"README.md links to {target}, which does not exist"


def test_extractor_rules(tmp_path):
    """The extractor's own rules: marks, output blocks, patterns."""
    page = tmp_path / "p.md"
    page.write_text(
        "```python\nprint(1)\n```\n\n```text\n1\n```\n\n<!-- no-run: serves forever -->\n"
        "```bash\nexcavator-pin view\n```\n\n```toml\na = 1\n```\n",
        encoding="utf-8",
    )
    got = [kind(b) for b in blocks(page)]
    assert got == ["run", "output", "no-run", "unaccounted"]
    assert matches("a ... c\n...\nz\n", "a b c\nx\ny\nz\n")
    assert not matches("a 1\n", "a 2\n")
    assert not matches("a\n", "a\nb\n")


def test_example_urdf_is_what_its_script_writes():
    """The example URDF, its mesh and its sidecar are what examples/make_my_excavator.py writes."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "make_my_excavator", ROOT / "examples" / "make_my_excavator.py"
    )
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    assert_same_urdf(script.urdf(), (ROOT / "examples" / "my_excavator.urdf").read_text())
    mesh = ROOT / "examples" / "my_excavator_description" / "meshes" / "cab.stl"
    assert mesh.read_text() == script.cab_stl()
    sidecar = ROOT / "examples" / "my_excavator.hydraulics.toml"
    assert_same_text(script.sidecar(), sidecar.read_text())
