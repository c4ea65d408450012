"""The motor step: run the planned torque on the drive while the camera records.

Nothing here switches the motor on before every input is valid: :func:`check_inputs` loads the
calibration, the scenario and the plan (feasible, finite torque within the motor's limit) and the
camera is opened and has delivered a frame **before** the drive is even opened. The drive then
goes through :class:`~trunkrs.hardware.session.DriveSession`, whose start/stop sequences and
watchdog run on every exit path (see ``docs/hardware.md``)."""

from __future__ import annotations

import contextlib
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from trunkrs.hardware import (
    ConstantTorque,
    DriveConfig,
    DriveConnectionError,
    DriveFault,
    DriveProtocolError,
    DriveSession,
    DriveTimeout,
    ElmoDrive,
    MotorModel,
    SessionConfig,
    SessionTerminated,
    StopReport,
    read_drive_log,
    run_profile,
)
from trunkrs.hardware.clock import WALL_CLOCK, Clock
from trunkrs.hardware.emulator import DriveEmulator
from trunkrs.hardware.execute import RunSummary
from trunkrs.pipeline.errors import PipelineError
from trunkrs.pipeline.rundir import atomic_path
from trunkrs.pipeline.twin import TwinRig
from trunkrs.simulation import load_scenario
from trunkrs.vision.calibration import Calibration
from trunkrs.vision.camera import Recorder, open_camera


@dataclass(frozen=True)
class PlannedRun:
    """What the motor is to do: the constant base torque (N·m) for ``duration_s`` (s)."""

    torque_nm: float
    angle_rad: float
    duration_s: float
    planned_distance_m: float


def read_plan(path: Path) -> dict[str, Any]:
    """Read ``plan.json`` (as written by the plan step)."""
    from trunkrs.outputs import read_text_input

    text = read_text_input(path, "plan", PipelineError)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise PipelineError(f"plan {str(path)!r} is not readable JSON: {exc}") from None


def check_inputs(calib: Path, scenario: Path, plan: Path, motor: MotorModel) -> PlannedRun:
    """Validate everything the motor step depends on; raise before any hardware is touched."""
    Calibration.load(calib)
    sc = load_scenario(scenario)
    p = read_plan(plan)
    if p.get("kind") != "torque_angle" or not p.get("feasible"):
        raise PipelineError(f"plan {str(plan)!r} is not a feasible torque plan")
    torque, angle = p.get("torque"), p.get("angle")
    if not isinstance(torque, (int, float)) or not math.isfinite(torque):
        raise PipelineError(f"plan {str(plan)!r}: invalid torque {torque!r}")
    if not isinstance(angle, (int, float)) or not math.isfinite(angle):
        raise PipelineError(f"plan {str(plan)!r}: invalid angle {angle!r}")
    if abs(torque) > motor.max_output_torque_nm:
        raise PipelineError(
            f"plan torque {torque:.4g} N·m exceeds what the motor's current limit allows "
            f"({motor.max_output_torque_nm:.4g} N·m); the clamp would change the plan"
        )
    duration = float(sc.sim["duration"])
    distance = (p.get("closest") or {}).get("distance")
    return PlannedRun(float(torque), float(angle), duration, float(distance or math.nan))


