"""Model identification: fit physical parameters so that the simulated tip path matches a tracked
one (beyond the paper; its stated future work).

The unknowns are the chosen parameters — ``damping`` (joint damping b, N·m·s/rad; a list of
per-joint values is scaled as a whole, the first entry reported), ``mass`` (total chain mass, kg;
per-link masses are scaled as a whole) and ``friction`` (contact μ) — plus the time offset between
the track's clock and the simulation's. The residual is the tracked tip minus the simulated tip,
interpolated at the aligned frame times, x and y of every accepted frame in the fit window.

``scipy.optimize.least_squares`` (trust-region reflective, bounded) minimises it. Its Jacobian is
computed here by central differences, all perturbed simulations of one Jacobian in parallel
threads (the compiled ``simulate`` releases the GIL; ``simulate_batch`` cannot vary chain
parameters). The derivative with respect to the time offset is the simulated tip velocity.

Uncertainty. The textbook covariance ``s² (JᵀJ)⁻¹`` (J the Jacobian at the optimum,
``s² = Σr² / (m − n)``) assumes independent residuals. Residuals of neighbouring frames are
correlated (tracking errors, and above all what the model does not capture), which can make it
many times too small. The reported σ is therefore the larger of it and a **moving-block
bootstrap** of the residuals, linearised at the optimum: frames are resampled in circular blocks
of :func:`block_length` frames (the residuals' integrated correlation time), each replicate's
parameter shift is ``(JᵀJ)⁻¹ Jᵀ r*``, and σ is the spread over :data:`BOOTSTRAP_REPLICATES`
replicates (seeded, so the result is reproducible). Both σ are in the result.

Identifiability. The Fisher matrix ``JᵀJ`` (columns scaled by the parameter values) is checked at
the start and at the optimum: a correlation above :data:`REFUSE_CORRELATION` between two
unknowns, or a condition number above :data:`REFUSE_CONDITION`, means that the track cannot tell
them apart, and the fit is refused; above :data:`WARN_CORRELATION` it is reported.

Warnings (``FitResult.warnings``): a residual well above the tracking noise (estimated from the
frame-to-frame differences of the residual), strongly correlated residuals, parameters that are
hard to separate, a fit that hit its bounds, and whatever the caller passes about the record
(late or stalled drive cycles, for a run folder)."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from trunkrs import _core
from trunkrs.pipeline import scenario_doc as sd
from trunkrs.pipeline.errors import IdentificationError
from trunkrs.pipeline.rundir import atomic_path, atomic_write_text
from trunkrs.vision.compare import align_start
from trunkrs.vision.video_track import TipTrajectory

PARAMS = ("damping", "mass", "friction")
UNITS = {"damping": "N·m·s/rad", "mass": "kg", "friction": "1"}
_REL_STEP = 0.01  # central-difference step, relative to the parameter value
_MARGIN_S = 0.05  # extra simulated time so that a shifted track stays inside the simulation
BOOTSTRAP_REPLICATES = 2000
BOOTSTRAP_SEED = 20240521
WARN_CORRELATION = 0.95
REFUSE_CORRELATION = 0.999
REFUSE_CONDITION = 1e10
RESIDUAL_NOISE_RATIO = 3.0
"""Warn when the RMS residual exceeds this many times the tracking noise (and 1 mm)."""


def parse_params(text: str | Sequence[str]) -> list[str]:
    """``"damping,mass"`` → ``["damping", "mass"]``; unknown or repeated names are an error."""
    names = [s.strip() for s in text.split(",")] if isinstance(text, str) else list(text)
    bad = [n for n in names if n not in PARAMS]
    if not names or bad or len(set(names)) != len(names):
        raise IdentificationError(
            f"invalid --params {text!r}: choose distinct names from {', '.join(PARAMS)}"
        )
    return names


def get_param(doc: Mapping[str, Any], name: str) -> float:
    """The parameter's value in a scenario document (see the module docstring)."""
    chain = doc["chain"]
    if name == "damping":
        return sd.first_value(chain.get("damping", 5e-3))
    if name == "mass":
        if "link_masses" in chain:
            return float(sum(chain["link_masses"]))
        return float(chain.get("mass", 0.03))
    if name == "friction":
        return float(doc.get("contact", {}).get("friction", 10.0))  # the default (docs/defaults.md)
    raise IdentificationError(f"unknown parameter {name!r}")


