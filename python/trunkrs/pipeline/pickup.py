"""The pick-up, end to end (paper §5.2): snapshot → scene → plan → drive while recording → track
→ compare, each step writing its artefact into the run folder.

=============  ===========================================================================
step           artefacts
=============  ===========================================================================
calibration    ``calib.json`` (copied from ``--calib``; the twin renders and calibrates
               ``calib/board_*.png``)
snapshot       ``snapshot.png``
scene          ``scenario.toml`` (obstacles, target, start angle from the snapshot; the rest
               from the template; the GA's angle range pinned to the angle seen)
plan           ``plan.json`` (the GA's torque for the start angle seen)
execute        ``drive.csv`` (the drive log: every ``TC`` with the time the drive acknowledged
               it), ``executed.toml`` (the scene with the start angle of the plan and the
               torque the drive really applied: what identification fits to), ``video.avi``
               (+ ``twin_truth.npz`` on the twin); run.json records the real rate, late
               cycles, the real on-time, timing warnings and, if the drive failed, how
track          ``track.csv`` (the tip in world metres, one row per frame)
report         ``report.md``, ``fig13.png``
=============  ===========================================================================

The motor is switched on only in ``execute``, after the calibration, the scenario and the plan
have been validated again and the camera has delivered a frame. Every setting is checked before
the run folder is created, so a bad one is never stored."""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2

from trunkrs.hardware.execute import check_loop_timing
from trunkrs.hardware.motor import load_motor
from trunkrs.limits import MAX_FPS, MAX_THREADS, check_cap
from trunkrs.pipeline import scenario_doc as sd
from trunkrs.pipeline.errors import PipelineError
from trunkrs.pipeline.execute import (
    HARDWARE_WATCHDOG_S,
    TWIN_WATCHDOG_S,
    check_inputs,
    execute_hardware,
    execute_twin,
    read_plan,
)
from trunkrs.pipeline.executed import EXECUTED, executed_doc
from trunkrs.pipeline.report import write_report
from trunkrs.pipeline.rundir import RunFolder, atomic_path, atomic_write_text
from trunkrs.pipeline.twin import BOARD, SQUARE_M, TwinConfig, TwinRig, twin_template
from trunkrs.planner.api import plan as run_plan
from trunkrs.vision.calibration import Calibration, calibrate
from trunkrs.vision.camera import open_camera
from trunkrs.vision.markers import MarkerConfig
from trunkrs.vision.scene import DEFAULT_SCENARIO, extract_scene, scenario_dict
from trunkrs.vision.video_track import track_video

STEPS = ("calibration", "snapshot", "scene", "plan", "execute", "track", "report")
ANGLE_PIN_RAD = 1e-4
"""Half-width of the GA's start-angle range around the angle seen in the snapshot: the chain
starts where it lies, so only the torque is planned."""
MAX_TIP_SPEED_M_S = 5.0
DEFAULT_RATE_HZ = 200.0
MAX_GA_SIZE = 1_000_000
RESUME_OVERRIDES = {
    "population": "plan",
    "generations": "plan",
    "seed": "plan",
    "rate_hz": "execute",
}
"""Settings that ``--resume`` may change, and the step from which the run is redone."""


