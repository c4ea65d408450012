"""The resource caps of the Python side (docs/limits.md), in one place: every way in — the
Python keyword, the command-line flag, a batch array — is checked against the same number with
the same function, before anything is allocated or simulated.

The caps that the compiled core enforces itself (links, output samples, stored numbers, GA
simulations, cost-map points, batch items, threads) are in ``rust/core/src/scenario/limits.rs``;
:data:`MAX_THREADS` repeats the core's so that a thread count is refused before the inputs of a
sweep are built. This module imports nothing heavy: the command line reads it at start-up."""

from __future__ import annotations

import numbers

from trunkrs.errors import TrunkrsError

#: Most worker threads of one call (the core's ``limits::MAX_THREADS``; hard).
MAX_THREADS = 256

#: Default cap on the random motions of :func:`trunkrs.analysis.workspace` (``samples``;
#: raised with ``max_samples=`` or ``--max-samples``): every tip path is kept until its cells are
#: marked.
DEFAULT_MAX_SAMPLES = 100_000

#: Most grid cells per side of the workspace grid (``cells``, ``--cells``; hard): two grids of
#: cells² counters.
MAX_CELLS = 2000

#: Default cap on the simulations of one noise study, amplitudes × ``runs`` (+ the free runs of
#: Fig. 11; raised with ``max_runs=`` or ``--max-runs``): every trajectory is held until the
#: statistics are made.
DEFAULT_MAX_RUNS = 100_000

#: Most points of the common S grid of an ensemble (``points``; hard): runs × points × 2
#: numbers are allocated.
MAX_ENVELOPE_POINTS = 100_000

#: Most inner corners per side of a calibration board (``board``, ``--board``; hard): the board's
#: corner points are allocated before any image is read.
MAX_BOARD_CORNERS = 200

#: Most frames of the demo video (``frames``, ``demo-data --frames``; hard): rendered one by one.
MAX_DEMO_FRAMES = 10_000

#: Most frames of one animation (``animate``; about a minute of GIF at 30 frames/s; hard).
MAX_ANIMATION_FRAMES = 2000

#: Most MuJoCo step halvings of one validation (``max_halvings``, ``--max-halvings``; hard): each
#: one doubles the MuJoCo run time.
MAX_HALVINGS = 20

#: Highest camera frame rate, Hz (``pickup --fps``, the twin's ``fps``; hard): the twin renders
#: one frame per 1/fps of the motion.
MAX_FPS = 10_000

#: Highest resolution of an animation frame, dots per inch (``animate --dpi``, ``dpi=``; hard):
#: a 6-inch frame at 1000 dpi is 6000 × 6000 pixels, 144 MB.
MAX_DPI = 1000

#: Most chain snapshots in one figure (``--snapshots``; hard): more are unreadable and slow.
MAX_SNAPSHOTS = 200

#: Largest text input (scenario, profile, motor file, template, CSV, JSON) read, bytes (hard).
MAX_INPUT_BYTES = 64 * 1024 * 1024


def cap_error(
    name: str, value: object, cap: int, error: type[TrunkrsError], raise_with: str | None = None
) -> TrunkrsError:
    """The error for ``value`` of ``name`` above ``cap``: it names the keyword or flag, the
    value and the cap, and how to raise the cap (``raise_with``; ``None``: a hard cap)."""
    how = (
        f"raise it explicitly with {raise_with} if you mean it"
        if raise_with
        else "a hard limit, docs/limits.md"
    )
    return error(f"invalid value for `{name}`: {value} (exceeds the cap of {cap}; {how})")


def check_cap(
    name: str,
    value: int,
    cap: int,
    error: type[TrunkrsError],
    raise_with: str | None = None,
) -> int:
    """``value`` if it is at most ``cap``, else :func:`cap_error`. The value's type and lower
    bound are the caller's to check first."""
    if value > cap:
        raise cap_error(name, value, cap, error, raise_with)
    return value


def check_count(
    name: str,
    value: object,
    minimum: int,
    cap: int,
    error: type[TrunkrsError],
    raise_with: str | None = None,
) -> int:
    """``value`` as an int in ``[minimum, cap]``: a bool, a non-integer (``2.5``, ``"3"``) or a
    value below ``minimum`` is refused naming ``name``, one above ``cap`` with
    :func:`cap_error`."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise error(
            f"invalid value for `{name}`: {value!r} (need an integer >= {minimum}, not "
            f"{type(value).__name__})"
        )
    if value < minimum:
        raise error(f"invalid value for `{name}`: {value} (need an integer >= {minimum})")
    return check_cap(name, int(value), cap, error, raise_with)


def check_threads(threads: object, error: type[TrunkrsError], name: str = "threads") -> int | None:
    """``threads`` (``None``: all cores) as an int from 1 to :data:`MAX_THREADS`."""
    if threads is None:
        return None
    return check_count(name, threads, 1, MAX_THREADS, error)


__all__ = [
    "DEFAULT_MAX_RUNS",
    "DEFAULT_MAX_SAMPLES",
    "MAX_ANIMATION_FRAMES",
    "MAX_BOARD_CORNERS",
    "MAX_CELLS",
    "MAX_DEMO_FRAMES",
    "MAX_DPI",
    "MAX_ENVELOPE_POINTS",
    "MAX_FPS",
    "MAX_HALVINGS",
    "MAX_INPUT_BYTES",
    "MAX_SNAPSHOTS",
    "MAX_THREADS",
    "cap_error",
    "check_cap",
    "check_count",
    "check_threads",
]
