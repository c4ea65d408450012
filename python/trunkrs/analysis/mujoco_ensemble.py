"""The paper's §4.2 ensemble check against an independent simulator: the Fig. 2 scene under
initial-condition noise, five runs with the obstacle and five without, in trunkrs and in MuJoCo
(the paper used MSC Adams; its Fig. 6 shows that "the uncertainty in the end-effector position is
reduced due to the interaction with the obstacle").

Each run's base torque and start angle are the nominal values times (1 + a/100·U(−1, 1)), drawn as
in the noise study (:func:`trunkrs.analysis.noise.noise_inputs`); the runs without the obstacle
use the same inputs. The spread of an ensemble at time t is the RMS distance of the tips from
their mean, sqrt(mean_i |p_i(t) − p̄(t)|²) (m); its reading at the median first-contact time of
the obstacle runs (trunkrs) is compared with its lowest value after it and with its value at the
end, in both simulators and for both groups.
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from trunkrs._args import MAX_INT
from trunkrs.analysis._common import AnalysisError, check_positive, nominal_inputs
from trunkrs.analysis.ensemble import first_onset
from trunkrs.analysis.mujoco_validate import (
    PLASTIC_STICKING,
    MujocoContact,
    friction_of,
    run_mujoco,
)
from trunkrs.analysis.noise import noise_inputs
from trunkrs.limits import DEFAULT_MAX_RUNS, check_count
from trunkrs.simulation import Scenario, ScenarioLike, as_scenario, simulate


def with_friction(scenario: ScenarioLike, friction: float) -> Scenario:
    """The scenario with ``contact.friction`` = ``friction`` (μ ≥ 0, ``inf`` allowed), validated
    like the file."""
    sc = as_scenario(scenario)
    mu = float(friction)
    if math.isnan(mu) or mu < 0.0:
        raise AnalysisError(f"invalid value for `friction`: {friction!r} (need a number >= 0)")
    text, count = re.subn(
        r"(?m)^(\[contact\][^\[]*?^friction = ).*$",
        lambda m_: m_.group(1) + ("inf" if math.isinf(mu) else repr(mu)),
        sc.to_toml(),
    )
    if count != 1:
        raise AnalysisError("internal: the scenario's TOML has no [contact] friction line")
    return Scenario.from_toml(text)


def spread(tips: np.ndarray) -> np.ndarray:
    """RMS distance of the tips from their mean at each sample, ``(T,)`` m, from ``(R, T, 2)``."""
    tips = np.asarray(tips, dtype=float)
    dev = tips - tips.mean(axis=0, keepdims=True)
    return np.sqrt(np.mean(np.sum(dev**2, axis=2), axis=0))


@dataclass(frozen=True)
class SpreadSummary:
    """One group's spread (m) at the contact time, its lowest after it, and at the end."""

    at_contact_m: float
    min_after_m: float
    final_m: float

    @property
    def final_over_contact(self) -> float:
        """Spread at the end / spread at contact (< 1: the uncertainty fell)."""
        return self.final_m / self.at_contact_m if self.at_contact_m > 0 else math.inf


def summarise(t: np.ndarray, s: np.ndarray, t_contact: float) -> SpreadSummary:
    """The :class:`SpreadSummary` of spread ``s`` (m) over times ``t`` (s)."""
    k = int(np.searchsorted(t, t_contact))
    k = min(k, len(t) - 1)
    return SpreadSummary(float(s[k]), float(s[k:].min()), float(s[-1]))


@dataclass(frozen=True)
class EnsembleValidationResult:
    """The §4.2 ensemble in both simulators (lengths m, times s)."""

    runs: int
    noise_pct: float
    seed: int
    friction: float
    torques: list[float]
    angles: list[float]
    contact_time_s: float
    """Median first-contact time of the obstacle runs in trunkrs."""
    touched: int
    """Obstacle runs that touched the obstacle in trunkrs."""
    spread: dict[str, dict[str, float]]
    """``{"trunkrs obstacle" | "trunkrs free" | "mujoco obstacle" | "mujoco free": summary}``."""
    max_tip_deviation_m: dict[str, float]
    """Largest trunkrs-MuJoCo tip distance over every run of each group."""
    max_tip_deviation_before_contact_m: float
    """The same for the obstacle runs, each up to its own first contact."""
    mujoco_timestep_s: float
    mujoco_step_change_m: float
    """Largest tip change of the obstacle runs when MuJoCo's step is halved."""
    mujoco_contact: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """The result as a JSON-able dict."""
        return asdict(self)


@dataclass(frozen=True)
class EnsembleValidation:
    """The result and every tip path: ``(R, T, 2)`` m per simulator and group."""

    result: EnsembleValidationResult
    t: np.ndarray
    obstacles: np.ndarray
    tips: dict[str, np.ndarray] = field(default_factory=dict)
    spreads: dict[str, np.ndarray] = field(default_factory=dict)


