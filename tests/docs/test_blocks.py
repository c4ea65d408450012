"""Every shell and Python block of README.md and docs/**/*.md runs as written after
``scripts/setup.sh``.

Blocks are found automatically: a fenced block whose info string is ``bash``, ``sh``, ``shell``,
``console`` (only its ``$ `` lines) or ``python``/``py`` is run; any other block (``toml``,
``text``, none) is not. Each block runs in a fresh folder that links to the checkout's top-level
entries (``examples``, ``benchmarks``, ``.venv``, ...) and holds a copy of ``docs`` (so nothing is
written into the docs), with the virtual environment's ``bin`` taken off ``PATH``: a bare
``trunkrs`` or ``python`` fails as it would for a reader straight after set-up. Python blocks
run in the checkout's ``.venv/bin/python``. The blocks run in parallel; a block fails the test if
it exits non-zero.

Comment lines directly above a block's fence change how it is run, one directive a line:

    <!-- docs-test: skip: REASON -->        not run (hardware, minutes); the reason is required
    <!-- docs-test: replace: OLD => NEW --> run with every OLD replaced by NEW (smaller counts);
                                            OLD must occur in the block
    <!-- docs-test: lines: 1,3 -->          run only these lines (the others repeat them at
                                            larger counts)
    <!-- docs-test: before: COMMAND -->     shell command run first in the block's folder (to
                                            make the input files a reader would have)
    <!-- docs-test: note: TEXT -->          why (for replace and lines); ignored

Even a skipped shell block must name the checkout's tools (``.venv/bin/trunkrs``,
``.venv/bin/python``), never bare ``trunkrs``/``python``/``pip``.

Run ``python tests/docs/test_blocks.py`` to list the blocks with their directives and
``python tests/docs/test_blocks.py --run [FILTER]`` to run them and print each one's wall time.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SHELL_LANGS = {"bash", "sh", "shell", "console"}
PYTHON_LANGS = {"python", "py"}
# Entries of the checkout a block's folder does not link to: docs (copied instead, so that a
# block can read it but writes only into its copy), version control, and output folders.
NOT_LINKED = {"docs", ".git", "out", ".pytest_cache", ".ruff_cache"}
# Commands that must be named through the checkout's virtual environment in a shell block.
BARE_TOOLS = {"trunkrs", "python", "python3", "pip", "pip3", "pytest", "maturin", "ruff"}
BLOCK_TIMEOUT_S = 240.0

_FENCE = re.compile(r"^(?P<indent>\s*)(?P<fence>```+|~~~+)\s*(?P<lang>[\w+-]*)\s*$")
_DIRECTIVE = re.compile(r"^\s*<!--\s*docs-test:\s*(?P<key>[a-z]+)\s*:\s*(?P<value>.*?)\s*-->\s*$")


@dataclass
class Block:
    """One fenced code block of a Markdown file and its ``docs-test`` directives."""

    path: Path
    line: int  # 1-based line of the opening fence
    lang: str
    code: str
    skip: str | None = None
    replaces: list[tuple[str, str]] = field(default_factory=list)
    lines: list[int] | None = None
    before: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)

    @property
    def id(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"

    @property
    def is_shell(self) -> bool:
        return self.lang in SHELL_LANGS

    def source_lines(self) -> list[str]:
        """The lines a reader would type (a console block's ``$ `` lines without the prompt)."""
        lines = self.code.splitlines()
        if self.lang == "console":
            lines = [ln[2:] for ln in lines if ln.startswith("$ ")]
        return lines

    def script(self) -> str:
        """The code that is run: selected lines, then the replacements."""
        lines = self.source_lines()
        if self.lines is not None:
            lines = [lines[i - 1] for i in self.lines]
        text = "\n".join(lines) + "\n"
        for old, new in self.replaces:
            text = text.replace(old, new)
        return text


def markdown_files() -> list[Path]:
    """README.md and every Markdown file under docs/."""
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def _parse_directives(block: Block, comment_lines: list[str]) -> None:
    for text in comment_lines:
        m = _DIRECTIVE.match(text)
        key, value = m["key"], m["value"]
        if key == "skip":
            if not value:
                block.errors.append("skip needs a reason")
            block.skip = value
        elif key == "replace":
            old, sep, new = (s.strip() for s in value.partition("=>"))
            if not sep or not old:
                block.errors.append(f"replace needs 'OLD => NEW', got {value!r}")
            elif old not in "\n".join(block.source_lines()):
                block.errors.append(f"replace: {old!r} does not occur in the block")
            block.replaces.append((old, new))
        elif key == "lines":
            try:
                block.lines = [int(v) for v in value.split(",")]
            except ValueError:
                block.errors.append(f"lines needs 1-based line numbers, got {value!r}")
                continue
            n = len(block.source_lines())
            if not all(1 <= i <= n for i in block.lines):
                block.errors.append(f"lines {value!r}: the block has {n} line(s)")
        elif key == "before":
            block.before.append(value)
        elif key == "note":
            pass
        else:
            block.errors.append(f"unknown directive {key!r}")


def blocks_of(path: Path) -> list[Block]:
    """The fenced blocks of one Markdown file, with the directives above each."""
    lines = path.read_text(encoding="utf-8").splitlines()
    found: list[Block] = []
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, fence, lang = m["indent"], m["fence"], m["lang"].lower()
        start = i
        body: list[str] = []
        i += 1
        while i < len(lines) and not lines[i].strip().startswith(fence):
            line = lines[i]
            body.append(line[len(indent) :] if line.startswith(indent) else line.lstrip())
            i += 1
        i += 1  # the closing fence
        comments: list[str] = []
        j = start - 1
        while j >= 0 and _DIRECTIVE.match(lines[j]):
            comments.insert(0, lines[j])
            j -= 1
        block = Block(path=path, line=start + 1, lang=lang, code="\n".join(body))
        _parse_directives(block, comments)
        if lang in SHELL_LANGS | PYTHON_LANGS or comments:
            found.append(block)
    return found


def all_blocks() -> list[Block]:
    """Every shell and Python block (and every block carrying a directive) of the docs."""
    return [b for p in markdown_files() for b in blocks_of(p)]


def _commands(line: str) -> list[list[str]]:
    """The simple commands of one shell line, each as its words (best effort, for the lint)."""
    line = line.split(" #", 1)[0] if not line.lstrip().startswith("#") else ""
    out = []
    for part in re.split(r"&&|\|\||[;|]|\$\(", line):
        try:
            words = shlex.split(part)
        except ValueError:
            words = part.split()
        while words and (re.match(r"^\w+=", words[0]) or words[0] in {"time", "nice", "env"}):
            words = words[1:]
        while words and words[0] in {"/usr/bin/time", "-v", "-n", "10"}:
            words = words[1:]
        if words:
            out.append(words)
    return out


def bare_tool_uses(block: Block) -> list[str]:
    """Commands of a shell block that call a tool by its bare name instead of ``.venv/bin/``."""
    return [
        f"{words[0]} (in: {line.strip()})"
        for line in block.source_lines()
        for words in _commands(line)
        if words[0] in BARE_TOOLS
    ]


# ---- running --------------------------------------------------------------------------------


@dataclass
class Outcome:
    returncode: int
    output: str
    wall_s: float


def _python() -> str:
    venv = ROOT / ".venv" / "bin" / "python"
    return str(venv) if venv.exists() else sys.executable


def _environment() -> dict[str, str]:
    """The caller's environment as a reader has it after set-up: no venv on PATH."""
    env = {
        k: v for k, v in os.environ.items() if k not in {"VIRTUAL_ENV", "PYTHONPATH", "PYTHONHOME"}
    }
    venv_bins = {(ROOT / ".venv" / "bin").resolve(), Path(sys.prefix, "bin").resolve()}
    path = [
        p for p in env.get("PATH", "").split(os.pathsep) if p and Path(p).resolve() not in venv_bins
    ]
    env["PATH"] = os.pathsep.join(path)
    env["MPLBACKEND"] = "Agg"
    return env


def run_block(block: Block) -> Outcome:
    """Run one block in a fresh folder linked to the checkout; returns its exit code and output."""
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="trunkrs-docs-") as tmp:
        folder = Path(tmp)
        for entry in ROOT.iterdir():
            if entry.name not in NOT_LINKED:
                (folder / entry.name).symlink_to(entry)
        shutil.copytree(ROOT / "docs", folder / "docs")
        env = _environment()
        steps = [["bash", "-e", "-o", "pipefail", "-c", cmd] for cmd in block.before]
        if block.is_shell:
            steps.append(["bash", "-e", "-o", "pipefail", "-c", block.script()])
        else:
            steps.append([_python(), "-c", block.script()])
        output = []
        for cmd in steps:
            left = BLOCK_TIMEOUT_S - (time.perf_counter() - start)
            try:
                r = subprocess.run(
                    cmd,
                    cwd=folder,
                    env=env,
                    stdin=subprocess.DEVNULL,
                    stdout=subprocess.PIPE,
                    stderr=subprocess.STDOUT,
                    text=True,
                    timeout=max(left, 1.0),
                )
            except subprocess.TimeoutExpired as exc:
                text = exc.output.decode() if isinstance(exc.output, bytes) else exc.output or ""
                output.append(text + f"\n[timed out after {BLOCK_TIMEOUT_S:.0f} s]")
                return Outcome(-1, "\n".join(output), time.perf_counter() - start)
            output.append(r.stdout)
            if r.returncode != 0:
                return Outcome(r.returncode, "\n".join(output), time.perf_counter() - start)
        return Outcome(0, "\n".join(output), time.perf_counter() - start)


