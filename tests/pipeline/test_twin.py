"""The digital-twin pick-up end to end, resume, report and the motor-never-on rule."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from trunkrs.cli import main
from trunkrs.hardware.emulator import DriveEmulator
from trunkrs.pipeline.pickup import STEPS, PickupOptions, run_pickup
from trunkrs.pipeline.rundir import RunFolder
from trunkrs.pipeline.twin import TwinConfig
from trunkrs.vision.compare import closest_approach
from trunkrs.vision.video_track import TipTrajectory

ARTEFACTS = [
    "calib.json",
    "snapshot.png",
    "scenario.toml",
    "plan.json",
    "drive.csv",
    "video.avi",
    "track.csv",
    "report.md",
    "fig13.png",
    "run.json",
]


def _without_step_times(report: str) -> str:
    """The report minus its step wall times (a re-run step takes a different time)."""
    return re.sub(r"^\| \w+ \| [0-9.]+ s \|$", "", report, flags=re.M)


def _closest_mm(report: str) -> float:
    m = re.search(r"^closest approach: ([0-9.]+) mm$", report, re.M)
    assert m, report
    return float(m.group(1))


def test_twin_pickup_reaches_the_target(twin_run: Path) -> None:
    for name in ARTEFACTS:
        assert (twin_run / name).stat().st_size > 0, name
    run = RunFolder.open(twin_run)
    assert all(run.is_complete(s) for s in STEPS)
    report = (twin_run / "report.md").read_text()
    assert _closest_mm(report) <= 10.0
    # The report's number is the tracked tip against the target; check it independently from
    # the twin's ground truth (the rendered chain's tip), which the tracker never saw.
    truth = np.load(twin_run / "twin_truth.npz")
    plan = json.loads((twin_run / "plan.json").read_text())
    target = (plan["target"]["x"], plan["target"]["y"])
    true_closest = closest_approach(truth["time_s"], truth["tip_xy_m"], target).distance_m
    assert abs(true_closest * 1e3 - _closest_mm(report)) < 1.5
    # The tracker follows the rendered tip to well under a millimetre.
    tip = TipTrajectory.from_csv(twin_run / "track.csv")
    err = np.hypot(*(tip.xy_m - truth["tip_xy_m"]).T)
    assert tip.valid.mean() > 0.95 and np.nanmax(err) < 1e-3
    # The twin is more damped than the planner's model: the paths differ measurably.
    rms = float(re.search(r"equal arc length S \| ([0-9.]+) mm", report).group(1))
    assert rms > 1.0
    # The motor ran the plan and was switched off.
    execute = run.step_info("execute")
    assert execute["motor_off_confirmed"] and execute["samples"] > 5  # a loaded host: few


def test_resume_from_a_completed_step_gives_the_same_report(twin_run_copy: Path) -> None:
    run = RunFolder.open(twin_run_copy)
    before = (twin_run_copy / "report.md").read_text()
    drive_mtime = (twin_run_copy / "drive.csv").stat().st_mtime_ns
    # A run killed during tracking: the manifest has everything up to execute.
    run.invalidate("track")
    run.invalidate("report")
    (twin_run_copy / "report.md").unlink()
    (twin_run_copy / "track.csv").write_text("torn")
    said: list[str] = []
    run_pickup(PickupOptions(out=twin_run_copy, resume=True, quiet=True), say=said.append)
    assert [s for s in said if s.endswith("complete, kept")] == [
        f"[{k}/{len(STEPS)}] {s}: complete, kept" for k, s in enumerate(STEPS[:5], 1)
    ]
    assert (twin_run_copy / "drive.csv").stat().st_mtime_ns == drive_mtime
    after = (twin_run_copy / "report.md").read_text()
    assert _without_step_times(after) == _without_step_times(before)
    assert after.count(" s |") == before.count(" s |")
    before = after
    # `trunkrs report` rewrites the same report.
    assert main(["report", str(twin_run_copy)]) == 0
    assert (twin_run_copy / "report.md").read_text() == before


def test_existing_run_folder_needs_resume(twin_run_copy: Path) -> None:
    assert main(["pickup", "--twin", "--out", str(twin_run_copy), "-q"]) == 2


@pytest.fixture()
def emulator():
    with DriveEmulator() as emu:
        yield emu


def _motor_never_on(emu: DriveEmulator) -> None:
    assert not any(c.upper().startswith("MO=1") for c in emu.commands())
    assert not emu.motor_on


def test_missing_calibration_fails_before_the_motor(tmp_path: Path, emulator, twin_run) -> None:
    rc = main(
        [
            "pickup",
            "--camera",
            str(twin_run / "video.avi"),
            "--port",
            emulator.device,
            "--calib",
            str(tmp_path / "missing.json"),
            "--out",
            str(tmp_path / "run"),
            "-q",
        ]
    )
    assert rc == 2
    _motor_never_on(emulator)
    assert emulator.commands() == []


def test_unreadable_camera_fails_before_the_motor(tmp_path: Path, emulator, twin_run) -> None:
    bad = tmp_path / "camera.avi"
    bad.write_bytes(b"not a video")
    out = tmp_path / "run"
    args = ["--port", emulator.device, "--calib", str(twin_run / "calib.json"), "--out", str(out)]
    assert main(["pickup", "--camera", str(bad), *args, "-q"]) == 2
    _motor_never_on(emulator)
    info = RunFolder.open(out).step_info("snapshot")
    assert not info["done"] and "CameraError" in info["error"]


def test_invalid_plan_fails_before_the_motor(tmp_path: Path, emulator, twin_run_copy) -> None:
    # A hardware-mode run whose first four steps are done, with a plan that is not feasible.
    run = RunFolder.open(twin_run_copy)
    run.data["settings"].update(
        mode="hardware", camera=str(twin_run_copy / "video.avi"), port=emulator.device
    )
    run.data["settings"].pop("twin")
    for step in ("execute", "track", "report"):
        run.invalidate(step)
    run.save()
    plan = json.loads((twin_run_copy / "plan.json").read_text())
    plan["feasible"] = False
    (twin_run_copy / "plan.json").write_text(json.dumps(plan))
    assert main(["pickup", "--resume", "--out", str(twin_run_copy), "-q"]) == 2
    _motor_never_on(emulator)
    assert emulator.commands() == []
    assert (
        "not a feasible torque plan" in RunFolder.open(twin_run_copy).step_info("execute")["error"]
    )


def test_drive_fault_mid_run_stops_with_the_motor_off(tmp_path: Path) -> None:
    out = tmp_path / "run"
    cfg = TwinConfig(fault="peak-current", fault_after=8)  # few: a loaded host runs few cycles
    opts = PickupOptions(out=out, twin=True, quiet=True, twin_config=cfg)
    with pytest.raises(Exception, match="fault|Fault|MF"):
        run_pickup(opts)
    run = RunFolder.open(out)
    assert all(run.is_complete(s) for s in ("calibration", "snapshot", "scene", "plan"))
    info = run.step_info("execute")
    assert not info["done"] and "DriveFault" in info["error"]
    rows = (out / "drive.csv").read_text().splitlines()
    assert 2 < len(rows) < 60  # the log so far is kept
    assert not (out / "video.avi").exists()
    assert math.isfinite(float(rows[-1].split(",")[0]))