def validate_ensemble(
    scenario: ScenarioLike,
    *,
    runs: int = 5,
    noise_pct: float = 50.0,
    seed: int = 0,
    friction: float | None = None,
    timestep: float = 1e-5,
    contact: MujocoContact = PLASTIC_STICKING,
    reference_rtol: float = 1e-8,
    reference_atol: float = 1e-10,
    check_step: bool = True,
    max_runs: int = DEFAULT_MAX_RUNS,
) -> EnsembleValidation:
    """Run the §4.2 ensemble: ``runs`` noisy inputs (±``noise_pct`` % on torque and start angle,
    seeded) with the scenario's obstacles and the same inputs without them, in trunkrs (at tight
    tolerances) and in MuJoCo (step ``timestep`` s, contact ``contact``). ``friction`` overrides
    the scenario's μ in both. With ``check_step`` the obstacle runs are repeated in MuJoCo at half
    the step and the largest change is reported. ``runs`` is capped by ``max_runs`` (default
    100 000; raise it explicitly; :mod:`trunkrs.limits`), checked before anything is drawn."""
    max_runs = check_count("max_runs", max_runs, 1, MAX_INT, AnalysisError)
    runs = check_count("runs", runs, 2, max_runs, AnalysisError, "max_runs= (--max-runs)")
    seed = check_count("seed", seed, 0, MAX_INT, AnalysisError)
    sc, torque, angle = nominal_inputs(scenario)
    if friction is not None:
        sc = with_friction(sc, friction)
    check_positive("noise_pct", noise_pct, allow_zero=True)
    check_positive("timestep", timestep)
    obstacles = np.asarray(sc.obstacles, dtype=float).reshape(-1, 3)
    if obstacles.shape[0] == 0:
        raise AnalysisError("invalid scenario: the §4.2 ensemble needs at least one obstacle")
    torques, angles = noise_inputs(torque, angle, float(noise_pct), int(runs), int(seed))
    groups = {"obstacle": sc, "free": sc.replace(obstacles=np.zeros((0, 3)))}
    tips: dict[str, np.ndarray] = {}
    onsets: list[float] = []
    step_change = 0.0
    t = np.zeros(0)
    for name, base in groups.items():
        ours, theirs = [], []
        for tau, theta in zip(torques, angles, strict=True):
            run_sc = base.replace(torque=float(tau), angle=float(theta))
            traj = simulate(run_sc.replace(rtol=reference_rtol, atol=reference_atol))
            t_mj, tip_mj, _ = run_mujoco(run_sc, timestep, contact)
            if name == "obstacle":
                onset = first_onset(traj)
                onsets.append(math.nan if onset is None else onset)
                if check_step:
                    _, fine, _ = run_mujoco(run_sc, timestep / 2.0, contact)
                    step_change = max(step_change, float(np.hypot(*(fine - tip_mj).T).max()))
            n = min(len(traj), len(t_mj))
            t = traj.t[:n]
            ours.append(traj.tip[:n])
            theirs.append(tip_mj[:n])
        tips[f"trunkrs {name}"] = np.stack(ours)
        tips[f"mujoco {name}"] = np.stack(theirs)
    n = min(v.shape[1] for v in tips.values())
    t = t[:n]
    tips = {k: v[:, :n] for k, v in tips.items()}
    on = np.asarray(onsets)
    touched = int(np.isfinite(on).sum())
    t_contact = float(np.nanmedian(on)) if touched else float(t[-1])
    spreads = {k: spread(v) for k, v in tips.items()}
    summaries = {k: asdict(summarise(t, s, t_contact)) for k, s in spreads.items()}
    for k, s in spreads.items():
        summaries[k]["final_over_contact"] = summarise(t, s, t_contact).final_over_contact
    dev = {
        g: float(np.hypot(*(tips[f"trunkrs {g}"] - tips[f"mujoco {g}"]).T).max())
        for g in ("obstacle", "free")
    }
    before = 0.0
    for i, onset in enumerate(on):
        d = np.hypot(*(tips["trunkrs obstacle"][i] - tips["mujoco obstacle"][i]).T)
        mask = t <= onset if np.isfinite(onset) else np.ones_like(t, dtype=bool)
        before = max(before, float(d[mask].max()))
    result = EnsembleValidationResult(
        runs=int(runs),
        noise_pct=float(noise_pct),
        seed=int(seed),
        friction=friction_of(sc),
        torques=[float(x) for x in torques],
        angles=[float(x) for x in angles],
        contact_time_s=t_contact,
        touched=touched,
        spread=summaries,
        max_tip_deviation_m=dev,
        max_tip_deviation_before_contact_m=before,
        mujoco_timestep_s=float(timestep),
        mujoco_step_change_m=step_change if check_step else math.nan,
        mujoco_contact=contact.to_dict(),
    )
    return EnsembleValidation(result, t, obstacles, tips, spreads)
