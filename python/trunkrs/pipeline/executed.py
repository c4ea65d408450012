"""What the motor really did in a run: the torque profile rebuilt from the drive log, and the
executed scenario (``executed.toml``) that identification fits to.

The drive holds each ``TC`` until the next one, so the torque is a staircase over the commands,
not a line through the cycle samples. Each step is placed where the drive applied it: between
the cycle start (``t_s``, just before ``TC`` was sent) and the drive's acknowledgement
(``tc_acked_s``), at their midpoint; the current loop follows within about a millisecond, which
is modelled by a linear rise over :data:`CURRENT_RISE_S` (a first-order lag with τ = 1 ms has the
same impulse as a ramp over 2τ). A stalled cycle therefore appears as what it was: the torque
held on until the late command arrived.

The command is what the record uses; the drive's measured current ``IQ`` is compared with it, and
a difference beyond :data:`MEASURED_TOLERANCE` of the largest command is reported (the drive did
not follow, e.g. a current limit or a voltage-limited current loop)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from trunkrs.hardware.log import read_drive_log
from trunkrs.pipeline import scenario_doc as sd
from trunkrs.pipeline.errors import IdentificationError

CURRENT_RISE_S = 0.002
"""Rise time of the modelled current step, s (twice the current loop's 1 ms time constant)."""
MEASURED_TOLERANCE = 0.05
"""Relative difference between measured and commanded torque that is reported."""
EXECUTED = "executed.toml"
"""The executed scenario in a run folder: the scene, the start angle of the plan and the torque
the drive really applied (from ``drive.csv``)."""
FIT_TAIL_S = 0.15
"""How long after the torque went off the fit window extends, s."""


def executed_torque(log_path: Path) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """The torque the drive applied, as a piecewise-linear profile ``(times_s, torques_nm)`` on
    the log's clock, and warnings about the record (see the module docstring)."""
    log = read_drive_log(log_path)
    t_start, acked = log["t_s"], log["tc_acked_s"]
    command, measured = log["torque_command_nm"], log["torque_measured_nm"]
    if len(t_start) < 2:
        raise IdentificationError(f"drive log {str(log_path)!r} has fewer than 2 cycles")
    warnings: list[str] = []
    if not np.all(np.isfinite(acked)):
        warnings.append(
            "the drive log has no TC acknowledgement times (written by an older trunkrs): the "
            "torque is the measured current at the cycle starts, joined by straight lines, which "
            "can misplace the end of the torque by a cycle or more"
        )
        times, torques = _strictly_increasing(t_start, measured)
        times = np.append(times, times[-1] + CURRENT_RISE_S)
        torques = np.append(torques, 0.0)
        return times, torques, warnings
    applied = 0.5 * (t_start + acked)
    knots_t: list[float] = [float(applied[0])]
    knots_v: list[float] = [0.0]
    previous = 0.0
    for k, (t, v) in enumerate(zip(applied, command, strict=True)):
        if v == previous:
            continue
        nxt = applied[k + 1] if k + 1 < len(applied) else np.inf
        rise = min(CURRENT_RISE_S, 0.5 * (nxt - t))
        if t > knots_t[-1]:
            knots_t.append(float(t))
            knots_v.append(previous)
        knots_t.append(float(t + rise) if t + rise > knots_t[-1] else knots_t[-1] + 1e-9)
        knots_v.append(float(v))
        previous = float(v)
    if len(knots_t) < 2:
        knots_t.append(knots_t[0] + CURRENT_RISE_S)
        knots_v.append(0.0)
    scale = float(np.max(np.abs(command))) or 1.0
    steady = np.r_[False, command[1:] == command[:-1]]
    if steady.any():
        gap = float(np.median(np.abs(measured[steady] - command[steady])))
        if gap > MEASURED_TOLERANCE * scale:
            warnings.append(
                f"the drive's measured current differs from the command by {gap / scale:.0%} of "
                "the largest command (median over steady cycles): the record uses the command; "
                "check the current limits and the current loop"
            )
    return np.asarray(knots_t), np.asarray(knots_v), warnings


def _strictly_increasing(t: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    keep = np.r_[True, np.diff(np.maximum.accumulate(t)) > 0] & np.isfinite(t)
    return t[keep], v[keep]


def executed_doc(
    scene_doc: Mapping[str, Any], plan: Mapping[str, Any], log_path: Path
) -> tuple[dict[str, Any], tuple[float, float], list[str]]:
    """The executed scenario: ``scene_doc`` (the planner's scene and model) with the plan's start
    angle and the torque from the drive log, its fit window (s, from 0 to :data:`FIT_TAIL_S` after
    the torque went off) and the record's warnings."""
    times, torques, warnings = executed_torque(log_path)
    tol = 1e-4 * float(np.max(np.abs(torques)) or 1.0)
    doc = sd.with_torque_profile(scene_doc, *sd.simplify_profile(times, torques, tol))
    doc["start"] = {"angle": float(plan["angle"])}
    window = (0.0, float(times[-1]) + FIT_TAIL_S)
    doc["sim"] = dict(doc["sim"], duration=window[1])
    return doc, window, warnings


__all__ = [
    "CURRENT_RISE_S",
    "EXECUTED",
    "FIT_TAIL_S",
    "MEASURED_TOLERANCE",
    "executed_doc",
    "executed_torque",
]