@dataclass(frozen=True)
class ExecuteResult:
    """Facts about the motor step for the manifest and the report: what the drive really did
    (:class:`~trunkrs.hardware.execute.RunSummary`: cycles, late cycles, real rate and on-time,
    the longest gap between torque commands, timing warnings), the frames recorded, the stop
    report, and on the twin the drive's own view (``twin_drive``: the on-time between the first
    non-zero and the final zero ``TC`` as the emulated drive executed them)."""

    summary: RunSummary
    frames: int
    stop: StopReport | None
    twin_drive: dict[str, Any] | None = None

    @property
    def motor_off_confirmed(self) -> bool:
        """The drive confirmed MO=0 after the run."""
        return bool(self.stop and self.stop.motor_off_confirmed)

    @property
    def warnings(self) -> list[str]:
        """Timing warnings (see :meth:`RunSummary.timing_warnings`)."""
        return self.summary.timing_warnings()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (the manifest's ``execute`` record)."""
        d = self.summary.to_dict()
        d.pop("log_path", None)
        d.update(
            frames=self.frames,
            motor_off_confirmed=self.motor_off_confirmed,
            stop=None if self.stop is None else self.stop.to_dict(),
        )
        if self.twin_drive is not None:
            d["twin_drive"] = self.twin_drive
        return d


HARDWARE_WATCHDOG_S = 0.25
"""Host watchdog interval with a real drive, s."""
TWIN_WATCHDOG_S = 1.0
"""Host watchdog interval with the real-time twin, s. The emulated drive answers from a thread of
the same Python process as the host, so anything that holds that interpreter (the twin's own
simulation bookkeeping, a loaded shared machine) delays host and drive together; a real drive has
no such coupling."""
VIRTUAL_TWIN_WATCHDOG_S = 3.0
VIRTUAL_TWIN_COMMAND_TIMEOUT_S = 1.0
"""With the twin's virtual clock the emulator integrates the chain before it answers, in real
time that the virtual clock does not see; these real-time limits only have to catch a dead
emulator."""
DEAD_DRIVE_ERRORS = (DriveTimeout, DriveProtocolError, DriveConnectionError)


def describe_drive_failure(exc: BaseException, log_path: Path) -> dict[str, Any]:
    """What the run folder records about a motor step that failed: the kind of failure (``dead``:
    the drive stopped answering; ``fault``: it reported one; ``signal``, ``interrupted``,
    ``error``), the message, the cycles logged and the time of the last one (s)."""
    if isinstance(exc, DEAD_DRIVE_ERRORS):
        kind = "dead"
    elif isinstance(exc, DriveFault):
        kind = "fault"
    elif isinstance(exc, SessionTerminated):
        kind = "signal"
    elif isinstance(exc, KeyboardInterrupt):
        kind = "interrupted"
    else:
        kind = "error"
    cycles, last = 0, None
    try:
        log = read_drive_log(log_path)
        cycles = len(log["t_s"])
        last = float(log["t_s"][-1]) if cycles else None
    except Exception:  # noqa: BLE001 - the record must not hide the real failure
        pass
    return {"failure": kind, "message": str(exc), "cycles_logged": cycles, "last_cycle_s": last}


def _run_session(
    port: str,
    motor: MotorModel,
    run: PlannedRun,
    rate_hz: float,
    log_path: Path,
    baud: int,
    watchdog_s: float = HARDWARE_WATCHDOG_S,
    clock: Clock = WALL_CLOCK,
    drive_config: DriveConfig | None = None,
) -> tuple[RunSummary, StopReport | None]:
    drive = ElmoDrive.open(port, baud, config=drive_config)
    session = DriveSession(drive, motor, SessionConfig(watchdog_s=watchdog_s))
    try:
        with drive, session:
            summary = run_profile(
                session,
                ConstantTorque(run.torque_nm),
                run.duration_s,
                rate_hz,
                log_path,
                clock=clock,
            )
    except BaseException as exc:
        record = describe_drive_failure(exc, log_path)
        stop = session.stop_report
        record["stop"] = None if stop is None else stop.to_dict()
        with contextlib.suppress(AttributeError, TypeError):
            exc.drive_record = record  # type: ignore[attr-defined]
        raise
    return summary, session.stop_report


def execute_hardware(
    run: PlannedRun,
    *,
    camera: str,
    port: str,
    baud: int,
    motor: MotorModel,
    rate_hz: float,
    log_path: Path,
    video_path: Path,
    fps: float,
    pre_roll_s: float = 0.2,
    post_roll_s: float = 0.5,
) -> ExecuteResult:
    """Record with the camera while the drive runs the plan (a real rig)."""
    cam = open_camera(camera)  # fails here, before the drive is opened
    try:
        rate = fps or cam.fps or 120.0
        with atomic_path(video_path) as tmp:
            rec = Recorder(cam, tmp, rate, cam.size).start()
            try:
                time.sleep(pre_roll_s)
                summary, stop = _run_session(port, motor, run, rate_hz, log_path, baud)
                time.sleep(post_roll_s)
            finally:
                frames = rec.stop()
    finally:
        cam.close()
    return ExecuteResult(summary, frames, stop)


def _drive_side_on_time(emulator: DriveEmulator) -> dict[str, Any]:
    """The on-time as the emulated drive executed the torque commands (its own clock)."""
    times = [
        (r.time_s, float(r.text[3:]))
        for r in list(emulator.received)
        if r.text.startswith("TC=") and r.error is None and r.motor_on_before
    ]
    on = [t for t, a in times if a != 0.0]
    if not on:
        return {"on_time_s": None, "torque_commands": len(times)}
    first = on[0]
    off = next((t for t, a in times if t > on[-1] and a == 0.0), None)
    return {
        "on_time_s": None if off is None else off - first,
        "torque_commands": len(times),
    }


def execute_twin(
    run: PlannedRun,
    rig: TwinRig,
    *,
    motor: MotorModel,
    rate_hz: float,
    log_path: Path,
    video_path: Path,
    truth_path: Path,
) -> ExecuteResult:
    """Run the plan on the twin: emulated drive → simulated chain; then render the video."""
    clock = rig.make_clock()
    if clock is None:
        settings: dict[str, Any] = {"watchdog_s": TWIN_WATCHDOG_S}
    else:
        settings = {
            "watchdog_s": VIRTUAL_TWIN_WATCHDOG_S,
            "clock": clock,
            "drive_config": DriveConfig(command_timeout_s=VIRTUAL_TWIN_COMMAND_TIMEOUT_S),
        }
    with rig.drive(motor, clock) as (port, emulator, plant):
        summary, stop = _run_session(port, motor, run, rate_hz, log_path, 19200, **settings)
        drive_view = _drive_side_on_time(emulator)
    if plant.first_torque_s is None or plant.last_torque_s is None:
        raise PipelineError("the twin's chain never received a torque")
    with atomic_path(video_path) as tmp:
        truth = rig.write_video(plant, plant.first_torque_s, plant.last_torque_s, tmp)
    with atomic_path(truth_path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(
                fh,
                torque_on_s=plant.first_torque_s,
                torque_off_s=plant.last_torque_s,
                **truth,
            )
    drive_view["plant_on_time_s"] = plant.last_torque_s - plant.first_torque_s
    return ExecuteResult(summary, len(truth["time_s"]), stop, drive_view)


__all__ = [
    "DEAD_DRIVE_ERRORS",
    "ExecuteResult",
    "describe_drive_failure",
    "PlannedRun",
    "check_inputs",
    "execute_hardware",
    "execute_twin",
    "read_plan",
]
