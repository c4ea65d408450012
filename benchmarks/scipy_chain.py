"""The fair SciPy baseline: what a competent NumPy/SciPy user writes for the free N-link chain.

Model (paper Eqs. 1–5, docs/model.md): an N-link planar chain, absolute angles θ_j from +x, a
point mass m_i at fraction c_i of link i, no gravity. The position of mass i is
r_i = Σ_j a_ij e(θ_j) with a_ij = L_j for j < i, c_i L_i for j = i and 0 for j > i, so

    M_jk = A_jk cos(θ_j − θ_k),   bias_j = Σ_k A_jk sin(θ_j − θ_k) θ̇_k²,   A = aᵀ diag(m) a,

and M θ̈ + bias = Q. The joint torques τ_j = −b_j (θ̇_j − θ̇_{j−1}) (θ̇_0 = 0, Eq. 3, the base joint
included) plus the base torque on joint 1 give Q_j = τ_j − τ_{j+1} in absolute coordinates.

The right-hand side is vectorised over columns (``solve_ivp(..., vectorized=True)``), so SciPy's
finite-difference Jacobian costs one call, and θ̈ comes from one batched ``np.linalg.solve``.
This file is deliberately not ``tests/reference_model.py``: that one is a slow, loop-based test
oracle with contact, and timing it would flatter trunkrs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp


@dataclass(frozen=True)
class FreeChain:
    """A free chain: link lengths ``lengths`` (m), masses ``masses`` (kg) at fractions ``com``
    of each link, joint damping ``damping`` (N·m·s/rad, base joint first), base torque (N·m)."""

    lengths: np.ndarray
    masses: np.ndarray
    com: np.ndarray
    damping: np.ndarray
    torque: float

    @staticmethod
    def uniform(
        n: int, length: float, mass: float, damping: float, torque: float, com: float = 0.5
    ) -> FreeChain:
        """N equal links of total length ``length`` m and total mass ``mass`` kg."""
        return FreeChain(
            np.full(n, length / n),
            np.full(n, mass / n),
            np.full(n, com),
            np.full(n, damping),
            torque,
        )

    @property
    def n(self) -> int:
        """Number of links."""
        return len(self.lengths)

    def coupling(self) -> np.ndarray:
        """A_jk = Σ_i m_i a_ij a_ik, kg·m² (N × N)."""
        n = self.n
        a = np.tril(np.broadcast_to(self.lengths, (n, n)), -1) + np.diag(self.com * self.lengths)
        return a.T @ (self.masses[:, None] * a)


def make_rhs(chain: FreeChain):
    """The right-hand side f(t, y) for y = [θ, θ̇], accepting y of shape (2N,) or (2N, k)."""
    n = chain.n
    A = chain.coupling()
    b = chain.damping
    tau0 = chain.torque

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        y2 = y.reshape(2 * n, -1)
        th, om = y2[:n].T, y2[n:].T  # (k, N)
        d = th[:, :, None] - th[:, None, :]  # θ_j − θ_k, (k, N, N)
        M = A * np.cos(d)
        bias = np.einsum("kij,kj->ki", A * np.sin(d), om * om)
        rel = np.diff(om, axis=1, prepend=0.0)
        tau = -b * rel
        tau[:, 0] += tau0
        Q = tau - np.concatenate([tau[:, 1:], np.zeros((tau.shape[0], 1))], axis=1)
        acc = np.linalg.solve(M, (Q - bias)[:, :, None])[:, :, 0]
        out = np.concatenate([om, acc], axis=1).T
        return out.reshape(y.shape)

    return rhs


def tip_path(chain: FreeChain, theta: np.ndarray) -> np.ndarray:
    """Tip positions (T, 2), m, of angle rows ``theta`` (T, N)."""
    return np.stack(
        [np.cos(theta) @ chain.lengths, np.sin(theta) @ chain.lengths],
        axis=1,
    )


@dataclass(frozen=True)
class ScipyRun:
    """One solve_ivp run: tip path (T, 2) m and SciPy's counters."""

    tip: np.ndarray
    nfev: int
    njev: int
    nlu: int
    success: bool


def simulate_scipy(
    chain: FreeChain,
    angle: float,
    duration: float,
    output_dt: float,
    rtol: float,
    atol: float,
    method: str = "Radau",
) -> ScipyRun:
    """Integrate the straight chain at rest at ``angle`` rad for ``duration`` s; tip sampled
    every ``output_dt`` s (the same grid as trunkrs' output)."""
    n = chain.n
    y0 = np.concatenate([np.full(n, angle), np.zeros(n)])
    samples = int(np.floor(duration / output_dt + 1e-9)) + 1
    t_eval = np.arange(samples) * output_dt
    sol = solve_ivp(
        make_rhs(chain),
        (0.0, duration),
        y0,
        method=method,
        t_eval=t_eval,
        rtol=rtol,
        atol=atol,
        vectorized=True,
    )
    return ScipyRun(tip_path(chain, sol.y[:n].T), sol.nfev, sol.njev, sol.nlu, bool(sol.success))