@dataclass
class PickupOptions:
    """Settings of a pick-up run (see ``trunkrs pickup --help``)."""

    out: Path
    twin: bool = False
    camera: str | None = None
    port: str | None = None
    baud: int = 19200
    calib: Path | None = None
    motor: Path | None = None
    template: Path | None = None
    markers: Path | None = None
    fps: float | None = None
    rate_hz: float | None = None
    """Control rate, Hz (``None``: :data:`DEFAULT_RATE_HZ`, or the stored one on resume)."""
    population: int | None = None
    generations: int | None = None
    seed: int | None = None
    threads: int | None = None
    resume: bool = False
    replan: bool = False
    quiet: bool = False
    twin_config: TwinConfig = field(default_factory=TwinConfig)

    def validate(self) -> None:
        """Check every setting (types and ranges); raises :class:`PipelineError` naming it."""
        from trunkrs._args import int_arg
        from trunkrs.hardware.drive import check_baudrate
        from trunkrs.hardware.errors import ProfileError
        from trunkrs.hardware.execute import check_loop_timing

        try:
            check_baudrate(self.baud)
            if self.rate_hz is not None:
                if not (isinstance(self.rate_hz, (int, float)) and self.rate_hz > 0) or not (
                    math.isfinite(self.rate_hz)
                ):
                    raise ProfileError(
                        f"invalid value for `--rate`: {self.rate_hz!r} (must be a finite number "
                        "> 0, Hz)"
                    )
                watchdog = TWIN_WATCHDOG_S if self.twin else HARDWARE_WATCHDOG_S
                check_loop_timing(self.rate_hz, watchdog, None if self.twin else self.baud)
        except ProfileError as exc:
            raise PipelineError(str(exc)) from None
        checks = {
            "--population": (self.population, 2, MAX_GA_SIZE),
            "--generations": (self.generations, 1, MAX_GA_SIZE),
            "--seed": (self.seed, 0, 2**64 - 1),
            "--threads": (self.threads, 1, MAX_THREADS),
        }
        for flag, (value, lo, hi) in checks.items():
            int_arg(flag, value, lo, PipelineError)
            if value is not None and value > hi:
                raise PipelineError(f"invalid value for `{flag}`: {value} (must be <= {hi})")
        if self.fps is not None and not (self.fps > 0 and math.isfinite(self.fps)):
            raise PipelineError(f"invalid value for `--fps`: {self.fps!r} (must be > 0)")
        if self.fps is not None:
            check_cap("--fps", self.fps, MAX_FPS, PipelineError)

    def check_plan_size(self, template: dict[str, Any]) -> None:
        """The GA's simulations, population × (generations + 1), within the planner's cap, with
        the template's values for what is not given (else the plan step would fail late)."""
        from trunkrs.planner.api import DEFAULT_MAX_EVALUATIONS

        plan = template.get("plan", {}) if isinstance(template, dict) else {}
        pop = self.population if self.population is not None else plan.get("population")
        gen = self.generations if self.generations is not None else plan.get("generations")
        if isinstance(pop, int) and isinstance(gen, int):
            runs = pop * (gen + 1)
            if runs > DEFAULT_MAX_EVALUATIONS:
                raise PipelineError(
                    f"invalid GA size: population {pop} x (generations {gen} + 1) = {runs} "
                    f"simulations exceeds the planner's cap of {DEFAULT_MAX_EVALUATIONS}"
                )

    def settings(self) -> dict[str, Any]:
        """JSON-ready settings for the manifest (what a resumed run reuses)."""
        d: dict[str, Any] = {
            "mode": "twin" if self.twin else "hardware",
            "camera": self.camera,
            "port": self.port,
            "baud": self.baud,
            "calib": None if self.calib is None else str(self.calib),
            "motor": None if self.motor is None else str(self.motor),
            "template": None if self.template is None else str(self.template),
            "markers": None if self.markers is None else str(self.markers),
            "fps": self.fps,
            "rate_hz": DEFAULT_RATE_HZ if self.rate_hz is None else self.rate_hz,
            "population": self.population,
            "generations": self.generations,
            "seed": self.seed,
        }
        if self.twin:
            d["twin"] = self.twin_config.to_dict()
        return d


