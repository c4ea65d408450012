"""Options shared by the analysis sub-commands (robustness, workspace)."""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Iterator
from typing import Any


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


def add_common(p: argparse.ArgumentParser) -> None:
    """Add ``--seed``, ``--threads``, ``--dask`` and ``-q``."""
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument(
        "--threads", type=int, metavar="N", help="batch threads per chunk (default: all)"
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
