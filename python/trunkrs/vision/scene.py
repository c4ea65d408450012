"""Scene extraction: from one snapshot of the workspace to a scenario for ``trunkrs plan``.

Red discs become obstacles, the yellow disc the target, the green disc the motor origin and the
blue disc the tip at rest; the chain's initial angle is the angle of the line from the origin to
the tip (radians, counter-clockwise from world +x).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from trunkrs.simulation import toml_text
from trunkrs.vision.calibration import Calibration, ImageLike, read_image
from trunkrs.vision.errors import SceneError
from trunkrs.vision.markers import MarkerConfig, as_config, blob_components, marker_mask

#: Scenario defaults (the schema `trunkrs plan` reads); obstacles, target and start angle are
#: replaced by the extracted values.
DEFAULT_SCENARIO: dict[str, dict[str, object]] = {
    "chain": {"links": 10, "length": 0.4, "mass": 0.03, "mass_model": "center", "damping": 5e-3},
    "start": {"angle": 0.0},
    "torque": {"kind": "constant", "value": 0.03},
    "contact": {"stiffness": 5e6, "damping": 5e4, "friction": 1.0},
    "sim": {"duration": 0.5, "output_dt": 0.001},
    "target": {"x": 0.0, "y": 0.0},
    "plan": {
        "population": 50,
        "generations": 500,
        "stall_generations": 50,
        "seed": 1,
        "min_abs_torque": 0.02,
        "torque_bounds": [-0.1, 0.1],
        "angle_bounds": [-3.1416, 3.1416],
    },
}
_ORDER = ("chain", "start", "torque", "contact", "obstacle", "sim", "target", "plan")


@dataclass(frozen=True)
class Obstacle:
    """A circular obstacle: centre ``(x_m, y_m)`` and radius ``radius_m``, metres."""

    x_m: float
    y_m: float
    radius_m: float


@dataclass
class Scene:
    """What a snapshot shows, in world metres (origin at the motor base).

    Attributes:
        obstacles: the obstacles found (possibly none).
        target_xy_m: the target position.
        tip_xy_m: the tip at rest.
        start_angle_rad: angle of the origin→tip line, CCW from +x, in (-π, π].
        origin_shift_m: where the origin marker appeared in the calibration's world frame; all
            positions were shifted by minus this (``(0, 0)`` if the marker was absent or
            ``recentre=False``).
        warnings: human-readable remarks (e.g. a large origin shift).
    """

    obstacles: list[Obstacle]
    target_xy_m: tuple[float, float]
    tip_xy_m: tuple[float, float]
    start_angle_rad: float
    origin_shift_m: tuple[float, float] = (0.0, 0.0)
    warnings: list[str] = field(default_factory=list)


def _world_blob(
    calib: Calibration, pixels: np.ndarray, weights: np.ndarray
) -> tuple[np.ndarray, float]:
    """World centroid (m) and world area (m²) of a blob from its pixel centres and coverages.

    Every pixel is mapped to the plane with its own Jacobian, so perspective and distortion do
    not bias the centre (the image centroid of a tilted disc is not the image of its centre).
    """
    d = 0.5
    pts = np.vstack([pixels, pixels + (d, 0), pixels - (d, 0), pixels + (0, d), pixels - (0, d)])
    w = calib.pixel_to_world(pts).reshape(5, -1, 2)
    du, dv = w[1] - w[2], w[3] - w[4]
    area = np.abs(du[:, 0] * dv[:, 1] - du[:, 1] * dv[:, 0]) * weights
    total = float(area.sum())
    centre = (w[0] * area[:, None]).sum(axis=0) / total
    return centre, total


def _find(image: np.ndarray, calib: Calibration, cfg: MarkerConfig, role: str):
    spec = cfg[role]
    return [
        (*_world_blob(calib, pix, wts), blob)
        for blob, pix, wts in blob_components(marker_mask(image, spec), spec, image_bgr=image)
    ]


def extract_scene(
    image: ImageLike,
    calib: Calibration,
    *,
    markers: MarkerConfig | None = None,
    obstacle_radius_m: float | None = None,
    target_xy_m: tuple[float, float] | None = None,
    start_angle_rad: float | None = None,
    recentre: bool = True,
    chain_length_m: float | None = None,
) -> Scene:
    """Extract obstacles, target, origin and initial angle from a snapshot.

    Args:
        image: the snapshot (array or path), same size as the calibration images.
        calib: the calibration.
        markers: marker configuration (defaults: red obstacles, yellow target, green origin,
            blue tip).
        obstacle_radius_m: known obstacle radius in metres; if ``None`` each radius is that of
            the disc with the segmented marker's world area.
        target_xy_m: target position (metres) to use instead of the target marker.
        start_angle_rad: initial angle to use instead of measuring the tip at rest.
        recentre: if the origin marker is visible, shift everything so that it is exactly
            ``(0, 0)`` (the scenario's origin is the motor base).
        chain_length_m: if given, warn when the origin–tip distance differs from it by > 10 %.

    Raises:
        SceneError: target or tip not found (and not given), or image size mismatch.
    """
    img = read_image(image)
    if (img.shape[1], img.shape[0]) != tuple(calib.image_size):
        raise SceneError(
            f"snapshot is {img.shape[1]}x{img.shape[0]} but the calibration is for "
            f"{calib.image_size[0]}x{calib.image_size[1]} images"
        )
    cfg = as_config(markers)
    warnings: list[str] = []
    shift = np.zeros(2)
    origins = _find(img, calib, cfg, "origin")
    if origins and recentre:
        shift = origins[0][0]
        if float(np.hypot(*shift)) > 0.005:
            warnings.append(
                f"origin marker is {1e3 * float(np.hypot(*shift)):.1f} mm from the calibrated "
                "origin (camera or base moved?); positions are relative to the marker"
            )
    elif not origins:
        warnings.append("origin marker not visible; using the calibrated origin")

    obstacles = []
    for centre, area, _ in _find(img, calib, cfg, "obstacle"):
        r = obstacle_radius_m if obstacle_radius_m is not None else math.sqrt(area / math.pi)
        c = centre - shift
        obstacles.append(Obstacle(float(c[0]), float(c[1]), float(r)))
    obstacles.sort(key=lambda o: (o.x_m, o.y_m))
    if not obstacles:
        warnings.append("no obstacle markers found")

    if target_xy_m is not None:
        target = (float(target_xy_m[0]), float(target_xy_m[1]))
    else:
        targets = _find(img, calib, cfg, "target")
        if not targets:
            raise SceneError(
                "target marker not found in the snapshot; check its HSV range or give the "
                "target position (target_xy_m / --target X,Y)"
            )
        if len(targets) > 1:
            warnings.append(f"{len(targets)} target markers found; using the largest")
        t = targets[0][0] - shift
        target = (float(t[0]), float(t[1]))

    tips = _find(img, calib, cfg, "tip")
    if tips:
        tp = tips[0][0] - shift
        tip = (float(tp[0]), float(tp[1]))
    else:
        tip = (math.nan, math.nan)
    if start_angle_rad is not None:
        angle = float(start_angle_rad)
    elif tips:
        angle = math.atan2(tip[1], tip[0])
        if chain_length_m is not None:
            dist = math.hypot(*tip)
            if abs(dist - chain_length_m) > 0.1 * chain_length_m:
                warnings.append(
                    f"origin–tip distance {dist:.3f} m differs from the chain length "
                    f"{chain_length_m:.3f} m by more than 10 % (chain not straight at rest?)"
                )
    else:
        raise SceneError(
            "tip marker not found in the snapshot, so the initial angle is unknown; check its "
            "HSV range or give the angle (start_angle_rad / --start-angle)"
        )
    return Scene(obstacles, target, tip, angle, (float(shift[0]), float(shift[1])), warnings)


def scenario_dict(scene: Scene, defaults: Mapping[str, object] | None = None) -> dict:
    """The scenario mapping: ``defaults`` (or :data:`DEFAULT_SCENARIO`) with the scene filled in."""
    base = copy.deepcopy(dict(defaults) if defaults is not None else DEFAULT_SCENARIO)
    doc: dict[str, object] = {}
    for key in _ORDER:
        if key in base:
            doc[key] = base.pop(key)
    doc.update(base)  # any further sections of a user template, after the known ones
    start = dict(doc.get("start") or {})  # type: ignore[arg-type]
    start["angle"] = float(scene.start_angle_rad)
    doc["start"] = start
    target = dict(doc.get("target") or {})  # type: ignore[arg-type]
    target["x"], target["y"] = float(scene.target_xy_m[0]), float(scene.target_xy_m[1])
    doc["target"] = target
    obstacles = [
        {"x": round(o.x_m, 6), "y": round(o.y_m, 6), "radius": round(o.radius_m, 6)}
        for o in scene.obstacles
    ]
    ordered: dict[str, object] = {}
    for key in _ORDER:
        if key == "obstacle":
            if obstacles:
                ordered["obstacle"] = obstacles
        elif key in doc:
            ordered[key] = doc.pop(key)
    doc.pop("obstacle", None)
    ordered.update(doc)
    for sec in ("start", "target"):
        ordered[sec] = {
            k: (round(v, 6) if isinstance(v, float) else v) for k, v in ordered[sec].items()
        }  # type: ignore[union-attr]
    return ordered


def scenario_toml(scene: Scene, defaults: Mapping[str, object] | None = None) -> str:
    """The scenario as TOML text, with a comment header describing where the values came from."""
    notes = [
        "Scenario extracted from a camera snapshot by `trunkrs scene`.",
        "World frame: origin at the motor base, metres, angles CCW from +x (radians).",
        f"Tip at rest: ({scene.tip_xy_m[0]:.4f}, {scene.tip_xy_m[1]:.4f}) m.",
    ]
    if scene.origin_shift_m != (0.0, 0.0):
        notes.append(
            "Recentred on the origin marker (shift "
            f"{scene.origin_shift_m[0]:+.4f}, {scene.origin_shift_m[1]:+.4f} m)."
        )
    notes += [f"Warning: {w}" for w in scene.warnings]
    return toml_text(scenario_dict(scene, defaults), "\n".join(notes))


def write_scenario(
    path: str | Path, scene: Scene, defaults: Mapping[str, object] | None = None
) -> None:
    """Write the scenario TOML for ``scene`` to ``path`` (atomically), after checking it with
    the core's scenario validation: an extracted scene that is not a valid scenario (a NaN
    target, a negative radius, an obstacle over the start pose) raises :class:`SceneError`
    naming the key, and nothing is written."""
    from trunkrs import _core
    from trunkrs.errors import ScenarioError
    from trunkrs.outputs import write_text

    text = scenario_toml(scene, defaults)
    try:
        _core.Scenario.from_toml(text, str(path))
    except ScenarioError as exc:
        raise SceneError(f"the extracted scene is not a valid scenario: {exc}") from None
    write_text(path, text)
