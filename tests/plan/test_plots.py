"""The plan convergence plot names its curves: the GA's screening costs and the verified ones
(issue 21, item 5), and the plot file is written."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from trunkrs.planner.api import plan  # noqa: E402
from trunkrs.planner.plots import draw_convergence, plot_plan  # noqa: E402

from plan.scenes import small_plan_toml  # noqa: E402


def test_the_convergence_plot_says_screening_and_verified(tmp_path):
    path = tmp_path / "s.toml"
    # Default screening (rigid, rtol 1e-4), verified with the penalty law at rtol 1e-6; a goal
    # just above generation 2's best, so the good-enough stop verifies (and ends) the run.
    path.write_text(small_plan_toml(pop=10, gens=6, extra="screen = true\ngoal = 0.0\n"))
    first = plan(path, threads=1)
    goal = float(first.best_history[2]) * 1.01
    r = plan(path, threads=1, goal=goal)
    assert r.screen_contact_model == "rigid" and np.isfinite(r.verified_history).any()
    fig, ax = plt.subplots()
    try:
        draw_convergence(ax, r, path)
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        ylabel = ax.get_ylabel()
    finally:
        plt.close(fig)
    assert "screening" in ylabel and "verified" in ylabel
    screening = [x for x in labels if "screening" in x]
    assert len(screening) == 2 and all("rtol 0.0001, rigid" in x for x in screening)
    assert any(x.startswith("GA best so far") for x in screening)
    verified = [x for x in labels if "verified" in x]
    assert len(verified) == 2  # the goal check and the reported plan
    assert any("rtol 1e-06, penalty" in x and f"{r.cost * 1e3:.3g} mm" in x for x in verified)
    png = tmp_path / "plan.png"
    assert plot_plan(path, r, png) == png
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
