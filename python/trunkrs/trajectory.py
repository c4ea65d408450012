"""The simulated trajectory (docs/model.md, "Output formats") as numpy arrays, with its CSV form."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from trunkrs import _core


@dataclass(frozen=True)
class ContactEvent:
    """A located contact onset or release."""

    t: float
    """Time of the event, s."""
    link: int
    """Link index, 0 = base link."""
    s: float
    """Arc fraction of the contact point on the link."""
    obstacle: int
    """Obstacle index in the scenario."""
    kind: str
    """``"onset"`` or ``"release"``."""


@dataclass(repr=False)
class Trajectory:
    """A trajectory sampled every ``output_dt``; SI units throughout.

    Arrays: ``t (T,)`` s, ``theta (T, N)`` rad (absolute, from +x, CCW), ``omega (T, N)`` rad/s,
    ``joints (T, N+1, 2)`` m, ``tip (T, 2)`` m, ``n_contacts (T,)``, ``max_depth (T,)`` m (deepest
    active contact) and ``energy (T,)`` J (kinetic + joint springs + contact springs).
    """

    t: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    tip: np.ndarray
    n_contacts: np.ndarray
    max_depth: np.ndarray
    energy: np.ndarray
    link_lengths: np.ndarray
    events: list[ContactEvent] = field(default_factory=list)
    stats: dict[str, float] = field(default_factory=dict)

    @classmethod
    def from_core(cls, d: dict[str, Any], link_lengths: np.ndarray) -> Trajectory:
        """Wrap the dict returned by ``trunkrs._core.simulate``."""
        return cls(
            t=d["t"],
            theta=d["theta"],
            omega=d["omega"],
            tip=d["tip"],
            n_contacts=d["n_contacts"],
            max_depth=d["max_depth"],
            energy=d["energy"],
            link_lengths=np.asarray(link_lengths, dtype=float),
            events=[ContactEvent(*e) for e in d["events"]],
            stats=dict(d["stats"]),
        )

    def contact_summary(self) -> str:
        """The contact part of the ``simulate`` summary line: ``"contact 0.197 s, stuck 99.9 %"``
        (the share of the contact time, s, in which every active contact sticks, from
        ``stats["time_stuck_s"]`` and ``stats["time_slip_s"]``), or ``"no contact"``. The Rust
        ``trunk-plan simulate`` prints the same text."""
        stuck = float(self.stats.get("time_stuck_s", 0.0))
        contact = stuck + float(self.stats.get("time_slip_s", 0.0))
        if contact <= 0.0:
            return "no contact"
        return f"contact {contact:.3f} s, stuck {100.0 * stuck / contact:.1f} %"

    def graze_summary(self) -> str:
        """The grazing part of the ``simulate`` summary line, ``""`` when there was none:
        ``"grazing at t = 0.367 s: clearance 74 nm, result sensitive"`` (a link passed an obstacle
        closer than the error control resolves), or ``"... touched for 4.5 µs, ..."`` (a contact
        shorter than 0.1 ms); from ``stats["grazes"]``, ``graze_t_s``, ``graze_clearance_m`` and
        ``graze_touch_s``. The Rust ``trunk-plan simulate`` prints the same text."""
        s = self.stats
        count = int(s.get("grazes", 0))
        if count == 0:
            return ""
        if s["graze_touch_s"] > 0.0:
            what = f"touched for {s['graze_touch_s'] * 1e6:.1f} µs"
        else:
            what = f"clearance {s['graze_clearance_m'] * 1e9:.0f} nm"
        more = f" (closest of {count})" if count > 1 else ""
        return f"grazing at t = {s['graze_t_s']:.3f} s: {what}, result sensitive{more}"

    @property
    def n_links(self) -> int:
        """Number of links N."""
        return int(self.theta.shape[1])

    @property
    def joints(self) -> np.ndarray:
        """Joint positions ``(T, N+1, 2)`` in metres; joint 0 is the base at the origin (the
        simulator's own kinematics, :func:`trunkrs._core.joint_positions`)."""
        return _core.joint_positions(
            np.ascontiguousarray(self.link_lengths, dtype=float),
            np.ascontiguousarray(self.theta, dtype=float),
        )

    def to_csv(self, path: str | Path | None = None) -> str:
        """The trajectory CSV (``t,theta_1..,omega_1..,tip_x,tip_y,n_contacts``; docs/model.md);
        written atomically to ``path`` when given. Identical, byte for byte, to what
        ``trunk-plan simulate`` writes."""
        from trunkrs import _core

        text = _core.trajectory_csv(
            np.ascontiguousarray(self.t, dtype=float),
            np.ascontiguousarray(self.theta, dtype=float),
            np.ascontiguousarray(self.omega, dtype=float),
            np.ascontiguousarray(self.tip, dtype=float),
            np.ascontiguousarray(self.n_contacts, dtype=np.int64),
        )
        if path is not None:
            from trunkrs.outputs import write_text

            Path(path).parent.mkdir(parents=True, exist_ok=True)
            write_text(path, text)
        return text

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def __repr__(self) -> str:
        if len(self) == 0:
            return f"Trajectory(n_links={self.n_links}, empty)"
        tip = self.tip[-1]
        onsets = sum(1 for e in self.events if e.kind == "onset")
        return (
            f"Trajectory(n_links={self.n_links}, samples={len(self)}, "
            f"t=[{self.t[0]:g}, {self.t[-1]:g}] s, final tip=({tip[0]:.4f}, {tip[1]:.4f}) m, "
            f"contact onsets={onsets})"
        )
