"""Camera calibration, colour-marker tracking and scene extraction for trunkrs experiments.

Typical use::

    from trunkrs.vision import calibrate, Calibration, track_video, extract_scene

    cal = calibrate(["b1.png", "b2.png", "b3.png", "plane.png"], board=(9, 6), square_m=0.025)
    cal.save("calib.json")
    tip = track_video("run.avi", Calibration.load("calib.json"), fps=120.0)
    tip.to_csv("tip.csv")

See docs/vision.md for the calibration convention (world frame, board orientation).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from trunkrs._lazy import lazy_names

if TYPE_CHECKING:
    from trunkrs.vision.calibration import Calibration, calibrate, find_board_corners
    from trunkrs.vision.compare import (
        Comparison,
        align_start,
        closest_approach,
        compare_trajectories,
        detect_start,
        resample_arclength,
        rms_deviation_arclength,
        rms_deviation_time,
    )
    from trunkrs.vision.errors import (
        CalibrationError,
        MarkerError,
        SceneError,
        TrackingError,
        VisionError,
    )
    from trunkrs.vision.markers import (
        DEFAULT_MARKERS,
        Blob,
        MarkerConfig,
        MarkerSpec,
        detect_blobs,
        detect_one,
        marker_mask,
        propose_hsv_range,
    )
    from trunkrs.vision.plots import plot_comparison, plot_track
    from trunkrs.vision.scene import (
        DEFAULT_SCENARIO,
        Obstacle,
        Scene,
        extract_scene,
        scenario_toml,
        write_scenario,
    )
    from trunkrs.vision.video_track import TipTrajectory, track_video

# Each name's module, imported on first use: `import trunkrs.vision.errors` (as the command
# line's parser does) must not load OpenCV.
_MODULE_OF = {
    "DEFAULT_MARKERS": "markers",
    "DEFAULT_SCENARIO": "scene",
    "Blob": "markers",
    "Calibration": "calibration",
    "CalibrationError": "errors",
    "Comparison": "compare",
    "MarkerConfig": "markers",
    "MarkerError": "errors",
    "MarkerSpec": "markers",
    "Obstacle": "scene",
    "Scene": "scene",
    "SceneError": "errors",
    "TipTrajectory": "video_track",
    "TrackingError": "errors",
    "VisionError": "errors",
    "align_start": "compare",
    "calibrate": "calibration",
    "closest_approach": "compare",
    "compare_trajectories": "compare",
    "detect_blobs": "markers",
    "detect_one": "markers",
    "detect_start": "compare",
    "extract_scene": "scene",
    "find_board_corners": "calibration",
    "marker_mask": "markers",
    "plot_comparison": "plots",
    "plot_track": "plots",
    "propose_hsv_range": "markers",
    "resample_arclength": "compare",
    "rms_deviation_arclength": "compare",
    "rms_deviation_time": "compare",
    "scenario_toml": "scene",
    "track_video": "video_track",
    "write_scenario": "scene",
}


__getattr__, __dir__ = lazy_names(__name__, _MODULE_OF, globals())

__all__ = [
    "DEFAULT_MARKERS",
    "DEFAULT_SCENARIO",
    "Blob",
    "Calibration",
    "CalibrationError",
    "Comparison",
    "MarkerConfig",
    "MarkerError",
    "MarkerSpec",
    "Obstacle",
    "Scene",
    "SceneError",
    "TipTrajectory",
    "TrackingError",
    "VisionError",
    "align_start",
    "calibrate",
    "closest_approach",
    "compare_trajectories",
    "detect_blobs",
    "detect_one",
    "detect_start",
    "extract_scene",
    "find_board_corners",
    "marker_mask",
    "plot_comparison",
    "plot_track",
    "propose_hsv_range",
    "resample_arclength",
    "rms_deviation_arclength",
    "rms_deviation_time",
    "scenario_toml",
    "track_video",
    "write_scenario",
]
