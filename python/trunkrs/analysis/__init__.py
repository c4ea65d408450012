"""Analyses over many simulations (paper §4–5): the arc-length parametrisation of tip paths, the
noise study of Table 1 and Fig. 2, obstacle-position noise (Fig. 3), the interaction split
(Fig. 11), the workspace against a rigid arm (Fig. 12), validation against MuJoCo (§4.2) and
running any sweep on a Dask cluster. One module per job; the figures are in
:mod:`trunkrs.analysis.plots` (``robustness``, ``workspace`` and ``validation``)."""

from __future__ import annotations

from trunkrs.analysis._common import AnalysisError
from trunkrs.analysis.ensemble import Ensemble, first_onset, run_ensemble
from trunkrs.analysis.interaction import InteractionSplit, interaction_split
from trunkrs.analysis.noise import (
    DEFAULT_NOISE,
    NoiseStudy,
    Table1Row,
    noise_inputs,
    noise_study,
    sd_metrics,
)
from trunkrs.analysis.obstacle_noise import (
    ObstacleNoiseResult,
    obstacle_layouts,
    obstacle_noise_study,
)
from trunkrs.analysis.parametrise import (
    ALONG,
    QUANTITIES,
    Envelope,
    arc_length,
    envelope,
    normalised_arc_length,
    polar_angle,
    radial,
    resample_path,
    time_envelope,
)
from trunkrs.analysis.rigid_arm import (
    behind_obstacle,
    blocked_angle,
    in_shadow,
    rigid_area,
    shadow_interval,
)
from trunkrs.analysis.scaleout import connect, run_sweep
from trunkrs.analysis.workspace import WorkspaceResult, workspace

__all__ = [
    "ALONG",
    "DEFAULT_NOISE",
    "AnalysisError",
    "Ensemble",
    "Envelope",
    "InteractionSplit",
    "NoiseStudy",
    "ObstacleNoiseResult",
    "QUANTITIES",
    "Table1Row",
    "WorkspaceResult",
    "arc_length",
    "behind_obstacle",
    "blocked_angle",
    "connect",
    "envelope",
    "first_onset",
    "in_shadow",
    "interaction_split",
    "noise_inputs",
    "noise_study",
    "normalised_arc_length",
    "obstacle_layouts",
    "obstacle_noise_study",
    "polar_angle",
    "radial",
    "resample_path",
    "rigid_area",
    "run_ensemble",
    "run_sweep",
    "sd_metrics",
    "shadow_interval",
    "time_envelope",
    "workspace",
]
