"""``scripts/setup.sh`` says what it is doing and streams the build's progress as it comes,
instead of sitting silent through the long compile. The script runs on stand-ins: a ``.venv``
whose ``python`` plays pip (printing cargo-like lines, then waiting until the test has seen
them) and a ``cargo`` that only needs to exist, so no real build happens."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# The stand-in for .venv/bin/python: the editable install (pip -v) prints what the build prints,
# then waits for the test's go-ahead, so the test sees whether those lines came while it ran.
FAKE_PYTHON = r"""#!/usr/bin/env bash
case " $* " in
  *" -V "*) echo "Python 3.11.0";;
  *" -e "*)
    case " $* " in *" -v "*) ;; *) exit 0;; esac   # without -v pip prints nothing
    echo "Requirement already satisfied: numpy in ./lib"
    echo "   Compiling trunkrs-core v0.1.0 (/src/rust/core)"
    for _ in $(seq 1 600); do [ -e "$GO_FILE" ] && break; sleep 0.1; done
    [ -e "$GO_FILE" ] || { echo "no go-ahead" >&2; exit 3; }
    echo "    Finished release profile [optimized] target(s)";;
esac
"""


def test_setup_says_each_step_and_streams_the_build(tmp_path: Path) -> None:
    (tmp_path / "scripts").mkdir()
    shutil.copy(ROOT / "scripts" / "setup.sh", tmp_path / "scripts" / "setup.sh")
    venv_bin = tmp_path / ".venv" / "bin"
    venv_bin.mkdir(parents=True)
    (venv_bin / "python").write_text(FAKE_PYTHON)
    (venv_bin / "python").chmod(0o755)
    tools = tmp_path / "tools"
    tools.mkdir()
    (tools / "cargo").write_text("#!/bin/sh\nexit 0\n")
    (tools / "cargo").chmod(0o755)
    go = tmp_path / "go"
    env = {**os.environ, "PATH": f"{tools}{os.pathsep}/usr/bin{os.pathsep}/bin", "GO_FILE": str(go)}
    env.pop("VIRTUAL_ENV", None)
    child = subprocess.Popen(
        ["bash", str(tmp_path / "scripts" / "setup.sh")],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    seen: list[str] = []
    assert child.stdout is not None
    try:
        for line in child.stdout:
            seen.append(line.rstrip("\n"))
            if "Compiling" in line:
                # Seen while the build still runs: the output is streamed, not held back.
                assert child.poll() is None, seen
                go.touch()
    finally:
        go.touch()
        child.wait(timeout=120)
    assert child.returncode == 0, "\n".join(seen)
    steps = [s for s in seen if s.startswith("setup.sh: [")]
    assert [s[len("setup.sh: ") :][:5] for s in steps] == ["[1/3]", "[2/3]", "[3/3]"], seen
    i_build = next(i for i, s in enumerate(seen) if s.startswith("setup.sh: [3/3]"))
    i_compiling = next(i for i, s in enumerate(seen) if "Compiling trunkrs-core" in s)
    assert i_build < i_compiling, seen  # the step is announced before the compile starts
    assert any("minutes" in s for s in seen[i_build:i_compiling]), seen  # and how long it takes
    assert not any("Requirement already satisfied" in s for s in seen), seen  # pip's noise goes
    assert any("Finished release" in s for s in seen), seen
    assert seen[-2].startswith("setup.sh: done in "), seen
