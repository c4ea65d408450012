"""Helpers shared by the simulator benchmarks: timing with CPU time, scenario variants, errors."""

from __future__ import annotations

import os
import re
import statistics
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import trunkrs

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

# The solver counters the benchmark reports when the compiled core has them (older builds have
# only some; the table then shows "–" and the keys it does have are printed).
STAT_KEYS = (
    "steps",
    "steps_free",
    "steps_contact",
    "rejected_steps",
    "rejected_error",
    "rejected_newton",
    "rhs_evaluations",
    "jacobian_evaluations",
    "factorizations",
    "newton_iterations",
    "newton_failures",
    "restarts",
)


@dataclass(frozen=True)
class Timing:
    """Median wall time and mean process CPU time (all threads) per call, s; the last result."""

    wall_s: float
    cpu_s: float
    reps: int
    result: Any


def timed(
    fn: Callable[[], Any], min_reps: int = 3, max_reps: int = 7, budget_s: float = 1.0
) -> Timing:
    """Call ``fn`` at least ``min_reps`` times, and more (up to ``max_reps``) while the total wall
    time is under ``budget_s``. The wall time is the median per call, the CPU time
    (``time.process_time``: the whole process, all threads) the mean per call."""
    walls: list[float] = []
    c0 = time.process_time()
    start = time.perf_counter()
    result = None
    while len(walls) < min_reps or (
        len(walls) < max_reps and time.perf_counter() - start < budget_s
    ):
        t0 = time.perf_counter()
        result = fn()
        walls.append(time.perf_counter() - t0)
    cpu = (time.process_time() - c0) / len(walls)
    return Timing(statistics.median(walls), cpu, len(walls), result)


def with_sim_keys(scenario: trunkrs.Scenario, **keys: Any) -> trunkrs.Scenario:
    """The scenario with ``[sim]`` keys set that ``Scenario.replace`` does not take (``method``,
    ``max_steps``, ``max_step``): rewritten in its TOML text and parsed again (so validated)."""
    text = scenario.to_toml()
    head, sep, tail = text.partition("[sim]\n")
    if not sep:
        raise ValueError("scenario TOML has no [sim] table")
    body, nxt, rest = tail.partition("\n[")
    for key, value in keys.items():
        line = f"{key} = {_toml_value(value)}"
        pattern = re.compile(rf"^{re.escape(key)} = .*$", re.M)
        body = pattern.sub(line, body) if pattern.search(body) else body.rstrip("\n") + "\n" + line
    return trunkrs.Scenario.from_toml(head + sep + body + nxt + rest, "benchmark")


def _toml_value(value: Any) -> str:
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def free_chain_toml(n: int, duration: float, rtol: float = 1e-5, atol: float = 1e-7) -> str:
    """The Fig. 1 chain and torque (10 links' total length and mass split over ``n`` links),
    free of obstacles."""
    return f"""
[chain]
links = {n}
length = 0.4
mass = 0.03
mass_model = "center"
damping = 5e-3
[start]
angle = -0.2618
[torque]
kind = "constant"
value = 0.085
[sim]
duration = {duration!r}
output_dt = 0.001
rtol = {rtol!r}
atol = {atol!r}
"""


def reference(scenario: trunkrs.Scenario) -> trunkrs.Trajectory:
    """The converged reference: trunkrs Radau5 at rtol 1e-9, atol 1e-11."""
    tight = with_sim_keys(scenario.replace(rtol=1e-9, atol=1e-11), method="radau5")
    return trunkrs.simulate(tight)


def max_tip_error(tip: np.ndarray, ref: np.ndarray) -> float:
    """Largest distance between two tip paths on the same grid, m."""
    k = min(len(tip), len(ref))
    return float(np.hypot(*(tip[:k] - ref[:k]).T).max())


def stat(stats: dict[str, Any], key: str) -> str:
    """One counter as table text; "–" when this build of the core does not report it."""
    v = stats.get(key)
    if v is None:
        return "–"
    return f"{v:.3g}" if isinstance(v, float) else str(v)


def missing_stats_note(stats: dict[str, Any]) -> list[str]:
    """A line naming the counters this build lacks and listing the ones it has."""
    missing = [k for k in STAT_KEYS if k not in stats]
    if not missing:
        return []
    return [
        "",
        f"(This build of the core does not report {', '.join(missing)}; "
        f"it reports: {', '.join(sorted(stats))}.)",
    ]


def check_writable(path: Path) -> None:
    """Fail before any work, with a message naming the path, if the report cannot be written."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, prefix=".w-", delete=True):
            pass
    except OSError as e:
        raise SystemExit(f"cannot write the report {path}: {e.strerror or e}") from None


def write_atomic(path: Path, text: str) -> None:
    """Write via a temporary file in the same folder and rename into place."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}-")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.chmod(tmp, 0o644)  # mkstemp makes files private; a report is for everyone
    os.replace(tmp, path)