BLOCKS = all_blocks()
RUNNABLE = [
    b for b in BLOCKS if b.skip is None and not b.errors and b.lang != "" and b.script().strip()
]
_WORKERS = max(2, min(4, os.cpu_count() or 2))


@pytest.fixture(scope="module")
def outcomes(request: pytest.FixtureRequest) -> Iterator[dict[str, Future[Outcome]]]:
    """Start every selected block at once (in parallel); each test then waits for its own."""
    selected = {
        item.callspec.params["block"].id
        for item in request.session.items
        if item.originalname == "test_block_runs" and hasattr(item, "callspec")
    }
    pool = ThreadPoolExecutor(max_workers=_WORKERS, thread_name_prefix="docs-block")
    futures = {b.id: pool.submit(run_block, b) for b in RUNNABLE if b.id in selected}
    yield futures
    pool.shutdown(wait=True, cancel_futures=True)


# ---- tests ----------------------------------------------------------------------------------


def test_blocks_are_found() -> None:
    ids = {b.id for b in BLOCKS}
    assert any(i.startswith("README.md:") for i in ids)
    assert any(b.lang in PYTHON_LANGS for b in BLOCKS) and any(b.is_shell for b in BLOCKS)


@pytest.mark.parametrize("block", BLOCKS, ids=lambda b: b.id)
def test_directives_are_valid(block: Block) -> None:
    assert not block.errors, f"{block.id}: {block.errors}"


