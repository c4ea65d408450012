"""The digital-twin rig: a simulated laboratory for ``trunkrs pickup --twin``.

- **Drive**: the byte-level drive emulator on a pseudo-terminal, so the real driver and session
  (with all their safety rules) run unchanged; its motor model's output torque drives a
  :class:`~trunkrs.pipeline.sim_plant.SimulatorPlant` — the trunkrs simulator with the twin's
  *own* physical parameters.
- **Camera**: :mod:`trunkrs.vision.render` draws the checkerboard views for the calibration,
  the snapshot and, after the run, one frame per 1/120 s of the simulated chain (links, markers,
  obstacles) through a camera with intrinsics, lens distortion, an oblique pose, a lighting
  gradient, blur and noise, into a real MJPG video that the tracker reads.

The twin's parameters (:class:`TwinConfig`) can differ from the planner's model (the template's
``[chain]`` and ``[contact]``): by default the twin's joints are 5 % more damped than the
planner assumes, so the comparison of planned and tracked motion measures a real model error."""

from __future__ import annotations

import copy
import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from trunkrs.hardware.clock import VirtualClock
from trunkrs.hardware.emulator import DriveEmulator, EmulatorConfig
from trunkrs.hardware.emulator_model import DriveModelConfig
from trunkrs.hardware.motor import MotorModel
from trunkrs.limits import MAX_FPS, check_cap
from trunkrs.outputs import atomic_path
from trunkrs.pipeline import scenario_doc as sd
from trunkrs.pipeline.errors import PipelineError
from trunkrs.pipeline.sim_plant import SimulatorPlant, joints_xy
from trunkrs.vision import render
from trunkrs.vision.camera import VideoFileWriter

BOARD = render.BOARD
SQUARE_M = render.SQUARE


def twin_template() -> dict[str, Any]:
    """The planner's model of the twin (``twin_template.toml``) as a scenario document."""
    text = resources.files("trunkrs.pipeline").joinpath("twin_template.toml").read_text()
    return sd.loads_toml(text, "twin_template.toml")


