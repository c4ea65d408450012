"""Run a torque profile on a started :class:`~trunkrs.hardware.session.DriveSession` at a fixed
control rate, logging every sample.

Each cycle: evaluate the profile, command the clamped current (``TC``), read ``IQ``, ``PX`` and
``VX``, write a log row; every ``status_every`` cycles read ``SR`` and stop with a
:class:`~trunkrs.hardware.errors.DriveFault` if the drive switched the motor off or reports a fault.
Cycles start on a fixed grid ``k / rate_hz``; a late cycle is counted as an overrun and the grid is
not caught up (no bursts). At the end the torque is set to zero and a last row is logged, so a
replayed log ends as the real run did. The motor itself is switched off by the session."""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from trunkrs.hardware.errors import ProfileError
from trunkrs.hardware.log import DriveLogWriter
from trunkrs.hardware.profile import TorqueProfile
from trunkrs.hardware.session import DriveSession, Sample


@dataclass(frozen=True)
class RunSummary:
    """Result of :func:`run_profile`: sample count, wall time (s), achieved rate (Hz, samples per
    second of wall time), cycles that started late, the largest |current command| sent (A), and
    the log path (or ``None``)."""

    samples: int
    wall_time_s: float
    achieved_rate_hz: float
    overruns: int
    max_abs_current_command_a: float
    log_path: Path | None


def estimated_max_rate_hz(baudrate: int, echo: bool) -> float:
    """Rough upper bound of the control rate (Hz) that an RS-232 line at ``baudrate`` (8N1, 10 bits
    per byte) can carry with one ``TC`` + ``IQ`` + ``PX`` + ``VX`` exchange per cycle and an ``SR``
    poll every 10 cycles: about 20 bytes sent, 23 received, and 20 more echoed when echo is on.
    Drive processing time is not included, so the real limit is lower."""
    sent, replies = 20 + 0.4, 23 + 0.7
    per_cycle = sent + replies + (sent if echo else 0.0)
    return baudrate / (10.0 * per_cycle)


MIN_WATCHDOG_S = 0.01
"""Shortest host watchdog interval accepted, s: below it the watchdog's own polling and the
operating system's scheduling alone make it trip."""
_TRANSACTION_BYTES = 20  # the longest control-loop exchange with echo ("IQ\r" twice + reply)


def check_loop_timing(
    rate_hz: float | None, watchdog_s: float | None, baudrate: int | None = None
) -> None:
    """Refuse control-loop settings under which the watchdog can only trip: an interval below
    :data:`MIN_WATCHDOG_S`, or one not longer than a control cycle (``1/rate_hz``) plus one
    transaction on the wire at ``baudrate`` (8N1). Raises
    :class:`~trunkrs.hardware.errors.ProfileError` naming the settings."""
    if watchdog_s is None:
        return
    if not (watchdog_s >= MIN_WATCHDOG_S and math.isfinite(watchdog_s)):
        raise ProfileError(
            f"invalid value for `--watchdog`: {watchdog_s:g} s (must be >= {MIN_WATCHDOG_S:g} s: "
            "a shorter host watchdog trips on scheduling jitter alone, before any cycle runs)"
        )
    wire_s = max(_TRANSACTION_BYTES * 10.0 / baudrate if baudrate else 0.0, MIN_WATCHDOG_S)
    period_s = 1.0 / rate_hz if rate_hz else 0.0
    if watchdog_s <= period_s + wire_s:
        slack = watchdog_s - wire_s
        hint = f"--rate above {1.0 / slack:.3g} Hz or " if slack > 0 else ""
        raise ProfileError(
            f"invalid combination `--rate {rate_hz:g}` with `--watchdog {watchdog_s:g}`: one "
            f"control cycle ({period_s:.3g} s) plus one transaction on the line ({wire_s:.3g} s) "
            f"is not shorter than the watchdog, which would trip on every cycle with the motor "
            f"on; use {hint}a longer --watchdog"
        )


def run_profile(
    session: DriveSession,
    profile: TorqueProfile,
    duration_s: float,
    rate_hz: float | None = 200.0,
    log_path: str | Path | None = None,
    status_every: int = 10,
    on_sample: Callable[[Sample], None] | None = None,
) -> RunSummary:
    """Execute ``profile`` for ``duration_s`` seconds at ``rate_hz`` (``None``: as fast as the link
    allows). Any exception (drive error, time-out, fault, watchdog, Ctrl-C) propagates after the log
    has been closed; the session's exit then switches the motor off."""
    if not (duration_s > 0 and math.isfinite(duration_s)):
        raise ValueError(f"duration_s must be positive, got {duration_s!r}")
    if rate_hz is not None and not (rate_hz > 0 and math.isfinite(rate_hz)):
        raise ValueError(f"rate_hz must be positive, got {rate_hz!r}")
    if status_every < 1:
        raise ValueError(f"status_every must be >= 1, got {status_every!r}")
    check_loop_timing(rate_hz, session.config.watchdog_s, session.drive.baudrate)
    period = 0.0 if rate_hz is None else 1.0 / rate_hz
    writer = DriveLogWriter(log_path) if log_path is not None else None
    samples = overruns = 0
    max_abs = 0.0
    with writer if writer is not None else contextlib.nullcontext():
        t0 = time.perf_counter()
        k = 0
        while True:
            t = time.perf_counter() - t0
            if t > duration_s:
                break
            sample = session.step(profile(t), t)
            max_abs = max(max_abs, abs(sample.current_command_a))
            if k % status_every == 0:
                session.check_status()
            if writer is not None:
                writer.write(sample)
            if on_sample is not None:
                on_sample(sample)
            samples += 1
            k += 1
            if period:
                next_start = k * period
                wait = next_start - (time.perf_counter() - t0)
                if wait > 0:
                    time.sleep(wait)
                else:
                    overruns += 1
                    skipped = math.floor(-wait / period)
                    k += skipped
        wall = time.perf_counter() - t0
        final = session.step(0.0, wall)
        if writer is not None:
            writer.write(final)
        session.check_status()
    return RunSummary(
        samples=samples,
        wall_time_s=wall,
        achieved_rate_hz=samples / wall if wall > 0 else 0.0,
        overruns=overruns,
        max_abs_current_command_a=max_abs,
        log_path=Path(log_path) if log_path is not None else None,
    )


__all__ = [
    "MIN_WATCHDOG_S",
    "RunSummary",
    "check_loop_timing",
    "estimated_max_rate_hz",
    "run_profile",
]
