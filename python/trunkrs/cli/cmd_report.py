"""``trunkrs report``: rewrite a run folder's one-page summary (Markdown + PNG)."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``report`` sub-command."""
    p = subparsers.add_parser(
        "report",
        help="rewrite RUN_DIR/report.md and fig13.png from the run's artefacts",
        description=(
            "Planned vs achieved closest approach, RMS deviation along the arc length S, and the "
            "time of every step, from a run folder of `trunkrs pickup` whose track step is "
            "complete."
        ),
    )
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="run folder of `trunkrs pickup`")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the report; returns the exit code."""
    import time

    from trunkrs.pipeline.errors import PipelineError
    from trunkrs.pipeline.pickup import STEPS
    from trunkrs.pipeline.report import FIGURE, REPORT, write_report
    from trunkrs.pipeline.rundir import RunFolder

    run_folder = RunFolder.open(args.run_dir)
    for step in STEPS[: STEPS.index("report")]:
        if not run_folder.is_complete(step):
            raise PipelineError(f"{str(args.run_dir)!r}: step {step!r} is not complete")
    t0 = time.perf_counter()
    rep = write_report(run_folder, STEPS)
    assert rep.comparison.closest_exp is not None
    run_folder.mark_done(
        "report",
        [REPORT, FIGURE],
        time.perf_counter() - t0,
        closest_approach_m=rep.comparison.closest_exp.distance_m,
    )
    print(
        f"closest approach: {rep.comparison.closest_exp.distance_m * 1e3:.1f} mm -> "
        f"{run_folder.path(REPORT)}, {run_folder.path(FIGURE)}"
    )
    return 0