def apply_params(doc: Mapping[str, Any], values: Mapping[str, float]) -> dict[str, Any]:
    """A copy of ``doc`` with the parameters set (lists scaled to keep their shape)."""
    out = json.loads(json.dumps(doc))
    chain = out["chain"]
    for name, v in values.items():
        v = float(v)
        if name == "damping":
            old = get_param(out, "damping")
            d = chain.get("damping", 5e-3)
            chain["damping"] = sd.scale_value(d, v / old) if isinstance(d, list) and old else v
        elif name == "mass":
            if "link_masses" in chain:
                chain["link_masses"] = sd.scale_value(
                    chain["link_masses"], v / get_param(out, name)
                )
            else:
                chain["mass"] = v
        elif name == "friction":
            out.setdefault("contact", {})["friction"] = v
        else:
            raise IdentificationError(f"unknown parameter {name!r}")
    return out


def read_identified(path: Path) -> dict[str, float]:
    """The fitted values of an ``identify.json``."""
    from trunkrs.outputs import read_text_input

    if not Path(path).exists():
        raise IdentificationError(f"{str(path)!r} does not exist: run `trunkrs identify` first")
    text = read_text_input(path, "identification result", IdentificationError)
    try:
        data = json.loads(text)
        return {k: float(v["value"]) for k, v in data["parameters"].items()}
    except (OSError, KeyError, TypeError, ValueError, json.JSONDecodeError) as exc:
        raise IdentificationError(f"{str(path)!r} is not an identification result: {exc}") from None


@dataclass(frozen=True)
class FitResult:
    """Fitted parameters with 1-σ uncertainties (SI units), the fitted time offset (s, added to
    the track's times), the RMS tip residual (m) before and after, and solver facts."""

    names: list[str]
    values: list[float]
    sigmas: list[float]
    initial: list[float]
    time_offset_s: float
    time_offset_sigma_s: float
    rms_initial_m: float
    rms_m: float
    samples: int
    window_s: tuple[float, float]
    evaluations: int
    success: bool
    message: str
    correlation: list[list[float]]
    sigmas_independent: list[float] = ()  # type: ignore[assignment]
    """σ from ``s² (JᵀJ)⁻¹`` alone (independent residuals)."""
    block_frames: int = 1
    residual_lag1: float = 0.0
    """Lag-1 autocorrelation of the residual (1: smooth, model error; 0: white noise)."""
    noise_m: float = 0.0
    """Tracking noise estimated from the residual's frame-to-frame differences, m."""
    condition: float = 1.0
    """Condition number of the scaled Fisher matrix at the optimum (unknowns incl. offset)."""
    warnings: list[str] = ()  # type: ignore[assignment]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "parameters": {
                n: {"value": v, "sigma": s, "initial": i, "unit": UNITS[n]}
                for n, v, s, i in zip(
                    self.names, self.values, self.sigmas, self.initial, strict=True
                )
            },
            "time_offset_s": {"value": self.time_offset_s, "sigma": self.time_offset_sigma_s},
            "rms_residual_m": {"initial": self.rms_initial_m, "fitted": self.rms_m},
            "samples": self.samples,
            "window_s": list(self.window_s),
            "simulations": self.evaluations,
            "success": self.success,
            "message": self.message,
            "correlation": self.correlation,
            "sigma_independent": dict(zip(self.names, self.sigmas_independent, strict=False)),
            "bootstrap": {
                "replicates": BOOTSTRAP_REPLICATES,
                "block_frames": self.block_frames,
                "seed": BOOTSTRAP_SEED,
            },
            "residual": {
                "lag1_autocorrelation": self.residual_lag1,
                "tracking_noise_m": self.noise_m,
            },
            "fisher_condition": self.condition,
            "warnings": list(self.warnings),
            "note": (
                "sigma is the larger of s^2 (J^T J)^-1 (independent residuals) and a moving-block "
                "bootstrap of the residuals linearised at the optimum (correlated residuals)"
            ),
        }

    def summary(self) -> str:
        """Human-readable lines."""
        lines = [
            f"{n} = {v:.6g} ± {s:.2g} {UNITS[n]} (start {i:.6g})"
            for n, v, s, i in zip(self.names, self.values, self.sigmas, self.initial, strict=True)
        ]
        lines.append(
            f"σ: block bootstrap ({self.block_frames}-frame blocks; residual lag-1 correlation "
            f"{self.residual_lag1:.2f}), at least the independent-residual "
            + ", ".join(f"{s:.2g}" for s in self.sigmas_independent)
        )
        for i, a in enumerate(self.names):
            for j in range(i + 1, len(self.names)):
                lines.append(f"correlation {a}–{self.names[j]}: {self.correlation[i][j]:+.3f}")
        lines.append(
            f"time offset {self.time_offset_s * 1e3:.2f} ± "
            f"{self.time_offset_sigma_s * 1e3:.2f} ms; "
            f"RMS tip residual {self.rms_initial_m * 1e3:.3f} mm -> {self.rms_m * 1e3:.3f} mm over "
            f"{self.samples} frames; {self.evaluations} simulations"
        )
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)