def check_stored_settings(s: dict[str, Any], out: Path, where: str) -> None:
    """Check the settings a resumed run reads from its manifest as the command line's are
    checked (:meth:`PickupOptions.validate`, the twin's own checks), so that an edited or
    damaged ``run.json`` is a :class:`PipelineError` naming the setting, not a ``KeyError``
    later."""

    def bad(key: str, why: str) -> PipelineError:
        return PipelineError(
            f"{where}: setting {key!r} {why} (the run folder was edited or is damaged; start a "
            "new run with another --out)"
        )

    mode = s.get("mode")
    if mode not in ("twin", "hardware"):
        raise bad("mode", f"is {mode!r}, not 'twin' or 'hardware'")
    for key in ("camera", "port", "calib", "motor", "template", "markers"):
        value = s.get(key)
        if value is not None and not isinstance(value, str):
            raise bad(key, f"is {value!r}, not a string")
    for key in ("camera", "port", "calib", "motor", "template", "markers", "fps"):
        s.setdefault(key, None)  # a step that needs a missing one says so (Pickup.needed)
    s.setdefault("baud", 19200)
    for key in ("baud", "population", "generations", "seed"):
        value = s.get(key)
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)):
            raise bad(key, f"is {value!r}, not an integer")
    for key in ("fps", "rate_hz"):
        value = s.get(key)
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))):
            raise bad(key, f"is {value!r}, not a number")
    opts = PickupOptions(
        out=out,
        twin=mode == "twin",
        baud=s.get("baud", 19200),
        fps=s.get("fps"),
        rate_hz=s.get("rate_hz"),
        population=s.get("population"),
        generations=s.get("generations"),
        seed=s.get("seed"),
    )
    try:
        opts.validate()
    except PipelineError as exc:
        raise PipelineError(f"{where}: stored {exc}") from None
    if mode == "twin":
        twin = s.get("twin")
        if not isinstance(twin, dict):
            raise bad("twin", f"is {twin!r}, not an object")
        try:
            TwinConfig.from_dict(twin)
        except (TypeError, ValueError, PipelineError) as exc:
            raise bad("twin", f"is invalid ({exc})") from None


