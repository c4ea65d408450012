"""The noise study of paper §4.1 (Table 1, Fig. 2): uniform noise of ±a % on the base torque and
the start angle, many runs per amplitude, and how the spread of the tip paths along S changes
around the first contact with the obstacle.

Definitions (all on the common S grid, see :mod:`trunkrs.analysis.parametrise`). By default they
are the paper's: S is each run's normalised arc length (``along="arc"``; ``"time"``: S = t/T) and
SD(S) is the SD across the runs of the tip's distance r from the base (``quantity="r"``, the
paper's Fig. 2b axis and Fig. 2c; ``"position"``: the SD of the tip position, the root of the
summed variances of x and y):

- ``contact_s``: S_c, the median over the runs that touched of the S at which each first touched;
- ``sd_max_m``: the largest SD(S) over the whole path (Table 1's "SD max");
- ``sd_before_m``: SD(S_c), the spread as the runs reach the obstacle (Table 1's "before");
- ``sd_after_m``: the lowest SD(S) for S ≥ S_c, SD(S_c) included (Table 1's "after");
- ``sd_difference_m``: ``sd_before_m − sd_after_m`` (Table 1's "SD difference"; ≥ 0);
- ``sd_share_0_1s``: the lowest SD(S) within 0.1 s after the contact (times along S are the runs'
  mean time there), as a share of ``sd_before_m``: the paper's §6 figure, "the uncertainty in the
  end-effector's position converges in 0.1 s, and the standard deviation decreases to 28 % of the
  initial value, measured before the interaction";
- ``window_s``: how much of that 0.1 s the runs cover (less when the contact comes late);
- ``fall_time_s``: the time after the contact at which SD(S) first falls to 28 % of
  ``sd_before_m``; NaN if it never does.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from trunkrs._args import MAX_INT
from trunkrs.analysis._common import AnalysisError, check_positive, nominal_inputs
from trunkrs.analysis.ensemble import Ensemble, run_ensemble
from trunkrs.limits import (
    DEFAULT_MAX_RUNS,
    MAX_ENVELOPE_POINTS,
    cap_error,
    check_count,
    check_threads,
)
from trunkrs.simulation import ScenarioLike

DEFAULT_NOISE = (10.0, 25.0, 33.0, 50.0)
"""The paper's Table 1 amplitudes, %."""

FALL_FRACTION = 0.28
"""The paper's §6: "the standard deviation decreases to 28 % of the initial value"."""

CONVERGENCE_WINDOW_S = 0.1
"""The paper's §6: "the uncertainty in the end-effector's position converges in 0.1 s"."""

PAPER_TABLE1 = {
    10.0: (0.01, 0.005),
    25.0: (0.015, 0.003),
    33.0: (0.018, 0.004),
    50.0: (0.02, 0.005),
}
"""The paper's Table 1: amplitude % → (SD max, SD difference), m."""

QUANTITY_NAMES = {"r": "the tip's distance r from the base", "position": "the tip position"}
"""How each quantity is named in tables and plots."""

S_NAMES = {"arc": "the normalised arc length", "time": "the normalised time t/T"}
"""How each parametrisation of S is named in tables and plots."""

TABLE1_COLUMNS = (
    "noise_pct",
    "runs",
    "touched",
    "contact_s",
    "sd_max_m",
    "sd_before_m",
    "sd_after_m",
    "sd_difference_m",
    "sd_share_0_1s",
    "window_s",
    "fall_time_s",
)


def level_rng(seed: int, noise_pct: float, stream: int = 0) -> np.random.Generator:
    """The generator of one noise level: it depends on the seed and the amplitude only, so a level
    draws the same inputs whatever other levels are run with it."""
    return np.random.default_rng([int(seed), int(round(noise_pct * 1e6)), int(stream)])