class _Model:
    """Simulated tip paths for parameter vectors, cached, perturbations in parallel."""

    def __init__(self, doc: Mapping[str, Any], names: list[str], duration_s: float, threads: int):
        self.doc = dict(doc)
        self.doc["sim"] = dict(doc["sim"], duration=duration_s)
        self.names = names
        self.threads = threads
        self._cache: dict[tuple[float, ...], tuple[np.ndarray, np.ndarray]] = {}
        self.evaluations = 0

    def _simulate(self, p: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
        doc = apply_params(self.doc, dict(zip(self.names, p, strict=True)))
        d = _core.simulate(sd.to_scenario(doc, "identification"))
        return np.asarray(d["t"], float), np.asarray(d["tip"], float)

    def paths(self, ps: list[tuple[float, ...]]) -> list[tuple[np.ndarray, np.ndarray]]:
        todo = [p for p in dict.fromkeys(ps) if p not in self._cache]
        if todo:
            with ThreadPoolExecutor(max_workers=min(self.threads, len(todo))) as pool:
                for p, r in zip(todo, pool.map(self._simulate, todo), strict=True):
                    self._cache[p] = r
            self.evaluations += len(todo)
        return [self._cache[p] for p in ps]


def _interp(path: tuple[np.ndarray, np.ndarray], t: np.ndarray) -> np.ndarray:
    ts, tip = path
    return np.column_stack([np.interp(t, ts, tip[:, 0]), np.interp(t, ts, tip[:, 1])])


def block_length(residual: np.ndarray) -> tuple[int, float]:
    """Block length (frames) for the bootstrap of an ``(n, 2)`` residual, and its lag-1
    autocorrelation. The block spans the residual's integrated autocorrelation time
    ``1 + 2 Σ ρ(k)`` (ρ the mean autocorrelation of x and y, summed while positive), between 1 and
    n/3 frames: blocks that short of the correlation would shrink σ again."""
    r = residual - residual.mean(axis=0)
    n = len(r)
    denom = float(np.sum(r * r)) or 1.0
    limit = max(1, n // 3)
    acf = []
    for lag in range(1, limit + 1):
        rho = float(np.sum(r[lag:] * r[:-lag])) / denom
        if rho <= 0:
            break
        acf.append(rho)
    lag1 = acf[0] if acf else 0.0
    tau = 1.0 + 2.0 * sum(acf)
    return int(min(limit, max(1, math.ceil(tau)))), lag1


def block_bootstrap_cov(J: np.ndarray, residual: np.ndarray, block: int) -> np.ndarray:
    """Covariance of the linearised parameter shifts ``(JᵀJ)⁻¹ Jᵀ r*`` over moving-block
    resamples ``r*`` (circular blocks of ``block`` frames) of the ``(n, 2)`` residual; ``J`` is
    ``(2n, q)`` with rows in the residual's (frame, x/y) order."""
    n = len(residual)
    centred = residual - residual.mean(axis=0)
    A = np.linalg.pinv(J.T @ J) @ J.T
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    blocks = -(-n // block)
    starts = rng.integers(0, n, size=(BOOTSTRAP_REPLICATES, blocks))
    idx = (starts[:, :, None] + np.arange(block)[None, None, :]).reshape(BOOTSTRAP_REPLICATES, -1)[
        :, :n
    ] % n
    shifts = centred[idx].reshape(BOOTSTRAP_REPLICATES, 2 * n) @ A.T
    return np.atleast_2d(np.cov(shifts, rowvar=False))


def _scaled_fisher(J: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray, float]:
    """Correlation matrix and condition number of the Fisher matrix of ``J`` with its columns
    scaled by ``scale``."""
    Js = J * np.asarray(scale, float)[None, :]
    F = Js.T @ Js
    w = np.linalg.eigvalsh(F)
    cond = float(w[-1] / w[0]) if w[0] > 0 else math.inf
    cov = np.linalg.pinv(F)
    d = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
    return cov / np.outer(d, d), cond


def check_identifiable(names: list[str], J: np.ndarray, scale: np.ndarray, where: str) -> float:
    """Refuse (``IdentificationError``) unknowns that the track cannot tell apart; returns the
    condition number. ``names`` includes the time offset last."""
    corr, cond = _scaled_fisher(J, scale)
    worst, pair = 0.0, ("", "")
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if abs(corr[i, j]) > worst:
                worst, pair = abs(corr[i, j]), (names[i], names[j])
    if worst > REFUSE_CORRELATION or not cond < REFUSE_CONDITION:
        raise IdentificationError(
            f"{pair[0]} and {pair[1]} are not separately identifiable from this track {where}: "
            f"their correlation is {corr[names.index(pair[0]), names.index(pair[1])]:+.5f} and "
            f"the Fisher matrix is near singular (condition number {cond:.3g}); fit fewer "
            "parameters, or use a motion that separates them (no fit was written)"
        )
    return cond


def _least_squares() -> Callable[..., Any]:
    """SciPy's ``least_squares``, or a typed error saying how to install it."""
    try:
        from scipy.optimize import least_squares
    except ImportError:  # pragma: no cover - declared in the `identify` extra
        raise IdentificationError(
            "identification needs SciPy: install it from the trunkrs checkout with "
            "`.venv/bin/pip install -e '.[identify]'`"
        ) from None
    return least_squares


def _starting_values(
    doc: Mapping[str, Any], params: Sequence[str]
) -> tuple[list[str], list[float]]:
    """The parameter names and their values in ``doc``, each finite and > 0."""
    names = parse_params(list(params))
    p0 = [get_param(doc, n) for n in names]
    for n, v in zip(names, p0, strict=True):
        if not (v > 0 and math.isfinite(v)):
            raise IdentificationError(f"cannot fit {n}: its starting value is {v!r} (need > 0)")
    return names, p0


def _accepted_frames(track: TipTrajectory) -> tuple[np.ndarray, np.ndarray]:
    """Times (s) and tip positions (m) of the track's accepted, finite frames (at least 10)."""
    ok = track.valid & np.isfinite(track.x_m) & np.isfinite(track.y_m)
    t_e, xy_e = track.time_s[ok], track.xy_m[ok]
    if t_e.size < 10:
        raise IdentificationError(f"the track has only {t_e.size} accepted frames (need >= 10)")
    return t_e, xy_e


def _rms(r: np.ndarray) -> float:
    """RMS tip distance (m) of a flattened ``(x, y)`` residual."""
    return float(np.sqrt(np.mean(np.sum(r.reshape(-1, 2) ** 2, axis=1))))


@dataclass
class _Objective:
    """The residual of the tracked frames ``t_fit``, ``xy_fit`` against the model's tip path,
    and its Jacobian; ``x`` is the parameter values followed by the time offset (s)."""

    model: _Model
    names: list[str]
    t_fit: np.ndarray
    xy_fit: np.ndarray
    say: Callable[[str], None]

    def residual(self, x: np.ndarray) -> np.ndarray:
        """Simulated minus tracked tip (m), x and y of every frame."""
        path = self.model.paths([tuple(x[:-1])])[0]
        return (_interp(path, self.t_fit + x[-1]) - self.xy_fit).ravel()

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Central differences in the parameters (all perturbed runs at once); the tip velocity
        for the time offset."""
        t_fit = self.t_fit
        p = tuple(x[:-1])
        steps = [_REL_STEP * abs(v) for v in p]
        pts = []
        for i, h in enumerate(steps):
            for sgn in (1.0, -1.0):
                q = list(p)
                q[i] += sgn * h
                pts.append(tuple(q))
        paths = self.model.paths(pts)
        cols = []
        for i, h in enumerate(steps):
            plus, minus = paths[2 * i], paths[2 * i + 1]
            cols.append(
                ((_interp(plus, t_fit + x[-1]) - _interp(minus, t_fit + x[-1])) / (2 * h)).ravel()
            )
        base = self.model.paths([p])[0]
        dt = 1e-3
        vel = (_interp(base, t_fit + x[-1] + dt) - _interp(base, t_fit + x[-1] - dt)) / (2 * dt)
        cols.append(vel.ravel())
        r = self.residual(x)
        self.say(
            f"  {', '.join(f'{n}={v:.5g}' for n, v in zip(self.names, p, strict=True))}: "
            f"RMS {math.sqrt(np.mean(r.reshape(-1, 2) ** 2) * 2) * 1e3:.3f} mm"
        )
        return np.column_stack(cols)


@dataclass
class _Uncertainty:
    """σ of the unknowns (the larger of the bootstrap's and the independent one), the
    independent σ, their correlation, the bootstrap's block (frames), the residual's lag-1
    autocorrelation and the tracking noise (m)."""

    sig: np.ndarray
    sig_iid: np.ndarray
    corr: np.ndarray
    block: int
    lag1: float
    noise: float


def _uncertainty(J: np.ndarray, fun: np.ndarray) -> _Uncertainty:
    """σ and correlation of the unknowns at the optimum (Jacobian ``J``, residual ``fun``)."""
    m, n = J.shape
    s2 = float(np.sum(fun**2)) / max(m - n, 1)
    cov_iid = s2 * np.linalg.pinv(J.T @ J)
    sig_iid = np.sqrt(np.clip(np.diag(cov_iid), 0, None))
    res2 = fun.reshape(-1, 2)
    block, lag1 = block_length(res2)
    cov_boot = block_bootstrap_cov(J, res2, block)
    sig = np.maximum(np.sqrt(np.clip(np.diag(cov_boot), 0, None)), sig_iid)
    cov = cov_boot if np.all(np.diag(cov_boot) > 0) else cov_iid
    d = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
    noise = float(np.sqrt(np.mean(np.diff(res2, axis=0) ** 2) / 2.0)) if len(res2) > 2 else 0.0
    return _Uncertainty(sig, sig_iid, cov / np.outer(d, d), block, lag1, noise)


def _fit_warnings(
    names: list[str],
    p0: list[float],
    x: np.ndarray,
    bounds: tuple[np.ndarray, np.ndarray],
    rms_fit: float,
    u: _Uncertainty,
) -> list[str]:
    """What makes the fit at ``x`` (parameters, then the offset) doubtful."""
    warnings = []
    noise, sig, sig_iid, corr = u.noise, u.sig, u.sig_iid, u.corr
    if rms_fit > max(RESIDUAL_NOISE_RATIO * noise, 1e-3):
        warnings.append(
            f"the RMS residual ({rms_fit * 1e3:.2f} mm) is {rms_fit / max(noise, 1e-12):.0f}x the "
            f"tracking noise ({noise * 1e3:.2f} mm): the model misses part of the motion (a "
            "wrong torque record, unmodelled physics or a bad track); the values and σ are not "
            "to be trusted"
        )
    if u.lag1 > 0.9:
        ratio = float(np.max(sig[:-1] / np.maximum(sig_iid[:-1], 1e-300)))
        warnings.append(
            f"the residuals are strongly correlated from frame to frame (lag-1 {u.lag1:.2f}): σ "
            f"from independent residuals would be {ratio:.1f}x too small; the block "
            "bootstrap's σ is reported"
        )
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if abs(corr[i, j]) > WARN_CORRELATION:
                warnings.append(
                    f"{names[i]} and {names[j]} are hard to separate (correlation "
                    f"{corr[i, j]:+.3f}): their ratio is better determined than either"
                )
    if "damping" in names and "mass" in names:
        # M q'' + B q' = tau: scaling mass and damping together by s is the motion of the torque
        # scaled by 1/s, the signature of a scenario whose torque is not the one that ran.
        ratios = [x[names.index(n)] / p0[names.index(n)] for n in ("damping", "mass")]
        if abs(ratios[0] / ratios[1] - 1) < 0.1 and abs(ratios[0] - 1) > 0.1:
            warnings.append(
                f"damping and mass both moved by a factor of about {ratios[0]:.2f}: that is the "
                f"motion of a torque {1 / ratios[0]:.2f}x the scenario's; check that the "
                "scenario's torque is the one the motor ran (a run folder's executed.toml)"
            )
    lower, upper = bounds
    for k, name in enumerate(names):
        if x[k] <= lower[k] * 1.001 or x[k] >= upper[k] * 0.999:
            warnings.append(f"{name} stopped at its bound {x[k]:.4g}: the fit is not trusted")
    return warnings


def identify(
    doc: Mapping[str, Any],
    track: TipTrajectory,
    params: Sequence[str],
    *,
    window_s: tuple[float, float] | None = None,
    threads: int | None = None,
    say: Callable[[str], None] | None = None,
    record_warnings: Sequence[str] = (),
) -> tuple[FitResult, dict[str, Any]]:
    """Fit ``params`` of the scenario document ``doc`` (with its start and torque) to ``track``.

    ``window_s``: the span of simulation time fitted (default ``0`` to the scenario's duration);
    ``record_warnings``: what is known to be wrong with the record (carried into the result's
    warnings). Returns the result and, for plotting, the tracked, initial and fitted paths.
    Raises :class:`IdentificationError` when the unknowns are not separately identifiable."""
    least_squares = _least_squares()
    names, p0 = _starting_values(doc, params)
    t_e, xy_e = _accepted_frames(track)
    lo, hi = window_s if window_s is not None else (0.0, float(doc["sim"]["duration"]))
    model = _Model(doc, names, hi + _MARGIN_S, threads or os.cpu_count() or 1)
    first = model.paths([tuple(p0)])[0]
    off0 = align_start(t_e, xy_e, first[0], first[1])
    sel = (t_e + off0 >= lo) & (t_e + off0 <= hi)
    if sel.sum() < 10:
        raise IdentificationError(
            f"only {int(sel.sum())} tracked frames fall in the fit window {lo:g}-{hi:g} s"
        )
    t_fit, xy_fit = t_e[sel], xy_e[sel]
    objective = _Objective(model, names, t_fit, xy_fit, say or (lambda _msg: None))

    x0 = np.array([*p0, off0])
    scale = np.array([*p0, 0.01])
    lower = np.array([*(0.02 * v for v in p0), -np.inf])
    upper = np.array([*(50.0 * v for v in p0), np.inf])
    unknowns = [*names, "time offset"]
    if len(names) > 1:
        check_identifiable(unknowns, objective.jacobian(x0), scale, "(at the starting values)")
    r0 = objective.residual(x0)
    sol = least_squares(
        objective.residual,
        x0,
        jac=objective.jacobian,
        bounds=(lower, upper),
        x_scale=scale,
        method="trf",
        xtol=1e-10,
        ftol=1e-10,
        gtol=1e-10,
        max_nfev=60,
    )
    J = objective.jacobian(sol.x)
    cond = check_identifiable(unknowns, J, np.abs(sol.x[:-1]).tolist() + [0.01], "at the optimum")
    u = _uncertainty(J, sol.fun)
    rms_fit = _rms(sol.fun)
    warnings = list(record_warnings)
    warnings += _fit_warnings(names, p0, sol.x, (lower, upper), rms_fit, u)
    result = FitResult(
        names=names,
        values=[float(v) for v in sol.x[:-1]],
        sigmas=[float(v) for v in u.sig[:-1]],
        initial=[float(v) for v in p0],
        time_offset_s=float(sol.x[-1]),
        time_offset_sigma_s=float(u.sig[-1]),
        rms_initial_m=_rms(r0),
        rms_m=rms_fit,
        samples=int(t_fit.size),
        window_s=(float(lo), float(hi)),
        evaluations=model.evaluations,
        success=bool(sol.success),
        message=str(sol.message),
        correlation=[[round(float(c), 4) for c in row] for row in u.corr[:-1, :-1]],
        sigmas_independent=[float(v) for v in u.sig_iid[:-1]],
        block_frames=u.block,
        residual_lag1=float(u.lag1),
        noise_m=u.noise,
        condition=cond,
        warnings=warnings,
    )
    fitted = model.paths([tuple(sol.x[:-1])])[0]
    curves = {
        "t_track": t_fit + sol.x[-1],
        "xy_track": xy_fit,
        "xy_initial": _interp(first, t_fit + sol.x[-1]),
        "xy_fitted": _interp(fitted, t_fit + sol.x[-1]),
    }
    return result, curves


def plot_fit(curves: Mapping[str, np.ndarray], result: FitResult, out: Path) -> Path:
    """Tracked, initial-model and fitted-model tip paths, and the tip error over time."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4.5), dpi=110)
    ax, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    tr, ini, fit = curves["xy_track"], curves["xy_initial"], curves["xy_fitted"]
    ax.plot(tr[:, 0], tr[:, 1], ".", ms=3, color="tab:orange", label="tracked")
    ax.plot(ini[:, 0], ini[:, 1], "--", color="grey", label="model, start values")
    ax.plot(fit[:, 0], fit[:, 1], "-", color="black", label="model, fitted")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=8)
    t = curves["t_track"]
    ax2.plot(t, np.hypot(*(ini - tr).T) * 1e3, "--", color="grey", label="start values")
    ax2.plot(t, np.hypot(*(fit - tr).T) * 1e3, "-", color="black", label="fitted")
    ax2.set_xlabel("simulation time [s]")
    ax2.set_ylabel("|tracked − simulated tip| [mm]")
    ax2.legend(fontsize=8)
    ax2.set_title(
        ", ".join(
            f"{n} = {v:.4g}±{s:.1g}"
            for n, v, s in zip(result.names, result.values, result.sigmas, strict=True)
        ),
        fontsize=9,
    )
    fig.tight_layout()
    with atomic_path(out) as tmp:
        fig.savefig(tmp)
    return out


def write_result(result: FitResult, json_path: Path, curves: Mapping[str, np.ndarray]) -> Path:
    """Write the JSON result and its picture (same name, ``.png``); returns the picture path."""
    atomic_write_text(json_path, json.dumps(result.to_dict(), indent=2) + "\n")
    return plot_fit(curves, result, json_path.with_suffix(".png"))


def run_scenario_doc(run_root: Path) -> tuple[dict[str, Any], tuple[float, float], list[str]]:
    """The executed scenario of a run folder's motor step (:mod:`trunkrs.pipeline.executed`:
    the planned scene and start angle with the torque the drive really applied, from
    ``drive.csv``), the fit window (s), and warnings about the record: the record's own and the
    timing warnings the motor step stored in ``run.json`` (late or stalled cycles)."""
    from trunkrs.pipeline.execute import read_plan
    from trunkrs.pipeline.executed import executed_doc
    from trunkrs.pipeline.rundir import RunFolder

    run = RunFolder.open(run_root)
    for step in ("plan", "execute", "track"):
        if not run.is_complete(step):
            raise IdentificationError(
                f"run folder {str(run_root)!r}: step {step!r} is not complete"
            )
    name = run.step_info("plan").get("scenario", "scenario.toml")
    scene = sd.read_doc(run.path(name))
    plan = read_plan(run.path("plan.json"))
    doc, window, warnings = executed_doc(scene, plan, run.path("drive.csv"))
    stored = run.step_info("execute").get("warnings") or []
    warnings = [f"drive timing: {w} (the fit uses the recorded timing)" for w in stored] + warnings
    return doc, window, warnings


__all__ = [
    "PARAMS",
    "FitResult",
    "apply_params",
    "get_param",
    "identify",
    "parse_params",
    "plot_fit",
    "read_identified",
    "run_scenario_doc",
    "write_result",
]
