"""One twin pick-up per test session (about 10 s), shared by the tests that read its run folder."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from trunkrs.pipeline.pickup import PickupOptions, run_pickup
from trunkrs.pipeline.twin import TwinConfig


@pytest.fixture(scope="session")
def twin_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("pipeline") / "run"
    run_pickup(PickupOptions(out=out, twin=True, quiet=True))
    return out


@pytest.fixture()
def twin_run_copy(twin_run: Path, tmp_path: Path) -> Path:
    """A private copy of the twin run folder (tests that change it)."""
    dst = tmp_path / "run"
    shutil.copytree(twin_run, dst)
    return dst


STALL_AFTER = 97
"""The twin's plan runs 101 cycles at 200 Hz on the virtual clock: the reply to torque command 97
comes 0.2 s late, so the torque stays on about 0.18 s longer than planned."""


@pytest.fixture(scope="session")
def stall_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A twin pick-up in which one drive cycle stalls near the end (deterministic clock)."""
    out = tmp_path_factory.mktemp("pipeline") / "stall"
    cfg = TwinConfig(fault="stall", fault_after=STALL_AFTER)
    run_pickup(PickupOptions(out=out, twin=True, quiet=True, twin_config=cfg))
    return out
