"""Every way in gets the same caps (issue 19, "Sizes and time"): the Python API's keywords are
checked against the numbers the command-line flags use (:mod:`trunkrs.limits`), before anything
is allocated — the child calling the API stays small and quick — with a typed error naming the
keyword, the value and how to raise the cap. Raised explicitly, the work runs.

Before, only the CLI checked: `workspace(sc, 10**9)` drew 10⁹ random inputs (8 GB per array)
before the first simulation, `noise_study(runs=10**9)` the same, `calibrate(board=(1e5, 1e5))`
allocated 10¹⁰ corner points and `write_demo_data(frames=10**9)` rendered until stopped."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import trunkrs
from cli_process import MAX_RSS_MB, SMALL, run_child, scenario

# One call per line of CASES: (the call, the keyword the error must name, the cap's text, how
# to raise it or None for a hard cap).
CASES = [
    ("workspace(sc, 10**9)", "`samples`: 1000000000", "cap of 100000", "max_samples="),
    ("workspace(sc, 10**6, max_samples=500000)", "`samples`", "cap of 500000", "max_samples="),
    ("workspace(sc, 10, cells=10**6)", "`cells`: 1000000", "cap of 2000", None),
    ("workspace(sc, 10, threads=10**4)", "`threads`: 10000", "cap of 256", None),
    (
        "noise_study(sc, runs=10**9)",
        "`runs`: 1000000000 × 4 amplitudes",
        "cap of 100000",
        "max_runs=",
    ),
    ("noise_study(sc, runs=10, points=10**9)", "`points`: 1000000000", "cap of 100000", None),
    ("noise_study(sc, runs=10, threads=10**4)", "`threads`: 10000", "cap of 256", None),
    (
        "obstacle_noise_study(sc, 1.0, runs=10**9)",
        "`runs`: 1000000000",
        "cap of 100000",
        "max_runs=",
    ),
    (
        "run_ensemble(sc, torques=[0.01] * 200001, angles=[0.0] * 200001, label='x', noise_pct=1)",
        "`torques`: 200001 runs",
        "cap of 100000",
        "max_runs=",
    ),
    ("run_sweep(sc, torques=[0.01], threads=10**4)", "`threads`: 10000", "cap of 256", None),
    ("calibrate(['a.png'] * 3, (10**5, 10**5), 0.02)", "`board[0]`: 100000", "cap of 200", None),
    ("board_points((9, 10**5), 0.02)", "`board[1]`: 100000", "cap of 200", None),
    ("write_demo_data(OUT, frames=10**9)", "`frames`: 1000000000", "cap of 10000", None),
    ("trunkrs.simulate_batch(sc, torques=[0.02], threads=10**4)", "threads", "cap of 256", None),
    (
        "validate_ensemble(sc, runs=10**9)",
        "`runs`: 1000000000",
        "cap of 100000",
        "max_runs=",
    ),
    ("validate(sc, max_halvings=10**6)", "`max_halvings`: 1000000", "cap of 20", None),
    (
        "animate_trajectory([0.0, 1.0], [[[0, 0], [1, 0]]] * 2, [], OUT + '.gif', dpi=10**4)",
        "`dpi`: 10000",
        "cap of 1000",
        None,
    ),
    ("TwinConfig(fps=1e9)", "`fps`: 1000000000.0", "cap of 10000", None),
    ("PickupOptions(out=OUT, fps=1e7).validate()", "`--fps`: 10000000.0", "cap of 10000", None),
]

# The child limits itself (address space 4 GiB, 60 s of CPU), so that a regression fails the
# test with a MemoryError instead of taking the machine's memory.
_CHILD = """
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))
resource.setrlimit(resource.RLIMIT_CPU, (60, 60))
import trunkrs
from trunkrs.analysis import noise_study, obstacle_noise_study, run_ensemble, run_sweep, workspace
from trunkrs.vision.calibration import board_points, calibrate
from trunkrs.vision.demo import write_demo_data
from trunkrs.pipeline.pickup import PickupOptions
from trunkrs.analysis.mujoco_ensemble import validate_ensemble
from trunkrs.analysis.mujoco_validate import validate
from trunkrs.pipeline.twin import TwinConfig
from trunkrs.plots import animate_trajectory
sc = trunkrs.load_scenario(sys.argv[1])
OUT = sys.argv[2]
for line in sys.stdin.read().splitlines():
    try:
        eval(line)
        print("NO ERROR")
    except (trunkrs.TrunkrsError, MemoryError) as exc:
        print(type(exc).__name__ + ": " + str(exc).replace("\\n", " "))