class Pickup:
    """One pick-up run in a run folder; :meth:`run` executes the missing steps in order."""

    def __init__(self, opts: PickupOptions, say: Callable[[str], None] | None = None) -> None:
        self.opts = opts
        self.say = say or (lambda msg: None if opts.quiet else print(msg, file=sys.stderr))
        if not opts.twin and not opts.resume:
            missing = [k for k in ("camera", "port", "calib") if getattr(opts, k) is None]
            if missing:
                raise PipelineError(
                    "a pick-up on hardware needs "
                    + ", ".join(f"--{k}" for k in missing)
                    + " (or --twin for the simulated rig)"
                )
        if opts.replan and not opts.resume:
            raise PipelineError("--replan needs --resume (it re-plans an existing run)")
        opts.validate()  # before the folder exists: a bad setting is never stored
        if not opts.resume:
            if opts.template is not None:
                template = _read_toml(Path(opts.template))
                sd.to_scenario(template, str(opts.template))
            else:
                template = twin_template() if opts.twin else DEFAULT_SCENARIO
            opts.check_plan_size(template)
        self.run_folder = RunFolder.create(opts.out, opts.settings(), resume=opts.resume)
        if opts.resume:
            self._apply_resume_overrides()  # a bad stored value may be replaced here
            check_stored_settings(
                self.run_folder.settings, Path(opts.out), str(self.run_folder.manifest_path)
            )
        s = self.run_folder.settings
        self.twin = s["mode"] == "twin"
        if self.twin:
            self.rig = TwinRig(TwinConfig.from_dict(s["twin"]), self._template())
        self.motor = load_motor(s["motor"]) if s.get("motor") else load_motor()
        self.markers = MarkerConfig.load(s["markers"]) if s.get("markers") else None

    # ---------------------------------------------------------------------------- helpers
    def _apply_resume_overrides(self) -> None:
        """``--resume`` with an explicit ``--population``, ``--generations``, ``--seed`` or
        ``--rate``: store the new value and redo the step that uses it and every later one."""
        rf = self.run_folder
        first: str | None = None
        for key, step in RESUME_OVERRIDES.items():
            value = getattr(self.opts, key)
            if value is None or rf.settings.get(key) == value:
                continue
            self.say(f"  --resume: {key} {rf.settings.get(key)!r} -> {value!r}; redo from {step}")
            rf.settings[key] = value
            if first is None or STEPS.index(step) < STEPS.index(first):
                first = step
        if first is not None:
            for step in STEPS[STEPS.index(first) :]:
                rf.data["steps"].pop(step, None)
            rf.save()

    def _template(self) -> dict[str, Any]:
        t = self.run_folder.settings.get("template")
        if t:
            return sd.doc_of(sd.to_scenario(_read_toml(Path(t)), t))
        return twin_template() if self.run_folder.settings["mode"] == "twin" else DEFAULT_SCENARIO

    def needed(self, key: str) -> str:
        """The stored setting ``key`` that a hardware step needs (``--camera``, ``--port``,
        ``--calib``); a run folder without it is a :class:`PipelineError` naming it."""
        value = self.run_folder.settings.get(key)
        if not isinstance(value, str):
            raise PipelineError(
                f"{str(self.run_folder.manifest_path)!r} has no {key} setting: this hardware "
                f"step needs --{key} (start a new run with it)"
            )
        return value

    def p(self, name: str) -> Path:
        """Path of an artefact."""
        return self.run_folder.path(name)

    # ------------------------------------------------------------------------------ steps
    def step_calibration(self) -> tuple[list[str], dict[str, Any]]:
        """Copy (hardware) or render and compute (twin) the calibration."""
        if self.twin:
            folder = self.p("calib")
            images = self.rig.write_calibration_images(folder)
            cal = calibrate(images, BOARD, SQUARE_M, progress=False)
            arts = ["calib.json", *(f"calib/{p.name}" for p in images)]
        else:
            src = Path(self.needed("calib"))
            cal = Calibration.load(src)
            arts = ["calib.json"]
        with atomic_path(self.p("calib.json")) as tmp:
            cal.save(tmp)
        return arts, {"rms_px": float(cal.rms_px)}

    def step_snapshot(self) -> tuple[list[str], dict[str, Any]]:
        """One frame of the workspace at rest."""
        if self.twin:
            img = self.rig.snapshot()
        else:
            with open_camera(self.needed("camera")) as cam:
                img = cam.read()
            assert img is not None
        with atomic_path(self.p("snapshot.png")) as tmp:
            if not cv2.imwrite(str(tmp), img):
                raise PipelineError(f"cannot write {str(self.p('snapshot.png'))!r}")
        return ["snapshot.png"], {}

    def step_scene(self) -> tuple[list[str], dict[str, Any]]:
        """Obstacles, target and start angle from the snapshot → ``scenario.toml``."""
        template = self._template()
        calib = Calibration.load(self.p("calib.json"))
        length = template.get("chain", {}).get("length")
        scene = extract_scene(
            self.p("snapshot.png"),
            calib,
            markers=self.markers,
            chain_length_m=float(length) if isinstance(length, (int, float)) else None,
        )
        doc = scenario_dict(scene, template)
        a = scene.start_angle_rad
        doc["plan"] = dict(doc.get("plan", {}), angle_bounds=[a - ANGLE_PIN_RAD, a + ANGLE_PIN_RAD])
        header = (
            "Scenario of a pick-up run: obstacles, target and start angle seen in snapshot.png;\n"
            "plan.angle_bounds pinned to the start angle (the GA plans the torque only)."
        )
        sd.to_scenario(doc, "scenario.toml")  # validate before writing
        atomic_write_text(self.p("scenario.toml"), sd.dumps(doc, header))
        for w in scene.warnings:
            self.say(f"  warning: {w}")
        return ["scenario.toml"], {
            "obstacles": len(scene.obstacles),
            "start_angle_rad": scene.start_angle_rad,
            "target_xy_m": list(scene.target_xy_m),
        }

    def step_plan(self) -> tuple[list[str], dict[str, Any]]:
        """The GA's torque for the start angle seen."""
        name = "scenario.toml"
        if self.opts.replan or self.run_folder.step_info("plan").get("scenario") == "replan.toml":
            name = "replan.toml"
        s = self.run_folder.settings
        result = run_plan(
            str(self.p(name)),
            threads=self.opts.threads,
            progress=not self.opts.quiet,
            seed=s.get("seed"),
            population=s.get("population"),
            generations=s.get("generations"),
        )
        if not result.feasible or result.torque is None:
            raise PipelineError(f"the planner found no feasible torque ({result.stop_reason})")
        with atomic_path(self.p("plan.json")) as tmp:
            result.to_json(tmp)
        self.say(
            f"  torque {result.torque:.5f} N·m, planned closest approach "
            f"{(result.distance or math.nan) * 1e3:.2f} mm ({result.evaluations} simulations)"
        )
        return ["plan.json", name], {"scenario": name, "torque_nm": result.torque}

    def step_execute(self) -> tuple[list[str], dict[str, Any]]:
        """Validate, then run the plan on the drive while recording; write the executed
        scenario."""
        scen = self.run_folder.step_info("plan").get("scenario", "scenario.toml")
        planned = check_inputs(self.p("calib.json"), self.p(scen), self.p("plan.json"), self.motor)
        s0 = self.run_folder.settings
        check_loop_timing(
            s0["rate_hz"],
            TWIN_WATCHDOG_S if self.twin else HARDWARE_WATCHDOG_S,
            None if self.twin else s0["baud"],
        )
        s = self.run_folder.settings
        log = self.p("drive.csv")
        if self.twin:
            res = execute_twin(
                planned,
                self.rig,
                motor=self.motor,
                rate_hz=s["rate_hz"],
                log_path=log,
                video_path=self.p("video.avi"),
                truth_path=self.p("twin_truth.npz"),
            )
            arts = ["drive.csv", "video.avi", "twin_truth.npz"]
        else:
            res = execute_hardware(
                planned,
                camera=self.needed("camera"),
                port=self.needed("port"),
                baud=s["baud"],
                motor=self.motor,
                rate_hz=s["rate_hz"],
                log_path=log,
                video_path=self.p("video.avi"),
                fps=s.get("fps") or 0.0,
            )
            arts = ["drive.csv", "video.avi"]
        sm = res.summary
        self.say(
            f"  {sm.samples} drive cycles at {sm.achieved_rate_hz:.0f} Hz of {s['rate_hz']:g} Hz "
            f"({sm.overruns} late), torque on for {sm.on_time_s:.3f} s of {planned.duration_s:g} "
            f"s, {res.frames} frames, motor off "
            f"{'confirmed' if res.motor_off_confirmed else 'NOT confirmed'}"
        )
        for w in res.warnings:
            print(
                f"  warning: drive timing: {w} (recorded in drive.csv and run.json)",
                file=sys.stderr,
            )
        doc, _window, record_warnings = executed_doc(
            sd.read_doc(self.p(scen)), read_plan(self.p("plan.json")), log
        )
        header = (
            "The scenario as executed: the scene and model of "
            f"{scen}, the start angle of plan.json\nand the torque the drive really applied "
            "(from drive.csv). Fit models to this file\n(or run `trunkrs identify RUN_DIR`); "
            f"{scen} keeps the template's torque."
        )
        atomic_write_text(self.p(EXECUTED), sd.dumps(doc, header))
        for w in record_warnings:
            print(f"  warning: {w}", file=sys.stderr)
        return [*arts, EXECUTED], res.to_dict()

    def step_track(self) -> tuple[list[str], dict[str, Any]]:
        """The tip through the video → ``track.csv``."""
        s = self.run_folder.settings
        fps = s["twin"]["fps"] if self.twin else s.get("fps")
        tip = track_video(
            self.p("video.avi"),
            Calibration.load(self.p("calib.json")),
            markers=self.markers,
            fps=fps,
            max_speed_m_s=MAX_TIP_SPEED_M_S,
            progress=False if self.opts.quiet else None,
        )
        with atomic_path(self.p("track.csv")) as tmp:
            tip.to_csv(tmp)
        return ["track.csv"], {"frames": len(tip), "tracked": int(tip.valid.sum())}

    def step_report(self) -> tuple[list[str], dict[str, Any]]:
        """Compare and write the report."""
        rep = write_report(self.run_folder, STEPS)
        assert rep.comparison.closest_exp is not None
        self.say(f"  closest approach: {rep.comparison.closest_exp.distance_m * 1e3:.1f} mm")
        return ["report.md", "fig13.png"], {
            "closest_approach_m": rep.comparison.closest_exp.distance_m
        }

    # -------------------------------------------------------------------------------- run
    def run(self) -> None:
        """Run every step that is not complete yet (and all after the first such step)."""
        rf = self.run_folder
        if self.opts.replan:
            self._prepare_replan()
        redo = False
        for k, step in enumerate(STEPS, 1):
            if not redo and rf.is_complete(step):
                self.say(f"[{k}/{len(STEPS)}] {step}: complete, kept")
                continue
            redo = True
            self.say(f"[{k}/{len(STEPS)}] {step} ...")
            t0 = time.perf_counter()
            try:
                arts, info = getattr(self, f"step_{step}")()
            except BaseException as exc:
                record = getattr(exc, "drive_record", None) or {}
                rf.mark_failed(
                    step, f"{type(exc).__name__}: {exc}", time.perf_counter() - t0, **record
                )
                if record:
                    _say_drive_failure(record)
                raise
            dt = time.perf_counter() - t0
            rf.mark_done(step, arts, dt, **info)
            self.say(f"[{k}/{len(STEPS)}] {step}: done in {dt:.1f} s")

    def _prepare_replan(self) -> None:
        """Write ``replan.toml`` (the scene with the identified parameters) and forget the plan
        and every later step."""
        from trunkrs.pipeline.identify import apply_params, read_identified

        values = read_identified(self.p("identify.json"))
        doc = apply_params(sd.read_doc(self.p("scenario.toml")), values)
        header = "scenario.toml with the parameters identified in identify.json"
        atomic_write_text(self.p("replan.toml"), sd.dumps(doc, header))
        self.run_folder.data["steps"]["plan"] = {"done": False, "scenario": "replan.toml"}
        for step in STEPS[STEPS.index("plan") :]:
            if step != "plan":
                self.run_folder.invalidate(step)
        self.run_folder.save()


