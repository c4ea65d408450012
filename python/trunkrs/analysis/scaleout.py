"""Running a sweep of simulations in chunks, locally or on a Dask cluster (``client=``).

A sweep is a list of (torque, start angle, obstacle layout) variants of one scenario. It is cut
into chunks; each chunk is one call of the Rust batch ``trunkrs.simulate_batch`` (parallel, GIL
released), either here, one chunk after the other, or on a Dask worker. Every simulation is
deterministic and independent of the others, and the random inputs are drawn before the sweep is
cut, so the result is the same, bit for bit, for any chunk size, thread count or cluster.

Each chunk's trajectories pass through a *reducer* (a module-level function, so that it pickles by
name to remote workers) that keeps only what the analysis needs, e.g. the occupied cells of a
workspace map instead of 100,000 trajectories.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from trunkrs.analysis._common import AnalysisError
from trunkrs.errors import InterruptedRun
from trunkrs.limits import check_threads
from trunkrs.progress import Progress
from trunkrs.simulation import Scenario, simulate_batch

Reducer = Callable[[list[Any]], Any]

DEFAULT_CHUNK = 32
"""Simulations per chunk: large enough to keep both batch threads busy, small enough for a
progress update (and a chance to stop on Ctrl-C) about every second."""


def keep_all(results: list[Any]) -> list[Any]:
    """Reducer that keeps each ``Trajectory`` (or the exception of a failed run)."""
    return results


def run_chunk(
    scenario_toml: str,
    torques: list[float] | None,
    angles: list[float] | None,
    layouts: list[np.ndarray] | None,
    threads: int | None,
    reducer: Reducer,
    reducer_args: tuple[Any, ...] = (),
) -> Any:
    """Run one chunk with the Rust batch call and reduce it (this runs on a Dask worker)."""
    sc = Scenario.from_toml(scenario_toml)
    out = simulate_batch(
        sc,
        torques=torques,
        angles=angles,
        obstacle_layouts=layouts,
        threads=threads,
        raise_on_error=False,
    )
    return reducer(out, *reducer_args)


def _length(*seqs: Sequence[Any] | None) -> int:
    lengths = {len(s) for s in seqs if s is not None}
    if len(lengths) != 1:
        raise AnalysisError(f"invalid sweep: inputs have lengths {sorted(lengths)} (need one)")
    return lengths.pop()


def connect(address: str | None) -> Any:
    """A Dask ``Client`` for ``address`` (``"local"`` starts a ``LocalCluster`` in this process);
    ``None`` gives ``None`` (run locally)."""
    if address is None:
        return None
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise AnalysisError(
            "invalid option `--dask`: Dask is not installed (install it from the "
            "trunkrs checkout with `.venv/bin/pip install -e '.[dask]'`)"
        ) from None
    if address == "local":
        return Client(LocalCluster(processes=False, n_workers=1, threads_per_worker=1))
    return Client(address)


def run_sweep(
    scenario: Scenario,
    *,
    torques: Sequence[float] | None = None,
    angles: Sequence[float] | None = None,
    layouts: Sequence[np.ndarray] | None = None,
    reducer: Reducer = keep_all,
    reducer_args: tuple[Any, ...] = (),
    threads: int | None = None,
    client: Any = None,
    chunk_size: int = DEFAULT_CHUNK,
    progress: bool = True,
    label: str = "sweep",
) -> list[Any]:
    """Run the sweep and return the reducer's output for each chunk, in chunk order.

    ``client``: a ``distributed.Client``; chunks then run on its workers. Ctrl-C stops after the
    current chunk (locally) or cancels the outstanding chunks (Dask) and raises ``InterruptedRun``.
    """
    threads = check_threads(threads, AnalysisError)  # before any chunk is built or sent
    n = _length(torques, angles, layouts)
    if chunk_size < 1:
        raise AnalysisError(f"invalid value for `chunk_size`: {chunk_size} (need >= 1)")
    toml = scenario.to_toml()
    bounds = [(i, min(i + chunk_size, n)) for i in range(0, n, chunk_size)]

    def part(seq: Sequence[Any] | None, a: int, b: int) -> list[Any] | None:
        return None if seq is None else [seq[k] for k in range(a, b)]

    def args(a: int, b: int) -> tuple[Any, ...]:
        tq = part(torques, a, b)
        an = part(angles, a, b)
        return (
            toml,
            None if tq is None else [float(x) for x in tq],
            None if an is None else [float(x) for x in an],
            part(layouts, a, b),
            threads,
            reducer,
            reducer_args,
        )

    out: list[Any] = [None] * len(bounds)
    done = 0
    with Progress(label, n, "sim", quiet=not progress) as bar:
        if client is None:
            try:
                for k, (a, b) in enumerate(bounds):
                    out[k] = run_chunk(*args(a, b))
                    done += b - a
                    bar.update(done)
            except KeyboardInterrupt:
                raise InterruptedRun(f"{label} interrupted after {done} of {n} runs") from None
            return out
        from distributed import as_completed

        futures = [client.submit(run_chunk, *args(a, b), pure=False) for a, b in bounds]
        index = {f.key: k for k, f in enumerate(futures)}
        try:
            for fut in as_completed(futures):
                k = index[fut.key]
                out[k] = fut.result()
                a, b = bounds[k]
                done += b - a
                bar.update(done)
        except KeyboardInterrupt:
            client.cancel(futures)
            raise InterruptedRun(f"{label} interrupted after {done} of {n} runs") from None
    return out


def flatten(chunks: list[list[Any]]) -> list[Any]:
    """Concatenate per-chunk lists (for reducers that return one item per run)."""
    return [x for c in chunks for x in c]
