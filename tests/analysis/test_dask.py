"""A sweep on a real Dask LocalCluster equals the local run, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
import trunkrs

distributed = pytest.importorskip(
    "distributed", reason="Dask is not installed (.venv/bin/pip install -e '.[dask]')"
)

from trunkrs.analysis import noise_study, workspace  # noqa: E402
from trunkrs.analysis.scaleout import flatten, run_sweep  # noqa: E402


@pytest.fixture(scope="module")
def client():  # noqa: ANN201 - a distributed.Client
    cluster = distributed.LocalCluster(
        processes=False, n_workers=2, threads_per_worker=1, dashboard_address=None
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_chunked_sweep_on_dask_equals_one_local_batch(client, fig2_short: trunkrs.Scenario) -> None:  # noqa: ANN001
    torques = [0.02, 0.028, 0.035, 0.05, -0.03]
    angles = [-0.3, -0.2618, 0.1, 0.5, -1.0]  # all free of the obstacle
    local = trunkrs.simulate_batch(fig2_short, torques=torques, angles=angles)
    remote = flatten(
        run_sweep(
            fig2_short, torques=torques, angles=angles, client=client, chunk_size=2, progress=False
        )
    )
    assert len(remote) == len(local)
    for a, b in zip(local, remote, strict=True):
        assert np.array_equal(a.theta, b.theta)
        assert np.array_equal(a.tip, b.tip)
        assert a.events == b.events


def test_noise_study_on_dask_equals_local(client, fig2_short: trunkrs.Scenario) -> None:  # noqa: ANN001
    local = noise_study(fig2_short, [10, 50], runs=3, seed=2, progress=False)
    remote = noise_study(fig2_short, [10, 50], runs=3, seed=2, progress=False, client=client)
    assert remote.to_csv() == local.to_csv()
    for a, b in zip(local.ensembles, remote.ensembles, strict=True):
        assert np.array_equal(a.env.tips, b.env.tips)


def test_workspace_on_dask_equals_local(client, fig2_short: trunkrs.Scenario) -> None:  # noqa: ANN001
    local = workspace(fig2_short, 6, seed=4, cells=40, progress=False, chunk_size=2)
    remote = workspace(fig2_short, 6, seed=4, cells=40, progress=False, chunk_size=2, client=client)
    assert np.array_equal(local.flexible, remote.flexible)
    assert local.flexible.any()
    assert remote.to_dict()["flexible_area_m2"] == local.to_dict()["flexible_area_m2"]
