"""One twin pick-up per test session (about 10 s), shared by the tests that read its run folder."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from trunkrs.pipeline.pickup import PickupOptions, run_pickup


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