def _say_drive_failure(record: dict[str, Any]) -> None:
    """Tell the user what happened to the drive (always, also with --quiet: it is about the
    motor)."""
    stop = record.get("stop") or {}
    last = record.get("last_cycle_s")
    when = f" at t = {last:.3f} s" if isinstance(last, (int, float)) else ""
    what = {
        "dead": "the drive went dead (it stopped answering)",
        "fault": "the drive reported a fault",
        "signal": "a signal ended the run",
        "interrupted": "the run was interrupted",
    }.get(record.get("failure", ""), "the motor step failed")
    if stop.get("motor_off_confirmed"):
        motor = "motor off (confirmed by the drive)"
    elif stop:
        motor = (
            "motor off NOT confirmed: TC=0 and MO=0 were sent"
            + (" (raw)" if stop.get("raw_stop_written") else "")
            + " but not answered; switch the drive's power off"
        )
    else:
        motor = "the motor was never switched on"
    print(
        f"trunkrs pickup: {what}{when}, after {record.get('cycles_logged', 0)} logged cycles; "
        f"{motor}. Recorded in run.json (steps.execute).",
        file=sys.stderr,
    )


def _read_toml(path: Path) -> dict[str, Any]:
    from trunkrs.outputs import read_text_input

    text = read_text_input(path, "template", PipelineError)
    return sd.loads_toml(text, f"template {str(path)!r}")


def run_pickup(opts: PickupOptions, say: Callable[[str], None] | None = None) -> Pickup:
    """Run (or resume) a pick-up; returns the :class:`Pickup` (its ``run_folder`` holds the
    artefacts)."""
    p = Pickup(opts, say)
    p.run()
    return p


__all__ = ["ANGLE_PIN_RAD", "STEPS", "Pickup", "PickupOptions", "run_pickup"]
