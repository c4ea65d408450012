"""``trunkrs identify``: fit damping, mass and/or friction to a tracked tip path."""

from __future__ import annotations

import argparse
import re
from collections.abc import Callable
from pathlib import Path

from trunkrs._args import threads_int

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``identify`` sub-command."""
    p = subparsers.add_parser(
        "identify",
        help="fit model parameters so that the simulated tip path matches a tracked one",
        description=(
            "`trunkrs identify SCENARIO TRACK.csv --params damping --json OUT` fits the chosen "
            "parameters (and the time offset) to a track from `trunkrs track`, simulating the "
            "scenario's own torque and start; `trunkrs identify RUN_DIR` uses a pick-up run "
            "folder (its scene, the planned start angle, the torque the drive really applied "
            "as recorded in drive.csv, and track.csv) and writes RUN_DIR/identify.json. σ comes "
            "from a block bootstrap of the residuals (they are correlated); unknowns the track "
            "cannot tell apart are refused. A picture is written next to the JSON."
        ),
    )
    # Two positionals, not one nargs="+": argparse garbles a "SCENARIO TRACK.csv | RUN_DIR" metavar.
    p.add_argument(
        "source",
        type=Path,
        metavar="RUN_DIR|SCENARIO",
        help="a pick-up run folder, or a scenario TOML (then give TRACK.csv too)",
    )
    p.add_argument(
        "track", type=Path, nargs="?", metavar="TRACK.csv", help="tip track from `trunkrs track`"
    )
    p.add_argument(
        "--params",
        default="damping",
        metavar="NAMES",
        help="comma-separated, from damping, mass, friction (default: damping)",
    )
    p.add_argument("--json", type=Path, metavar="OUT", help="result file")
    p.add_argument(
        "--window",
        metavar="T0,T1",
        help="fitted span of simulation time, s (default: 0 to the scenario's duration)",
    )
    p.add_argument("--threads", type=threads_int, help="parallel simulations (default: all cores)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Fit and write the result; returns the exit code."""
    import sys

    from trunkrs.cli._vision_args import parse_pair
    from trunkrs.outputs import check_writable
    from trunkrs.pipeline import scenario_doc as sd
    from trunkrs.pipeline.errors import IdentificationError
    from trunkrs.pipeline.identify import identify, parse_params, run_scenario_doc, write_result
    from trunkrs.vision.video_track import TipTrajectory

    args.inputs = [args.source] + ([args.track] if args.track is not None else [])
    names = parse_params(args.params)
    window = None
    if args.window:
        try:
            window = parse_pair(args.window)
        except argparse.ArgumentTypeError as exc:
            raise IdentificationError(f"--window: {exc}") from None
    record_warnings: list[str] = []
    if len(args.inputs) == 1:
        root = args.inputs[0]
        doc, run_window, record_warnings = run_scenario_doc(root)
        window = window or run_window
        track_path = root / "track.csv"
        out = args.json or root / "identify.json"
    elif len(args.inputs) == 2:
        doc = sd.read_doc(args.inputs[0])
        track_path = args.inputs[1]
        if args.json is None:
            raise IdentificationError("--json OUT is required with SCENARIO TRACK.csv")
        out = args.json
        record_warnings = _run_folder_trap(args.inputs[0])
    else:
        raise IdentificationError("give SCENARIO TRACK.csv, or RUN_DIR")
    # The folder must exist (docs/cli.md: a missing folder is an error, never created), and
    # neither the JSON nor its picture may be an input.
    inputs = [("scenario", args.inputs[0]), ("track", track_path)]
    check_writable(out, "--json", inputs)
    check_writable(out.with_suffix(".png"), "--json (its picture)", [*inputs, ("--json file", out)])
    track = TipTrajectory.from_csv(track_path)
    say = None if args.quiet else _ChangedLines(lambda m: print(m, file=sys.stderr))
    result, curves = identify(
        doc,
        track,
        names,
        window_s=window,
        threads=args.threads,
        say=say,
        record_warnings=record_warnings,
    )
    if say is not None:
        say.flush()
    png = write_result(result, out, curves)
    print(result.summary())
    print(f"-> {out}, {png}")
    return 0 if result.success else 3


class _ChangedLines:
    """Progress sink that drops a line whose numbers all agree with the last printed line's to
    0.1 % (the fit's last iterations and its Jacobian evaluations repeat the same point), and
    counts what it dropped."""

    def __init__(self, emit: Callable[[str], None], rel: float = 1e-3) -> None:
        self._emit, self._rel = emit, rel
        self._last: tuple[str, list[float]] | None = None
        self.dropped = 0

    def __call__(self, line: str) -> None:
        words = _NUMBER.sub("#", line)
        numbers = [float(m) for m in _NUMBER.findall(line)]
        if self._last is not None and self._last[0] == words:
            if all(
                abs(a - b) <= self._rel * max(abs(a), abs(b))
                for a, b in zip(numbers, self._last[1], strict=True)
            ):
                self.dropped += 1
                return
        self.flush()
        self._last = (words, numbers)
        self._emit(line)

    def flush(self) -> None:
        """Say how many lines were dropped since the last one printed."""
        if self.dropped:
            self._emit(f"  ({self.dropped} more at the same point)")
            self.dropped = 0


def _run_folder_trap(scenario: Path) -> list[str]:
    """A warning when SCENARIO is a run folder's scene file, whose torque is the template's, not
    the one the motor ran."""
    from trunkrs.pipeline.executed import EXECUTED
    from trunkrs.pipeline.rundir import MANIFEST

    if scenario.name in ("scenario.toml", "replan.toml") and (scenario.parent / MANIFEST).is_file():
        return [
            f"{str(scenario)!r} is a run folder's scene: its torque and start are the template's, "
            f"not what the motor ran; fit to {str(scenario.parent / EXECUTED)!r} or "
            f"`trunkrs identify {str(scenario.parent)}` instead"
        ]
    return []
