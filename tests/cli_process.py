"""Helpers of the trustworthiness tests: run a CLI in a child process, interrupt it, build the
trunk-plan binary, and small scenario texts."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYTHON_DIR = ROOT / "python"

# 4 links, an obstacle straight up at (0, 0.08): a straight start at pi/2 is inside it.
SMALL = """
[chain]
links = 4
length = 0.16
mass = 0.012
[start]
angle = 0.0
[torque]
value = 0.02
[[obstacle]]
x = 0.0
y = 0.08
radius = 0.02
[sim]
duration = {duration}
output_dt = 0.001
{extra}
[target]
x = -0.05
y = 0.1
[plan]
population = {pop}
generations = 200
"""


def scenario(
    tmp: Path, name: str = "s.toml", duration: float = 0.1, pop: int = 6, slow: bool = False
) -> Path:
    """Write the small scenario and return its path; ``slow``: tight tolerances and a long
    duration, so one simulation takes minutes."""
    p = tmp / name
    extra = "rtol = 1e-11\natol = 1e-13\nmax_steps = 100000000" if slow else ""
    p.write_text(SMALL.format(duration=200.0 if slow else duration, pop=pop, extra=extra))
    return p


TRUNKRS = [sys.executable, "-c", "import sys; from trunkrs.cli import main; sys.exit(main())"]
"""The ``trunkrs`` command of this checkout, for a child process (append its arguments)."""


def env() -> dict[str, str]:
    """Environment for a child that imports trunkrs from this checkout."""
    e = dict(os.environ)
    e["PYTHONPATH"] = str(PYTHON_DIR) + os.pathsep + e.get("PYTHONPATH", "")
    return e


def run(cmd: list[str], timeout: float = 60) -> subprocess.CompletedProcess[str]:
    """Run ``cmd`` (a CLI of this checkout) to completion, capturing its text output."""
    return subprocess.run(
        [str(c) for c in cmd], capture_output=True, text=True, env=env(), timeout=timeout
    )


def trunkrs_cmd(*args: str) -> list[str]:
    """``python -m trunkrs.cli ARGS``."""
    return [sys.executable, "-m", "trunkrs.cli", *map(str, args)]


def build_binary() -> Path:
    """Build (or confirm up to date) the trunk-plan binary of this checkout."""
    subprocess.run(["cargo", "build", "-q", "-p", "trunkrs-cli"], cwd=ROOT, check=True)
    return ROOT / "target" / "debug" / "trunk-plan"


@contextmanager
def reading_fifo(fifo: Path) -> Iterator[list[bytes]]:
    """Make the FIFO ``fifo`` and read it to its end in a background thread while the block
    runs; yields the list the bytes read are appended to. On the way out the reader is given
    10 s to finish."""
    os.mkfifo(fifo)
    got: list[bytes] = []

    def reader() -> None:
        with open(fifo, "rb") as fh:
            got.append(fh.read())

    t = threading.Thread(target=reader, daemon=True)
    t.start()
    try:
        yield got
    finally:
        t.join(10)


@dataclass
class Interrupted:
    """What an interrupted child did: exit status, seconds from SIGINT to exit, its output."""

    returncode: int
    exit_after_s: float
    stdout: str
    stderr: str


def run_and_interrupt(cmd: list[str], wait_s: float, ready: str | None = None) -> Interrupted:
    """Start ``cmd``, wait until ``ready`` appears on stderr (or ``wait_s`` seconds), send SIGINT
    and measure how long the child takes to exit."""
    child = subprocess.Popen(
        cmd, env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT
    )
    try:
        if ready is not None:
            assert child.stderr is not None
            seen = ""
            deadline = time.monotonic() + 60
            while ready not in seen and time.monotonic() < deadline:
                line = child.stderr.readline()
                if not line:
                    break
                seen += line
            time.sleep(wait_s)
        else:
            seen = ""
            time.sleep(wait_s)
        assert child.poll() is None, f"finished before the signal: {seen}"
        t0 = time.monotonic()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=60)
        return Interrupted(child.returncode, time.monotonic() - t0, out, seen + err)
    finally:
        if child.poll() is None:
            child.kill()
            child.communicate()


MAX_RSS_MB = 400


# Runs the command in a fresh wrapper process, so that the peak RSS it reports is the command's
# own (RUSAGE_CHILDREN of the test process would include every earlier child of the session).
_WRAPPER = (
    "import resource, subprocess, sys\n"
    "r = subprocess.run(sys.argv[1:])\n"
    "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, file=sys.stderr)\n"
    "sys.exit(r.returncode)\n"
)


def run_child(cmd: list[str]) -> tuple[subprocess.CompletedProcess[str], float, float]:
    """Run ``cmd``; return the result, its wall time (s) and its peak RSS (MB)."""
    t0 = time.monotonic()
    r = subprocess.run(
        [sys.executable, "-c", _WRAPPER, *map(str, cmd)],
        capture_output=True,
        text=True,
        env=env(),
        timeout=120,
    )
    wall = time.monotonic() - t0
    rss_mb = int(r.stderr.strip().splitlines()[-1]) / 1024
    return r, wall, rss_mb