"""


def test_every_api_size_keyword_is_capped_before_allocation(tmp_path: Path) -> None:
    sc = scenario(tmp_path)
    demo = tmp_path / "demo"
    calls = "\n".join(call for call, *_ in CASES)
    stdin = tmp_path / "calls.txt"
    stdin.write_text(calls + "\n")
    wrapper = (
        "import subprocess, sys\n"
        f"sys.exit(subprocess.run(sys.argv[1:], stdin=open({str(stdin)!r})).returncode)\n"
    )
    r, wall, rss = run_child(
        [sys.executable, "-c", wrapper, sys.executable, "-c", _CHILD, sc, demo]
    )
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == len(CASES), r.stdout + r.stderr
    for (call, named, cap, raise_with), line in zip(CASES, lines, strict=True):
        assert "Error: invalid value for " in line, f"{call}: {line}"
        assert named in line and cap in line, f"{call}: {line}"
        if raise_with is None:
            assert "a hard limit" in line, f"{call}: {line}"
        else:
            assert f"raise it explicitly with {raise_with}" in line, f"{call}: {line}"
    assert wall < 30 and rss < MAX_RSS_MB, f"{wall:.1f} s, {rss:.0f} MB"
    assert not demo.exists(), "write_demo_data created its folder before refusing the frames"


def test_a_raised_cap_lets_the_work_run() -> None:
    from trunkrs.analysis import AnalysisError, noise_study, workspace

    sc = trunkrs.Scenario.from_toml(SMALL.format(duration=0.03, pop=6, extra=""), "small")
    with pytest.raises(AnalysisError, match="`samples`: 3 .*cap of 2"):
        workspace(sc, 3, cells=4, max_samples=2, progress=False)
    ws = workspace(sc, 2, cells=4, max_samples=2, threads=1, progress=False)
    assert ws.samples == 2
    with pytest.raises(AnalysisError, match="`runs`: 3 × 2 amplitudes = 6 .*cap of 5"):
        noise_study(sc, [10.0, 20.0], runs=3, max_runs=5, points=11, progress=False)
    study = noise_study(sc, [10.0, 20.0], runs=3, max_runs=6, points=11, threads=1, progress=False)
    assert [e.env.runs for e in study.ensembles] == [3, 3]


def test_the_cli_and_the_api_share_each_cap() -> None:
    """One number per cap: the flags' defaults and hard limits are the API's."""
    from trunkrs import _args, limits, outputs, plots
    from trunkrs.cli import _vision_args as cli_args
    from trunkrs.cli import cmd_demo_data, cmd_robustness, cmd_workspace

    assert cmd_workspace.DEFAULT_MAX_SAMPLES is limits.DEFAULT_MAX_SAMPLES
    assert cmd_workspace.MAX_CELLS is limits.MAX_CELLS
    assert cmd_robustness.DEFAULT_MAX_RUNS is limits.DEFAULT_MAX_RUNS
    assert cmd_demo_data.MAX_FRAMES is limits.MAX_DEMO_FRAMES
    assert cli_args.MAX_BOARD_CORNERS is limits.MAX_BOARD_CORNERS
    assert _args.MAX_THREADS is limits.MAX_THREADS
    assert outputs.MAX_INPUT_BYTES is limits.MAX_INPUT_BYTES
    assert plots.MAX_SNAPSHOTS is limits.MAX_SNAPSHOTS
    assert plots.MAX_FRAMES is limits.MAX_ANIMATION_FRAMES
