"""Shared settings and helpers of the drive tests (imported by the test modules; the fixtures
live in conftest.py)."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from cli_process import TRUNKRS, env
from trunkrs.hardware import DriveConfig, SessionConfig

# Generous settings so that a loaded CI machine cannot make a healthy run fail.
SLOW_OK_DRIVE = DriveConfig(command_timeout_s=1.0, retries=3)
SLOW_OK_SESSION = SessionConfig(watchdog_s=3.0, motor_on_timeout_s=3.0, stop_timeout_s=0.5)


def spawn_python(code: str, *args: str) -> subprocess.Popen[str]:
    """Start ``python -c code args...`` with trunkrs importable; stdout/stderr piped."""
    return spawn([sys.executable, "-c", code, *args])


def spawn(cmd: list[str]) -> subprocess.Popen[str]:
    """Start ``cmd`` with trunkrs importable from this checkout; stdout/stderr piped, as text."""
    return subprocess.Popen(
        cmd, env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


@contextmanager
def emulated_drive(cmd: list[str]) -> Iterator[tuple[subprocess.Popen[str], str]]:
    """Start the drive emulator command ``cmd`` (:func:`spawn`) and yield it with the device it
    prints on its first line; on the way out it is killed if it still runs, and reaped."""
    emu = spawn(cmd)
    try:
        assert emu.stdout is not None
        yield emu, emu.stdout.readline().strip()
    finally:
        if emu.poll() is None:
            emu.kill()
        emu.communicate()


def drive_cli(device: str, *extra: str) -> subprocess.Popen[str]:
    """``trunkrs drive --port DEVICE --torque 0.03 --timeout 1 EXTRA...`` in a child process,
    through the real command-line entry point; stdout/stderr piped."""
    cmd = [*TRUNKRS, "drive", "--port", device, "--torque", "0.03"]
    cmd += ["--timeout", "1"]  # generous: a loaded machine must not fail a healthy run
    return spawn([*cmd, *extra])


def process_state(pid: int) -> str:
    """The one-letter state of a process from /proc (``T`` = stopped, ``S``/``R`` running)."""
    text = Path(f"/proc/{pid}/stat").read_text()
    return text[text.rindex(")") + 2]


def finish(child: subprocess.Popen[str], timeout: float = 60) -> tuple[str, str]:
    """Wait for ``child`` and return its (stdout, stderr); kill it if it outlives ``timeout`` s."""
    try:
        return child.communicate(timeout=timeout)
    finally:
        if child.poll() is None:
            child.kill()
            child.communicate()
