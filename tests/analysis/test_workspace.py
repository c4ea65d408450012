"""The sampled workspace: inputs of the documented family, the grid and the determinism."""

from __future__ import annotations

import numpy as np
import pytest
import trunkrs
from trunkrs.analysis import AnalysisError, rigid_area, workspace
from trunkrs.analysis.workspace import Grid, occupancy_reducer, workspace_inputs


def test_inputs_follow_the_documented_family(fig1_short: trunkrs.Scenario) -> None:
    tq, an, tr, ar = workspace_inputs(fig1_short, 4000, seed=1)
    assert tr == (0.02, 0.1) and ar == (-3.1416, 3.1416)
    assert np.all((np.abs(tq) >= 0.02) & (np.abs(tq) <= 0.1))
    assert 0.45 < np.mean(tq > 0) < 0.55
    assert np.all((an >= -3.1416) & (an <= 3.1416))


def test_occupancy_marks_the_cells_of_a_known_path() -> None:
    # A fake trajectory whose tip jumps from (-0.25, 0.05) to (0.25, 0.05) in one sample: the
    # filled-in segment must mark a full row of cells, not just its two ends.
    class Fake:
        tip = np.array([[-0.25, 0.05], [0.25, 0.05]])

    g = Grid(half=0.4, n=8)  # cells of 0.1 m
    occ, failed = occupancy_reducer([Fake(), ValueError("x")], g.half, g.n)
    assert failed == 1
    assert occ.sum() == 6  # x from -0.25 to 0.25 crosses cells 1..6 of row 4 (y 0.05)
    assert occ[4, 1:7].all()


def test_workspace_is_deterministic_and_inside_the_reach(fig1_short: trunkrs.Scenario) -> None:
    a = workspace(fig1_short, 8, seed=3, cells=60, progress=False, chunk_size=3)
    b = workspace(fig1_short, 8, seed=3, cells=60, progress=False, threads=1)
    assert np.array_equal(a.flexible, b.flexible)
    assert a.flexible_area_m2 > 0.0
    assert a.rigid_area_m2 == pytest.approx(rigid_area(np.array([[0.0, 0.2, 0.05]]), 0.4))
    # No tip cell lies beyond the chain's length (plus a cell diagonal).
    X, Y = np.meshgrid(a.grid.centres, a.grid.centres)
    assert np.hypot(X, Y)[a.flexible].max() <= 0.4 + a.grid.cell
    assert a.failed == 0 and 0 <= a.blocked < a.samples == 8
    d = a.to_dict()
    assert d["flexible_only_area_m2"] <= d["flexible_area_m2"]
    with pytest.raises(AnalysisError, match="samples"):
        workspace(fig1_short, 0, progress=False)