@dataclass(frozen=True)
class TwinConfig:
    """The twin's physical truth and camera settings (SI units).

    The chain geometry and mass come from the planner's template; ``damping_nm_s_per_rad`` and
    ``friction`` are the twin's own. ``obstacle_error_m`` shifts every physical obstacle from its
    marker (the planner sees the marker). ``fault``/``fault_after`` inject a drive fault after
    that many torque commands with the motor on (see ``docs/hardware.md``)."""

    damping_nm_s_per_rad: float = 5.25e-3
    friction: float = 1.0
    start_angle_rad: float = -1.36
    obstacles: tuple[tuple[float, float, float], ...] = ((-0.20, -0.25, 0.03), (-0.25, 0.20, 0.03))
    obstacle_error_m: tuple[float, float] = (0.0, 0.0)
    target_xy_m: tuple[float, float] = (0.255, -0.127)
    fps: float = 120.0
    pre_roll_s: float = 0.1
    post_roll_s: float = 0.25
    noise: float = 2.5
    """Sensor noise, grey levels (standard deviation)."""
    blur: float = 0.7
    """Optical blur, Gaussian sigma in pixels."""
    seed: int = 1
    """Seed of the rendering noise (and of the emulator's fault randomness)."""
    fault: str | None = None
    fault_after: int = 0
    stall_s: float = 0.2
    """How late the one reply after a ``stall`` fault comes, s."""
    clock: str = "virtual"
    """``"virtual"``: the drive emulator and the control loop share a deterministic clock (each
    command takes ``command_s``), so the run does not depend on the machine's load and two runs
    give the same record; ``"wall"``: real time, with the real late cycles of a loaded host."""
    command_s: float = 5e-4
    """With the virtual clock: the time one command takes on the line and in the drive, s (about
    what a pseudo-terminal transaction takes)."""
    chain: dict[str, Any] = field(default_factory=dict)
    """Overrides of the template's ``[chain]`` for the twin (e.g. ``{"mass": 0.033}``)."""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready settings (for the run manifest)."""
        d = asdict(self)
        d["obstacles"] = [list(o) for o in self.obstacles]
        return d

    def __post_init__(self) -> None:
        from trunkrs.hardware.emulator import ALL_FAULTS

        if self.fault is not None and self.fault not in ALL_FAULTS:
            raise PipelineError(
                f"invalid twin fault {self.fault!r}: choose from {', '.join(ALL_FAULTS)}"
            )
        if self.clock not in ("virtual", "wall"):
            raise PipelineError(f"invalid twin clock {self.clock!r}: choose virtual or wall")
        checks = {
            "damping_nm_s_per_rad": self.damping_nm_s_per_rad >= 0,
            "friction": self.friction >= 0,
            "fps": self.fps > 0,
            "stall_s": self.stall_s >= 0,
            "command_s": self.command_s > 0,
            "noise": self.noise >= 0,
            "blur": self.blur >= 0,
        }
        for name, ok in checks.items():
            value = getattr(self, name)
            if not (ok and math.isfinite(value)):
                raise PipelineError(f"invalid twin setting {name} = {value!r}")
        check_cap("fps", self.fps, MAX_FPS, PipelineError)  # one rendered frame per 1/fps
        if isinstance(self.fault_after, bool) or not (
            isinstance(self.fault_after, int) and 0 <= self.fault_after <= 10**9
        ):
            raise PipelineError(
                f"invalid twin setting fault_after = {self.fault_after!r} (0 to 1e9)"
            )

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TwinConfig:
        """Inverse of :meth:`to_dict`; unknown keys are an error naming them."""
        known = set(cls.__dataclass_fields__)
        extra = set(d) - known
        if extra:
            raise PipelineError(f"unknown twin setting(s): {sorted(extra)}")
        d = dict(d)
        if "obstacles" in d:
            d["obstacles"] = tuple(tuple(float(v) for v in o) for o in d["obstacles"])
        for k in ("obstacle_error_m", "target_xy_m"):
            if k in d:
                d[k] = tuple(d[k])
        return cls(**d)


class TwinRig:
    """The simulated laboratory (see the module docstring)."""

    def __init__(self, config: TwinConfig | None = None, template: dict | None = None) -> None:
        self.config = config or TwinConfig()
        self.template = copy.deepcopy(template) if template is not None else twin_template()
        self.scene = render.Scene(
            obstacles=tuple(self.config.obstacles),
            target=tuple(self.config.target_xy_m),
            board_in_plane=False,
        )
        self._cam: render.Camera | None = None
        self._maps: render.PlaneMaps | None = None
        self._background: np.ndarray | None = None
        self.rng = np.random.default_rng(self.config.seed)

    # ------------------------------------------------------------------------------ physics
    def physical_doc(self) -> dict[str, Any]:
        """Scenario document of the twin's true chain and obstacles, at rest at the start."""
        c = self.config
        chain = dict(self.template["chain"])
        chain["damping"] = c.damping_nm_s_per_rad
        chain.update(c.chain)
        dx, dy = c.obstacle_error_m
        return {
            "chain": chain,
            "start": {"angle": c.start_angle_rad},
            "torque": {"kind": "constant", "value": 0.0},
            "contact": dict(self.template.get("contact", {}), friction=c.friction),
            "obstacle": [{"x": x + dx, "y": y + dy, "radius": r} for x, y, r in c.obstacles],
            "sim": {"duration": 1.0, "output_dt": 0.001},
        }

    def make_clock(self) -> VirtualClock | None:
        """A fresh virtual clock for one run (``None`` with ``clock = "wall"``)."""
        return VirtualClock() if self.config.clock == "virtual" else None

    @contextmanager
    def drive(
        self, motor: MotorModel, clock: VirtualClock | None = None
    ) -> Iterator[tuple[str, DriveEmulator, SimulatorPlant]]:
        """Start the emulated drive with the simulated chain behind it; yields ``(port,
        emulator, plant)``. On exit the emulator stops and the plant integrates to the end.
        With a virtual ``clock`` the plant integrates in the emulator's thread, in the order of
        the commands (deterministic); in real time it integrates in a worker thread so that a
        slow contact phase never delays a reply."""
        c = self.config
        plant = SimulatorPlant(self.physical_doc(), background=clock is None)
        config = EmulatorConfig(
            model=DriveModelConfig(motor=motor),
            seed=c.seed,
            stall_s=c.stall_s,
            clock=clock,
            latency_s=c.command_s if clock is not None else EmulatorConfig.latency_s,
        )
        emulator = DriveEmulator(config, plant=plant)
        if self.config.fault:
            emulator.schedule_fault(self.config.fault, self.config.fault_after)
        port = emulator.start()
        try:
            yield port, emulator, plant
        finally:
            emulator.stop()
            plant.close()

    # ------------------------------------------------------------------------------- camera
    def _camera(self) -> tuple[render.Camera, render.PlaneMaps]:
        if self._cam is None:
            self._cam = render.Camera()
            self._maps = self._cam.world_maps()
        assert self._maps is not None
        return self._cam, self._maps

    def _bg(self) -> np.ndarray:
        if self._background is None:
            cam, maps = self._camera()
            self._background = render.static_background(cam, maps, self.scene)
        return self._background

    def write_calibration_images(self, folder: Path) -> list[Path]:
        """Render the hand-held board views and the board lying in the plane (last) as PNGs."""
        cam, maps = self._camera()
        folder.mkdir(parents=True, exist_ok=True)
        paths = []
        images = [
            (f"board_{k}.png", render.tilted_board_image(cam, pose, self.rng))
            for k, pose in enumerate(render.TILTED_POSES)
        ]
        images.append(("board_plane.png", render.plane_image(cam, maps, self.rng)))
        for name, img in images:
            p = folder / name
            with atomic_path(p) as tmp:  # the package's output rules: never through a link
                if not cv2.imwrite(str(tmp), img):
                    raise PipelineError(f"cannot write {str(p)!r}")
            paths.append(p)
        return paths

    def frame(self, theta: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        """One camera frame of the chain with absolute link angles ``theta`` (rad)."""
        cam, maps = self._camera()
        return render.render_chain(
            cam,
            maps,
            self.scene,
            joints_xy(theta, lengths),
            self.rng,
            background=self._bg(),
            noise=self.config.noise,
            blur=self.config.blur,
        )

    def snapshot(self) -> np.ndarray:
        """The workspace with the chain at rest at its start angle."""
        plant = SimulatorPlant(self.physical_doc())
        _, theta = plant.history()
        return self.frame(theta[0], plant.link_lengths())

    def write_video(
        self, plant: SimulatorPlant, t_on_s: float, t_off_s: float, path: Path
    ) -> dict[str, np.ndarray]:
        """Render the plant's motion from ``pre_roll_s`` before the torque came on (plant time
        ``t_on_s``) to ``post_roll_s`` after it went off, at ``fps``; returns the truth per frame
        (``time_s`` in plant time, ``tip_xy_m``)."""
        c = self.config
        plant.coast(c.post_roll_s)
        t, theta = plant.history()
        t0 = max(0.0, t_on_s - c.pre_roll_s)
        t1 = min(float(t[-1]), t_off_s + c.post_roll_s)
        times = t0 + np.arange(int(np.floor((t1 - t0) * c.fps)) + 1) / c.fps
        lengths = plant.link_lengths()
        th = np.column_stack([np.interp(times, t, theta[:, k]) for k in range(theta.shape[1])])
        writer = VideoFileWriter(path, c.fps, (render.W, render.H))
        try:
            for row in th:
                writer.write(self.frame(row, lengths))
        finally:
            writer.close()
        tips = joints_xy(th, lengths)[:, -1, :]
        return {"time_s": times, "tip_xy_m": tips, "theta_rad": th}


__all__ = ["BOARD", "SQUARE_M", "TwinConfig", "TwinRig", "twin_template"]