@pytest.mark.parametrize("block", [b for b in BLOCKS if b.is_shell], ids=lambda b: b.id)
def test_shell_blocks_name_the_checkouts_tools(block: Block) -> None:
    bare = bare_tool_uses(block)
    assert not bare, (
        f"{block.id}: {bare}: after scripts/setup.sh these are not on PATH (or are the system's); "
        "write .venv/bin/trunkrs, .venv/bin/python, .venv/bin/pip"
    )


_INDENTED_COMMAND = re.compile(
    r"^(?: {4,}|\t)(?:\$ )?(?:\.venv/bin/|trunkrs |python3? |pip |bash |cargo )"
)


def test_no_command_hides_in_an_unfenced_block() -> None:
    # An indented (unfenced) code block is neither found nor run by this test: fence it.
    hits = []
    for path in markdown_files():
        inside = None
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            m = _FENCE.match(line)
            if m and inside is None:
                inside = m["fence"]
            elif inside is not None and line.strip().startswith(inside):
                inside = None
            elif inside is None and _INDENTED_COMMAND.match(line):
                hits.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not hits, f"commands in indented blocks; put them in a ```bash block: {hits}"


def test_install_advice_points_at_the_checkout() -> None:
    # `pip install 'trunkrs[x]'` asks a package index for trunkrs; the extras are the checkout's.
    pattern = re.compile(r"""pip install ['"]?trunkrs\[""")
    sources = [
        *markdown_files(),
        *sorted((ROOT / "python").rglob("*.py")),
        *sorted((ROOT / "tests").rglob("*.py")),
    ]
    hits = [
        f"{p.relative_to(ROOT)}:{n}"
        for p in sources
        if p != Path(__file__).resolve()
        for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
        if pattern.search(line)
    ]
    assert not hits, f"install advice that points at a package index: {hits}"


@pytest.mark.parametrize("block", RUNNABLE, ids=lambda b: b.id)
def test_block_runs(block: Block, outcomes: dict[str, Future[Outcome]]) -> None:
    outcome = outcomes[block.id].result()
    assert outcome.returncode == 0, (
        f"{block.id} failed (exit {outcome.returncode}, {outcome.wall_s:.1f} s):\n"
        f"--- run:\n{block.script()}--- output (last 3000 characters):\n{outcome.output[-3000:]}"
    )


def _main(argv: list[str]) -> int:
    run = "--run" in argv
    filters = [a for a in argv if not a.startswith("--")]
    chosen = [b for b in BLOCKS if not filters or any(f in b.id for f in filters)]
    if not run:
        for b in chosen:
            how = f"skip: {b.skip}" if b.skip else "run"
            extra = f" replace={b.replaces}" if b.replaces else ""
            extra += f" lines={b.lines}" if b.lines else ""
            errors = f" ERRORS {b.errors}" if b.errors else ""
            print(f"{b.id:40s} {b.lang:8s} {how}{extra}{errors}")
        return 0
    with ThreadPoolExecutor(max_workers=_WORKERS) as pool:
        todo = [b for b in chosen if b in RUNNABLE]
        futures = {b.id: pool.submit(run_block, b) for b in todo}
        failed = 0
        for b in todo:
            o = futures[b.id].result()
            failed += o.returncode != 0
            print(f"{b.id:40s} exit {o.returncode:3d} {o.wall_s:6.1f} s", flush=True)
            if o.returncode:
                print(o.output[-2000:])
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
