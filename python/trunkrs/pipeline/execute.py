"""The motor step: run the planned torque on the drive while the camera records.

Nothing here switches the motor on before every input is valid: :func:`check_inputs` loads the
calibration, the scenario and the plan (feasible, finite torque within the motor's limit) and the
camera is opened and has delivered a frame **before** the drive is even opened. The drive then
goes through :class:`~trunkrs.hardware.session.DriveSession`, whose start/stop sequences and
watchdog run on every exit path (see ``docs/hardware.md``)."""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from trunkrs.hardware import (
    ConstantTorque,
    DriveSession,
    ElmoDrive,
    MotorModel,
    SessionConfig,
    run_profile,
)
from trunkrs.pipeline.camera import Recorder, open_camera
from trunkrs.pipeline.errors import PipelineError
from trunkrs.pipeline.rundir import atomic_path
from trunkrs.pipeline.twin import TwinRig
from trunkrs.simulation import load_scenario
from trunkrs.vision.calibration import Calibration


@dataclass(frozen=True)
class PlannedRun:
    """What the motor is to do: the constant base torque (N·m) for ``duration_s`` (s)."""

    torque_nm: float
    angle_rad: float
    duration_s: float
    planned_distance_m: float


def read_plan(path: Path) -> dict[str, Any]:
    """Read ``plan.json`` (as written by the plan step)."""
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise PipelineError(f"plan {str(path)!r} does not exist") from None
    except (OSError, json.JSONDecodeError) as exc:
        raise PipelineError(f"plan {str(path)!r} is not readable JSON: {exc}") from None


def check_inputs(calib: Path, scenario: Path, plan: Path, motor: MotorModel) -> PlannedRun:
    """Validate everything the motor step depends on; raise before any hardware is touched."""
    Calibration.load(calib)
    sc = load_scenario(scenario)
    doc = json.loads(sc.to_json())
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
    duration = float(doc["sim"]["duration"])
    distance = (p.get("closest") or {}).get("distance")
    return PlannedRun(float(torque), float(angle), duration, float(distance or math.nan))


@dataclass(frozen=True)
class ExecuteResult:
    """Facts about the motor step for the manifest and the report."""

    samples: int
    achieved_rate_hz: float
    overruns: int
    frames: int
    motor_off_confirmed: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return dict(self.__dict__)


HARDWARE_WATCHDOG_S = 0.25
"""Host watchdog interval with a real drive, s."""
TWIN_WATCHDOG_S = 1.0
"""Host watchdog interval with the twin, s. The emulated drive answers from a thread of the same
Python process as the host, so anything that holds that interpreter (the twin's own simulation
bookkeeping, a loaded shared machine) delays host and drive together; a real drive has no such
coupling."""


def _run_session(
    port: str,
    motor: MotorModel,
    run: PlannedRun,
    rate_hz: float,
    log_path: Path,
    baud: int,
    watchdog_s: float = HARDWARE_WATCHDOG_S,
):
    drive = ElmoDrive.open(port, baud)
    session = DriveSession(drive, motor, SessionConfig(watchdog_s=watchdog_s))
    with drive, session:
        summary = run_profile(
            session, ConstantTorque(run.torque_nm), run.duration_s, rate_hz, log_path
        )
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
    return ExecuteResult(
        summary.samples,
        summary.achieved_rate_hz,
        summary.overruns,
        frames,
        bool(stop and stop.motor_off_confirmed),
    )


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
    with rig.drive(motor) as (port, _emulator, plant):
        summary, stop = _run_session(
            port, motor, run, rate_hz, log_path, 19200, watchdog_s=TWIN_WATCHDOG_S
        )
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
    return ExecuteResult(
        summary.samples,
        summary.achieved_rate_hz,
        summary.overruns,
        len(truth["time_s"]),
        bool(stop and stop.motor_off_confirmed),
    )


__all__ = [
    "ExecuteResult",
    "PlannedRun",
    "check_inputs",
    "execute_hardware",
    "execute_twin",
    "read_plan",
]
