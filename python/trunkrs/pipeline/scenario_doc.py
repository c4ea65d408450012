"""Scenarios as plain dicts: read, change and re-validate them.

The pipeline changes the start state (per-link angles and rates), the torque profile and physical
parameters (damping, mass, friction) of a scenario. It does so on the scenario's document — the
normalised one from ``Scenario.to_dict()`` — and validates the result through
``Scenario.from_dict``, the file reader of the core, so every change meets the same checks as a
hand-written file."""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from trunkrs import _core
from trunkrs.pipeline.errors import PipelineError
from trunkrs.simulation import toml_text

Doc = dict[str, Any]


def loads_toml(text: str, source: str = "<toml>") -> Doc:
    """Parse TOML text (``tomllib``: Python >= 3.11)."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        raise PipelineError("the pipeline needs Python >= 3.11 (tomllib)") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise PipelineError(f"{source} is not valid TOML: {exc}") from None


def read_doc(path: str | Path) -> Doc:
    """Read and validate a scenario file; return its normalised document (all keys explicit)."""
    p = Path(path)
    if not p.is_file():
        raise PipelineError(f"scenario file {str(p)!r} does not exist")
    return doc_of(_core.Scenario.from_path(p))


def doc_of(scenario: _core.Scenario) -> Doc:
    """The normalised document of a validated scenario (every default written out)."""
    return scenario.to_dict()


def to_scenario(doc: Mapping[str, Any], source: str = "<pipeline>") -> _core.Scenario:
    """Validate a document as a scenario (raises ``ScenarioError`` naming the key)."""
    return _core.Scenario.from_dict(dict(doc), source)


def dumps(doc: Mapping[str, Any], header: str = "") -> str:
    """TOML text of a document, ``header`` as leading comment lines."""
    return toml_text(doc, header)


def n_links(doc: Mapping[str, Any]) -> int:
    """Number of links of the document's chain."""
    chain = doc["chain"]
    if "links" in chain:
        return int(chain["links"])
    return len(chain["link_lengths"])


def with_start_state(doc: Mapping[str, Any], angles: list[float], rates: list[float]) -> Doc:
    """A copy of ``doc`` starting from absolute link angles (rad) and rates (rad/s)."""
    out = copy.deepcopy(dict(doc))
    out["start"] = {"angles": [float(a) for a in angles], "rates": [float(r) for r in rates]}
    return out


def with_torque_profile(
    doc: Mapping[str, Any], times_s: list[float], values_nm: list[float]
) -> Doc:
    """A copy of ``doc`` with a piecewise-linear torque (held at the ends); one knot becomes a
    constant torque."""
    out = copy.deepcopy(dict(doc))
    if len(times_s) == 1:
        out["torque"] = {"kind": "constant", "value": float(values_nm[0])}
    else:
        out["torque"] = {
            "kind": "piecewise",
            "times": [float(t) for t in times_s],
            "values": [float(v) for v in values_nm],
        }
    return out


def simplify_profile(
    times_s: Sequence[float], values: Sequence[float], tol: float
) -> tuple[list[float], list[float]]:
    """Drop knots of a piecewise-linear profile that lie within ``tol`` of the line through
    their kept neighbours (Douglas–Peucker). Every knot dropped is within ``tol`` of the result.

    Why: a drive log has a knot per control cycle, and each kink makes the adaptive integrator
    reject steps; a measured torque that is constant to 1e-4 of its value gains nothing from
    them."""
    t = np.asarray(times_s, float)
    v = np.asarray(values, float)
    keep = np.zeros(len(t), bool)
    keep[[0, -1]] = True
    stack = [(0, len(t) - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        line = v[a] + (v[b] - v[a]) * (t[a + 1 : b] - t[a]) / (t[b] - t[a])
        err = np.abs(v[a + 1 : b] - line)
        k = int(np.argmax(err))
        if err[k] > tol:
            keep[a + 1 + k] = True
            stack += [(a, a + 1 + k), (a + 1 + k, b)]
    return [float(x) for x in t[keep]], [float(x) for x in v[keep]]


def scale_value(value: Any, factor: float) -> Any:
    """``value`` (a number or a list of numbers) times ``factor``."""
    if isinstance(value, list):
        return [float(v) * factor for v in value]
    return float(value) * factor


def first_value(value: Any) -> float:
    """A number, or the first entry of a list of numbers."""
    return float(value[0]) if isinstance(value, list) else float(value)


__all__ = [
    "Doc",
    "doc_of",
    "dumps",
    "first_value",
    "loads_toml",
    "n_links",
    "read_doc",
    "scale_value",
    "simplify_profile",
    "to_scenario",
    "with_start_state",
    "with_torque_profile",
]