def perturb(nominal: float, noise_pct: float, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` values ``nominal · (1 + a/100 · U(−1, 1))``: uniform noise of ±a % of the nominal."""
    return nominal * (1.0 + noise_pct / 100.0 * rng.uniform(-1.0, 1.0, n))


def noise_inputs(
    torque: float, angle: float, noise_pct: float, runs: int, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """The perturbed (torques N·m, start angles rad) of one level, drawn from ``seed``."""
    rng = level_rng(seed, noise_pct)
    return perturb(torque, noise_pct, runs, rng), perturb(angle, noise_pct, runs, rng)


@dataclass(frozen=True)
class Table1Row:
    """One row of Table 1 (units in the names; definitions in the module docstring)."""

    noise_pct: float
    runs: int
    touched: int
    contact_s: float
    sd_max_m: float
    sd_before_m: float
    sd_after_m: float
    sd_difference_m: float
    sd_share_0_1s: float
    window_s: float
    fall_time_s: float


def sd_metrics(ens: Ensemble) -> Table1Row:
    """The Table 1 numbers of an ensemble, of the SD of ``ens.quantity`` along ``ens.along``."""
    env = ens.env
    sd = ens.sd
    sd_max = float(sd.max())
    s_c = ens.contact_s
    touched = int(ens.touched.sum())
    nan = float("nan")
    if not math.isfinite(s_c):
        return Table1Row(ens.noise_pct, env.runs, touched, nan, sd_max, *([nan] * 6))
    before = float(np.interp(s_c, env.S, sd))
    mean_t = env.mean_t
    t_c = float(np.interp(s_c, env.S, mean_t))
    after_mask = env.S >= s_c
    # The contact instant itself belongs to "after": a spread that only grows has difference 0.
    after = float(min([before, *sd[after_mask]]))
    window = after_mask & (mean_t <= t_c + CONVERGENCE_WINDOW_S)
    within = float(min([before, *sd[window]]))
    window_s = min(CONVERGENCE_WINDOW_S, float(mean_t[-1]) - t_c)
    share = within / before if before > 0.0 else nan
    fall = nan
    below = np.nonzero(after_mask & (sd <= FALL_FRACTION * before))[0]
    if below.size:
        fall = float(mean_t[below[0]] - t_c)
    return Table1Row(
        ens.noise_pct,
        env.runs,
        touched,
        s_c,
        sd_max,
        before,
        after,
        before - after,
        share,
        window_s,
        fall,
    )


@dataclass
class NoiseStudy:
    """The ensembles of every noise level and their Table 1."""

    ensembles: list[Ensemble]
    seed: int
    nominal_torque: float
    nominal_angle: float

    @property
    def table(self) -> list[Table1Row]:
        """Table 1, one row per noise level."""
        return [sd_metrics(e) for e in self.ensembles]

    def ensemble(self, noise_pct: float) -> Ensemble:
        """The ensemble whose amplitude is nearest ``noise_pct``."""
        return min(self.ensembles, key=lambda e: abs(e.noise_pct - noise_pct))

    def to_csv(self) -> str:
        """Table 1 as CSV with the columns of ``TABLE1_COLUMNS``."""
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=TABLE1_COLUMNS, lineterminator="\n")
        w.writeheader()
        for row in self.table:
            d = asdict(row)
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in d.items()})
        return buf.getvalue()

    def to_markdown(self) -> str:
        """Table 1 as a Markdown table (SDs in cm), with the paper's values."""
        along = self.ensembles[0].along if self.ensembles else "arc"
        quantity = self.ensembles[0].quantity if self.ensembles else "r"
        lines = [
            f"Noise study: nominal torque {self.nominal_torque:g} N·m, start angle "
            f"{self.nominal_angle:g} rad, seed {self.seed}; SD of {QUANTITY_NAMES[quantity]} "
            f"across the runs, S along {S_NAMES[along]}.",
            "",
            "| noise | runs (touched) | contact S | SD max [cm] | SD at contact [cm] "
            "| lowest SD after [cm] | SD difference [cm] | lowest SD within 0.1 s / SD at contact "
            "| paper SD max [cm] | paper SD difference [cm] |",
            "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]

        def cm(v: float) -> str:
            return "–" if not math.isfinite(v) else f"{v * 100:.2f}"

        for e, r in zip(self.ensembles, self.table, strict=True):
            p = PAPER_TABLE1.get(float(r.noise_pct))
            runs = f"{r.runs} ({r.touched})" + (f", {e.failed} failed" if e.failed else "")
            contact = "no contact" if not math.isfinite(r.contact_s) else f"{r.contact_s:.2f}"
            share = "–"
            if math.isfinite(r.sd_share_0_1s):
                share = f"{r.sd_share_0_1s * 100:.0f} %"
                if r.window_s < CONVERGENCE_WINDOW_S - 1e-9:
                    share += f" (run ends {r.window_s * 1e3:.0f} ms after)"
            paper_max, paper_diff = (
                ("–", "–") if p is None else (f"{p[0] * 100:g}", f"{p[1] * 100:g}")
            )
            lines.append(
                f"| ±{r.noise_pct:g} % | {runs} | {contact} | {cm(r.sd_max_m)} | "
                f"{cm(r.sd_before_m)} | {cm(r.sd_after_m)} | {cm(r.sd_difference_m)} | {share} | "
                f"{paper_max} | {paper_diff} |"
            )
        lines.append("")
        lines.append(
            "Paper (§6): within 0.1 s after the contact the SD falls to 28 % of its value before."
        )
        return "\n".join(lines) + "\n"


def _check_levels(noise: Sequence[float]) -> list[float]:
    levels = [check_positive("noise", a) for a in noise]
    if not levels:
        raise AnalysisError("invalid value for `noise`: [] (need at least one amplitude)")
    if any(a >= 100.0 for a in levels):
        raise AnalysisError(
            f"invalid value for `noise`: {list(noise)} (amplitudes must be < 100 %)"
        )
    return levels


def check_runs(runs: int, max_runs: int = DEFAULT_MAX_RUNS, levels: int = 1) -> int:
    """``runs`` if it is an integer of at least 2 (an SD needs two runs) and ``levels × runs``
    is at most ``max_runs`` (:mod:`trunkrs.limits`; checked before anything is allocated)."""
    max_runs = check_count("max_runs", max_runs, 1, MAX_INT, AnalysisError)
    runs = check_count("runs", runs, 2, MAX_INT, AnalysisError)
    if levels * runs > max_runs:
        shown = f"{runs}" if levels == 1 else f"{runs} × {levels} amplitudes = {levels * runs}"
        raise cap_error("runs", shown, max_runs, AnalysisError, "max_runs= (--max-runs)")
    return runs


def check_points(points: int) -> int:
    """``points`` of the common S grid: an integer from 2 to the hard cap."""
    return check_count("points", points, 2, MAX_ENVELOPE_POINTS, AnalysisError)


def noise_study(
    scenario: ScenarioLike,
    noise: Sequence[float] = DEFAULT_NOISE,
    *,
    runs: int = 100,
    seed: int = 0,
    points: int = 501,
    along: str = "arc",
    quantity: str = "r",
    threads: int | None = None,
    client: Any = None,
    progress: bool = True,
    max_runs: int = DEFAULT_MAX_RUNS,
) -> NoiseStudy:
    """Run Table 1: for each amplitude a in ``noise`` (%), ``runs`` simulations with the torque and
    the start angle each scaled by (1 + a/100·U(−1, 1)). All levels run as one parallel sweep
    (on the Dask cluster of ``client`` when given). Same seed, same table, for any thread count.
    ``along``: S is the normalised arc length (``"arc"``, the paper's) or the normalised time
    (``"time"``). ``quantity``: the SD is of the tip's radius (``"r"``, the paper's Fig. 2c) or
    of its position (``"position"``).

    Caps (:mod:`trunkrs.limits`, checked before anything is allocated): amplitudes × ``runs`` at
    most ``max_runs`` (default 100 000; raise it explicitly), ``points`` at most 100 000 and
    ``threads`` at most 256 (hard).
    """
    levels = _check_levels(noise)
    runs = check_runs(runs, max_runs, len(levels))
    points = check_points(points)
    threads = check_threads(threads, AnalysisError)
    sc, torque, angle = nominal_inputs(scenario)
    inputs = [noise_inputs(torque, angle, a, runs, seed) for a in levels]
    tq = np.concatenate([i[0] for i in inputs])
    an = np.concatenate([i[1] for i in inputs])
    whole = run_ensemble(
        sc,
        torques=tq,
        angles=an,
        label="noise study",
        noise_pct=float("nan"),
        points=points,
        along=along,
        quantity=quantity,
        threads=threads,
        client=client,
        progress=progress,
    )
    # Split the one sweep back into its levels (failed runs are absent from `whole`).
    level_of = np.repeat(np.arange(len(levels)), runs)[whole.index]
    ensembles = [_subset(whole, level_of == k, a, runs) for k, a in enumerate(levels)]
    return NoiseStudy(ensembles, int(seed), torque, angle)


def _subset(whole: Ensemble, mask: np.ndarray, noise_pct: float, runs: int) -> Ensemble:
    idx = np.nonzero(mask)[0]
    if idx.size < 2:
        raise AnalysisError(f"invalid ensemble ±{noise_pct:g} %: fewer than 2 runs succeeded")
    part = whole.take(idx, label=f"torque+angle ±{noise_pct:g} %", failed=runs - idx.size)
    part.noise_pct = noise_pct
    return part
