"""Small, fast scenes for the analysis tests (fixtures)."""

from __future__ import annotations

from pathlib import Path

import pytest
import trunkrs

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


@pytest.fixture
def fig2_short() -> trunkrs.Scenario:
    """The Fig. 2 noise-study scene, cut short to keep the tests fast."""
    return trunkrs.load_scenario(EXAMPLES / "fig2.toml").replace(duration=0.12)


@pytest.fixture
def fig1_short() -> trunkrs.Scenario:
    """The Fig. 1 scene, long enough for the first contact (near 0.3 s)."""
    return trunkrs.load_scenario(EXAMPLES / "fig1.toml").replace(duration=0.35)


@pytest.fixture
def free_short() -> trunkrs.Scenario:
    """A free 10-link chain (no obstacle), the Fig. 1 torque, 0.1 s."""
    return trunkrs.load_scenario(EXAMPLES / "free_swing.toml").replace(duration=0.1)
