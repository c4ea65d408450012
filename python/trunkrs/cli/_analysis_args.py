"""Options shared by the analysis sub-commands (robustness, workspace)."""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Iterator
from typing import Any

from trunkrs._args import MAX_THREADS, seed_int, threads_int


def parse_list(text: str) -> list[float]:
    """``"10,25,33,50"`` → [10.0, 25.0, 33.0, 50.0]."""
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"invalid list {text!r} (expected e.g. 10,25,33,50)"
        ) from None
    if not values:
        raise argparse.ArgumentTypeError(f"invalid list {text!r} (no values)")
    return values


def _checked(name: str) -> Any:
    """An argparse ``type`` that runs the analysis API's own validator ``name`` (of
    :mod:`trunkrs.analysis.parametrise`, imported when a value is parsed: the CLI starts without
    NumPy), so a bad value gets the same message from the command line as from Python."""

    def parse(text: str) -> str:
        from trunkrs.analysis import parametrise
        from trunkrs.analysis._common import AnalysisError

        try:
            return getattr(parametrise, name)(text)
        except AnalysisError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    parse.__name__ = name
    return parse


def add_sd_definition(p: argparse.ArgumentParser) -> None:
    """Add ``--quantity r|position`` and ``--along arc|time`` (the paper's Table 1 definition by
    default: the SD of the tip's radius along its normalised arc length)."""
    p.add_argument(
        "--quantity",
        type=_checked("check_quantity"),
        default="r",
        metavar="r|position",
        help=(
            "what the SD across runs is of: the tip's distance r from the base (default; the "
            "paper's Fig. 2b/2c) or the tip position"
        ),
    )
    p.add_argument(
        "--along",
        type=_checked("check_along"),
        default="arc",
        metavar="arc|time",
        help=(
            "S along each run's normalised arc length (default; the paper's) or the normalised "
            "time t/T (the SD across runs at equal time)"
        ),
    )


def add_common(p: argparse.ArgumentParser) -> None:
    """Add ``--seed``, ``--threads``, ``--dask`` and ``-q``."""
    p.add_argument("--seed", type=seed_int, default=0, help="random seed (default 0)")
    p.add_argument(
        "--threads",
        type=threads_int,
        metavar="N",
        help=f"batch threads per chunk (default: all; at most {MAX_THREADS})",
    )
    p.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="run the sweep on this Dask scheduler (or 'local' for a LocalCluster)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")


@contextlib.contextmanager
def dask_client(address: str | None) -> Iterator[Any]:
    """The Dask client of ``--dask`` (``None`` without it), closed afterwards."""
    from trunkrs.analysis.scaleout import connect

    client = connect(address)
    try:
        yield client
    finally:
        if client is not None:
            cluster = getattr(client, "cluster", None)
            client.close()
            if address == "local" and cluster is not None:
                cluster.close()


def check_cap(flag: str, value: int, cap: int, raise_flag: str | None) -> None:
    """Refuse ``value`` above ``cap`` before anything is allocated (docs/limits.md); the message
    names the flag, the value, the cap and the flag that raises it (``None``: a hard cap)."""
    from trunkrs.analysis._common import AnalysisError
    from trunkrs.limits import check_cap as check

    check(flag, value, cap, AnalysisError, raise_flag)
