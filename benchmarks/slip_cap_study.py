"""The slip cap (``[contact] slip_cap = f``) on the scenes of docs/integrator.md "Bouncing at
mu = 10": the two Fig. 12 motions at rtol 1e-6 ... 1e-10, the Fig. 1 scene and examples/fig2.toml,
in the penalty and the rigid contact model, and random layouts of examples/movable_b.toml.

For each f (0 = off) it prints, per motion and tolerance, the final tip, the onsets, the contact
time stuck and slipping, and the step count, or the error that stopped the run; for movable_b the
runs that failed, and how many final tips move between rtol 1e-6 and 1e-8. atol = rtol / 10.

    python benchmarks/slip_cap_study.py [--caps 0,0.99,0.9,0.5] [--layouts 1101] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import trunkrs

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: The two Fig. 12 motions (base torque N·m, straight start angle rad): tests/test_contact_law.py.
MOTIONS = {
    "motion 1": (-0.0931373927988821, -2.989908467336926),
    "motion 2": (0.09102995324342632, -0.19020963873267904),
}
TOLERANCES = (1e-6, 1e-7, 1e-8, 1e-9, 1e-10)


def run(sc: trunkrs.Scenario) -> dict[str, Any]:
    """One simulation's summary: final tip (m), onsets, stuck and slip time (s), steps, the tip's
    largest polar angle (deg); or the error that stopped it."""
    try:
        traj = trunkrs.simulate(sc)
    except trunkrs.TrunkrsError as e:
        return {"error": f"{type(e).__name__}: {str(e)[:100]}"}
    st = traj.stats
    return {
        "tip": [round(float(v), 9) for v in traj.tip[-1]],
        "onsets": sum(e.kind == "onset" for e in traj.events),
        "stuck_s": round(st["time_stuck_s"], 6),
        "slip_s": round(st["time_slip_s"], 6),
        "steps": st["steps"],
        "max_polar_deg": round(
            float(np.degrees(np.arctan2(traj.tip[:, 1], traj.tip[:, 0])).max()), 3
        ),
    }


def scenes(cap: float) -> None:
    """The Fig. 12 motions, Fig. 1 and fig2 with slip cap `cap`, both contact models."""
    kw = {"contact_slip_cap": cap} if cap > 0 else {}
    fig1 = trunkrs.load_scenario(EXAMPLES / "fig1.toml")
    for model in ("penalty", "rigid"):
        base = fig1.replace(contact_model=model, **kw)
        print(f"f = {cap}, {model}, fig1:", json.dumps(run(base)))
        fig2 = trunkrs.load_scenario(EXAMPLES / "fig2.toml").replace(contact_model=model, **kw)
        print(f"f = {cap}, {model}, fig2:", json.dumps(run(fig2)))
        for name, (torque, angle) in MOTIONS.items():
            for rtol in TOLERANCES:
                sc = base.replace(torque=torque, angle=angle, rtol=rtol, atol=rtol / 10)
                print(f"f = {cap}, {model}, {name}, rtol {rtol:g}:", json.dumps(run(sc)))


def movable_b(cap: float, layouts: int, seed: int) -> None:
    """Random layouts of movable_b (both obstacles uniform in plan.position_bounds and
    plan.radius_bounds) at rtol 1e-6 and 1e-8 with slip cap `cap`."""
    sc = trunkrs.load_scenario(EXAMPLES / "movable_b.toml")
    pb, rb = np.array(sc.plan["position_bounds"]), sc.plan["radius_bounds"]
    rng = np.random.default_rng(seed)
    kw = {"contact_slip_cap": cap} if cap > 0 else {}
    tips: dict[float, list[Any]] = {1e-6: [], 1e-8: []}
    skipped = 0
    for _ in range(layouts):
        obs = np.array([[rng.uniform(*pb[0]), rng.uniform(*pb[1]), rng.uniform(*rb)] for _ in "ab"])
        try:
            layout = sc.replace(obstacles=obs, **kw)
        except trunkrs.ScenarioError:
            skipped += 1
            continue
        for rtol, out in tips.items():
            r = run(layout.replace(rtol=rtol, atol=rtol / 10))
            out.append(r.get("tip"))
            if "error" in r:
                print(
                    f"f = {cap}, movable_b rtol {rtol:g}, obstacles {obs.round(4).tolist()}:",
                    r["error"],
                )
    moved = [math.dist(a, b) for a, b in zip(tips[1e-6], tips[1e-8], strict=True) if a and b]
    print(
        f"f = {cap}, movable_b: {len(tips[1e-6])} layouts ran ({skipped} refused),"
        f" {sum(t is None for t in tips[1e-6])} failed at rtol 1e-6,"
        f" {sum(t is None for t in tips[1e-8])} at 1e-8; final tip moves > 0.1 mm in"
        f" {sum(d > 1e-4 for d in moved)}, > 1 mm in {sum(d > 1e-3 for d in moved)} of {len(moved)}"
    )


def main() -> None:
    """Parse the arguments and print the study."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--caps", default="0,0.99,0.9,0.5", help="slip caps f, comma-separated")
    ap.add_argument("--layouts", type=int, default=1101, help="movable_b layouts (0: none)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the movable_b layouts")
    args = ap.parse_args()
    for cap in (float(c) for c in args.caps.split(",")):
        scenes(cap)
        if args.layouts:
            movable_b(cap, args.layouts, args.seed)


if __name__ == "__main__":
    main()
