"""MuJoCo on the free chain, timed fairly: the model is the one ``trunkrs.analysis.mujoco_validate``
builds (hinge joints, point-like masses, joint damping on the relative rates, a motor on the base
joint, planar, no gravity), with the integrator chosen here, and the time loop is
``mj_step(model, data, nstep)`` between output samples so Python is called once per sample, not
once per MuJoCo step."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import trunkrs
from trunkrs.analysis.mujoco_validate import build_mjcf


@dataclass(frozen=True)
class MujocoRun:
    """Tip path (T, 2) m on the scenario's output grid, and the wall and process CPU time of the
    stepping loop, s."""

    tip: np.ndarray
    wall_s: float
    cpu_s: float


def run_free_chain(
    scenario: trunkrs.Scenario, timestep: float, integrator: str, angle: float, torque: float
) -> MujocoRun:
    """Integrate the straight chain at rest at ``angle`` rad under constant base ``torque`` N·m
    with MuJoCo's ``integrator`` at ``timestep`` s (must divide the output interval)."""
    import mujoco

    xml = build_mjcf(scenario, timestep).replace(
        'integrator="implicit"', f'integrator="{integrator}"'
    )
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    n = scenario.n_links
    data.qpos[:] = np.diff(np.full(n, angle), prepend=0.0)
    data.qvel[:] = 0.0
    data.ctrl[0] = torque
    doc_dt, duration = _grid(scenario)
    per = doc_dt / timestep
    if abs(per - round(per)) > 1e-6:
        raise ValueError(f"timestep {timestep} does not divide the output interval {doc_dt}")
    per = int(round(per))
    samples = int(math.floor(duration / doc_dt + 1e-9)) + 1
    site = model.site("tip").id
    tip = np.empty((samples, 2))
    c0 = time.process_time()
    t0 = time.perf_counter()
    mujoco.mj_forward(model, data)
    tip[0] = data.site_xpos[site][:2]
    for s in range(1, samples):
        mujoco.mj_step(model, data, nstep=per)
        tip[s] = data.site_xpos[site][:2]
    return MujocoRun(tip, time.perf_counter() - t0, time.process_time() - c0)


def _grid(scenario: trunkrs.Scenario) -> tuple[float, float]:
    import json

    sim = json.loads(scenario.to_json())["sim"]
    return float(sim["output_dt"]), float(sim["duration"])
