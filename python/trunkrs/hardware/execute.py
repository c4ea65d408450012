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
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from trunkrs.hardware.clock import WALL_CLOCK, Clock
from trunkrs.hardware.errors import ProfileError
from trunkrs.hardware.log import DriveLogWriter
from trunkrs.hardware.profile import TorqueProfile
from trunkrs.hardware.session import DriveSession, Sample


@dataclass(frozen=True)
class RunSummary:
    """Result of :func:`run_profile` (times in s on the run's clock, currents in A).

    ``samples``: cycles run; ``wall_time_s``: from the start to the final zero-torque command;
    ``achieved_rate_hz``: samples per second of that time; ``overruns``: cycles that started late;
    ``max_abs_current_command_a``: the largest |current command| sent; ``log_path``.
    What the drive really did: ``on_time_s``, from the first ``TC`` to the acknowledgement of the
    final ``TC=0``; ``max_tc_gap_s``, the longest interval between two acknowledged ``TC``
    commands (a stalled cycle shows here); ``planned_cycles``, ``duration * rate``."""

    samples: int
    wall_time_s: float
    achieved_rate_hz: float
    overruns: int
    max_abs_current_command_a: float
    log_path: Path | None
    on_time_s: float = math.nan
    max_tc_gap_s: float = math.nan
    planned_cycles: int = 0
    duration_s: float = math.nan
    rate_hz: float | None = None

    def timing_warnings(self) -> list[str]:
        """What went wrong with the timing, in words (empty when the run kept to its plan):
        late cycles beyond 10 %, a rate below 90 % of the one asked, a stalled cycle (a gap
        between torque commands longer than 3 periods and 20 ms), an on-time off the plan by more
        than one period plus 5 ms."""
        out: list[str] = []
        if self.rate_hz:
            period = 1.0 / self.rate_hz
            if self.samples and self.overruns > 0.1 * self.samples:
                out.append(f"{self.overruns} of {self.samples} cycles were late")
            if self.achieved_rate_hz < 0.9 * self.rate_hz:
                out.append(
                    f"the rate was {self.achieved_rate_hz:.0f} Hz of the {self.rate_hz:g} Hz asked"
                )
        else:
            period = 0.0
        if math.isfinite(self.max_tc_gap_s) and self.max_tc_gap_s > max(3 * period, 0.02):
            out.append(f"a drive cycle stalled for {self.max_tc_gap_s * 1e3:.0f} ms")
        if math.isfinite(self.on_time_s) and math.isfinite(self.duration_s):
            if abs(self.on_time_s - self.duration_s) > period + 0.005:
                out.append(
                    f"the torque was on for {self.on_time_s:.3f} s instead of "
                    f"{self.duration_s:.3f} s"
                )
        return out

    def to_dict(self) -> dict[str, object]:
        """JSON-ready (the log path as a string)."""
        d = dict(self.__dict__)
        d["log_path"] = None if self.log_path is None else str(self.log_path)
        d["warnings"] = self.timing_warnings()
        return d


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
    clock: Clock = WALL_CLOCK,
) -> RunSummary:
    """Execute ``profile`` for ``duration_s`` seconds at ``rate_hz`` (``None``: as fast as the link
    allows). Any exception (drive error, time-out, fault, watchdog, Ctrl-C) propagates after the log
    has been closed; the session's exit then switches the motor off. ``clock`` times the cycles
    (a :class:`~trunkrs.hardware.clock.VirtualClock` shared with an emulator makes the run
    deterministic)."""
    if not (duration_s > 0 and math.isfinite(duration_s)):
        raise ValueError(f"duration_s must be positive, got {duration_s!r}")
    if rate_hz is not None and not (rate_hz > 0 and math.isfinite(rate_hz)):
        raise ValueError(f"rate_hz must be positive, got {rate_hz!r}")
    if status_every < 1:
        raise ValueError(f"status_every must be >= 1, got {status_every!r}")
    check_loop_timing(rate_hz, session.config.watchdog_s, session.drive.baudrate)
    period = 0.0 if rate_hz is None else 1.0 / rate_hz
    now = clock.now
    writer = DriveLogWriter(log_path) if log_path is not None else None
    samples = overruns = 0
    max_abs = 0.0
    last_ack = math.nan
    max_gap = 0.0
    with writer if writer is not None else contextlib.nullcontext():
        t0 = now()

        def since_start() -> float:
            return now() - t0

        k = 0
        while True:
            t = since_start()
            if t > duration_s:
                break
            sample = session.step(profile(t), t, since_start)
            if samples:
                max_gap = max(max_gap, sample.tc_acked_s - last_ack)
            last_ack = sample.tc_acked_s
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
                wait = next_start - since_start()
                if wait > 0:
                    clock.sleep(wait)
                else:
                    overruns += 1
                    skipped = math.floor(-wait / period)
                    k += skipped
        wall = since_start()
        final = session.step(0.0, wall, since_start)
        if samples:
            max_gap = max(max_gap, final.tc_acked_s - last_ack)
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
        on_time_s=final.tc_acked_s,
        max_tc_gap_s=max_gap if samples > 1 else math.nan,
        planned_cycles=round(duration_s * rate_hz) if rate_hz else 0,
        duration_s=duration_s,
        rate_hz=rate_hz,
    )


__all__ = [
    "MIN_WATCHDOG_S",
    "RunSummary",
    "check_loop_timing",
    "estimated_max_rate_hz",
    "run_profile",
]
