"""The commands that ``trunkrs demo-data`` writes into its README.txt run verbatim, as a reader
straight after ``scripts/setup.sh`` copies them: from the folder ``demo-data`` ran in, with the
checkout's ``.venv/bin`` not on ``PATH`` (so a bare ``trunkrs`` would be "command not found")."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

VENV = Path(sys.executable).parent.parent
DEMO_COMMANDS = ("calibrate", "scene", "track", "simulate", "compare")


def _env() -> dict[str, str]:
    bin_dir = (VENV / "bin").resolve()
    path = [
        p
        for p in os.environ.get("PATH", "").split(os.pathsep)
        if p and Path(p).resolve() != bin_dir
    ]
    env = {k: v for k, v in os.environ.items() if k != "VIRTUAL_ENV"}
    env["PATH"] = os.pathsep.join(path or ["/usr/bin", "/bin"])
    env["MPLBACKEND"] = "Agg"
    return env


def _readme_commands(text: str) -> list[str]:
    return [ln.strip() for ln in text.splitlines() if ln.startswith("  ") and ln.strip()]


@pytest.mark.skipif(not (VENV / "bin" / "trunkrs").is_file(), reason="needs the venv's trunkrs")
def test_the_demo_readme_commands_run_verbatim_after_setup(tmp_path):
    (tmp_path / ".venv").symlink_to(VENV)
    env = _env()
    made = subprocess.run(
        ".venv/bin/trunkrs demo-data demo --frames 12",
        shell=True,
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert made.returncode == 0, made.stderr
    readme = (tmp_path / "demo" / "README.txt").read_text()
    cmds = _readme_commands(readme)
    # One line per step, each through the venv's script as it was called, none bare.
    assert [c.split()[1] for c in cmds] == list(DEMO_COMMANDS), readme
    assert all(c.startswith(".venv/bin/trunkrs ") for c in cmds), readme
    assert str(tmp_path) in readme  # says where to run them from
    for cmd in cmds:
        done = subprocess.run(
            ["bash", "-c", cmd], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=240
        )
        assert done.returncode == 0, f"{cmd}\n{done.stdout}\n{done.stderr}"
    for name in ("calib.json", "scene.toml", "track.csv", "sim.csv", "compare.png"):
        assert (tmp_path / "demo" / name).stat().st_size > 0, name


def test_a_bare_trunkrs_is_written_only_when_it_is_this_one_on_path(tmp_path, monkeypatch):
    from trunkrs.vision import demo

    script = tmp_path / "bin" / "trunkrs"
    script.parent.mkdir()
    script.write_text("#!/bin/sh\n")
    script.chmod(0o755)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["bin/trunkrs", "demo-data"])
    monkeypatch.setenv("PATH", "/usr/bin:/bin")
    assert demo.trunkrs_command() == "bin/trunkrs"
    monkeypatch.setenv("PATH", f"{script.parent}:/usr/bin:/bin")
    assert demo.trunkrs_command() == "trunkrs"
    # Called from Python (not through the script): the script next to the interpreter.
    monkeypatch.setattr(sys, "argv", ["analysis.py"])
    monkeypatch.setenv("PATH", "/usr/bin:/bin")
    expected = Path(sys.executable).parent / "trunkrs"
    got = demo.trunkrs_command()
    if expected.is_file():
        assert Path(got).resolve() == expected.resolve()
    else:
        assert got.endswith(" -m trunkrs.cli")
