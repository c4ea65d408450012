"""Independent, deliberately simple NumPy/SciPy reference implementation of the trunkrs model.

Used by the test suite as the oracle the Rust simulator is checked against, and by the benchmarks
as the SciPy ``solve_ivp(method="Radau")`` baseline. Written from the model specification (design
notes §1 and the paper's §3), not from the Rust code. Clarity first: a dense mass matrix solved
with ``np.linalg.solve``, one Python loop over the (few) active contacts, and SciPy's finite
difference Jacobian.

Conventions: N links, absolute angles ``theta_i`` from world +x (CCW), ``u_i = (cos, sin)``,
``u_i_perp = (-sin, cos)``; joints ``p_0 = 0``, ``p_i = p_{i-1} + L_i u_i``; link i carries mass
``m_i`` at ``r_i = p_{i-1} + c_i L_i u_i`` and inertia ``I_i`` about it.

Equations of motion (paper Eq. 4-5, the paper's Eq. 1 rotated to angles from +x): with
``a_ij = L_j`` (j < i), ``c_i L_i`` (j = i), 0 (j > i) we have ``r_i = sum_j a_ij u_j`` and
``A = a^T diag(m) a``. Then ``T = 1/2 sum_jk A_jk cos(theta_j - theta_k) w_j w_k + 1/2 sum I_j
w_j^2`` and Lagrange's equations give

    sum_k [ M_jk theta''_k + A_jk sin(theta_j - theta_k) w_k^2 ] = Q_j,
    M_jk = A_jk cos(theta_j - theta_k) + delta_jk I_j.

Generalised forces ``Q``: base torque on link 1; joint damping ``-dD/dw`` with the dissipation
function of paper Eq. 3 (per-joint ``b_i``, base joint included); joint stiffness ``-dV/dtheta``;
optional in-plane gravity; contact forces mapped with the transposed Jacobian of the contact point
(paper Eq. 6).

Contact ("plastic", docs/model.md): per (link, obstacle) pair a penalty spring-damper along the
normal and a tangential spring-damper on the accumulated material slip ``xi`` with a Coulomb cap
(optionally lowered by the slip cap, ``RefContact.slip_cap``).
The active set only changes at located events (solve_ivp terminal events); the integration is
restarted at each event with the new active set.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

__all__ = [
    "ChatteringError",
    "RefChain",
    "RefContact",
    "RefResult",
    "bias",
    "joint_positions",
    "kinetic_energy",
    "mass_matrix",
    "simulate_ref",
    "spring_energy",
]

#: Chattering guard: more than this many state changes of one pair ... (trunkrs' CHATTER_EVENTS:
#: at mu = 10 a link rolling off a stuck contact touches it for about 1 us every 10-40 us, up to
#: 127 changes per ms on the Fig. 12 motions, and the guard must let that train through)
CHATTER_MAX_CHANGES = 300
#: ... within this much simulated time raises ChatteringError.
CHATTER_WINDOW_S = 1e-3
#: Default cap on the solver step (s): see simulate_ref.
DEFAULT_MAX_STEP = 1e-2


class ChatteringError(RuntimeError):
    """A contact pair switched on/off too often in too short a simulated time (Zeno behaviour)."""


# --------------------------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------------------------


def _per_link(value, n: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name}: expected a scalar or shape ({n},), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: values must be finite, got {arr}")
    return arr


@dataclass
class RefChain:
    """Chain parameters, one entry per link (index 0 = link 1, attached to the base)."""

    lengths: np.ndarray
    masses: np.ndarray
    com_fractions: np.ndarray
    inertias: np.ndarray
    damping: np.ndarray  # b_i of joint i (joint 1 = base joint), N·m·s/rad
    stiffness: np.ndarray  # k_i of joint i, N·m/rad
    rest_angles: np.ndarray  # phi_i: rest value of the relative angle theta_i - theta_{i-1}
    thickness: float = 0.0  # link radius h, added to every obstacle radius

    def __post_init__(self) -> None:
        lengths = np.asarray(self.lengths, dtype=float).reshape(-1)
        n = lengths.size
        if n < 1:
            raise ValueError("a chain needs at least one link")
        self.lengths = _per_link(lengths, n, "lengths")
        self.masses = _per_link(self.masses, n, "masses")
        self.com_fractions = _per_link(self.com_fractions, n, "com_fractions")
        self.inertias = _per_link(self.inertias, n, "inertias")
        self.damping = _per_link(self.damping, n, "damping")
        self.stiffness = _per_link(self.stiffness, n, "stiffness")
        self.rest_angles = _per_link(self.rest_angles, n, "rest_angles")
        self.thickness = float(self.thickness)
        if np.any(self.lengths <= 0):
            raise ValueError(f"lengths must be > 0, got {self.lengths}")
        if np.any(self.masses < 0) or np.any(self.inertias < 0):
            raise ValueError("masses and inertias must be >= 0")
        if np.any(self.com_fractions < 0) or np.any(self.com_fractions > 1):
            raise ValueError(f"com_fractions must be in [0, 1], got {self.com_fractions}")
        if not (math.isfinite(self.thickness) and self.thickness >= 0):
            raise ValueError(f"thickness must be >= 0, got {self.thickness}")

    @property
    def n(self) -> int:
        return int(self.lengths.size)

    @classmethod
    def uniform(
        cls,
        n: int,
        length: float,
        mass: float,
        mass_model: str = "center",
        damping: float = 0.0,
        stiffness: float = 0.0,
    ) -> RefChain:
        """Equal links; ``length`` and ``mass`` are TOTALS, divided equally over the n links."""
        if n < 1:
            raise ValueError(f"n must be >= 1, got {n}")
        seg_l = length / n
        seg_m = mass / n
        if mass_model == "center":
            c, inertia = 0.5, 0.0
        elif mass_model == "tip":
            c, inertia = 1.0, 0.0
        elif mass_model == "rod":
            c, inertia = 0.5, seg_m * seg_l**2 / 12.0
        else:
            raise ValueError(f"mass_model must be center|tip|rod, got {mass_model!r}")
        ones = np.ones(n)
        return cls(
            lengths=seg_l * ones,
            masses=seg_m * ones,
            com_fractions=c * ones,
            inertias=inertia * ones,
            damping=damping * ones,
            stiffness=stiffness * ones,
            rest_angles=np.zeros(n),
        )


@dataclass
class RefContact:
    """Contact law parameters (normal and tangential use the same k and c)."""

    stiffness: float = 5e6  # k, N/m
    damping: float = 5e4  # c, N·s/m
    friction: float = (
        10.0  # mu (trunkrs' default, docs/defaults.md); inf = never slip, 0 = frictionless
    )
    #: Slip cap f (0 = off): the friction coefficient for a slip of sign sigma (that of the
    #: tangential trial force) is min(mu, f W_nn / (sigma W_nt)) where sigma W_nt > 0, W = J M^-1
    #: J^T of the contact point in (n, t), so that W_nn - mu_eff sigma W_nt >= (1 - f) W_nn: no
    #: slip reaches Painleve's case. The stick test uses the same coefficient.
    slip_cap: float = 0.0


@dataclass
class RefResult:
    t: np.ndarray  # (T,)
    theta: np.ndarray  # (T, N)
    omega: np.ndarray  # (T, N)
    tip: np.ndarray  # (T, 2)
    n_contacts: np.ndarray  # (T,) number of active contacts
    events: list = field(default_factory=list)  # (t, link0, obstacle, "onset"|"release", s)
    contact_energy: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (T,)
    nfev: int = 0  # right-hand-side evaluations (including finite-difference Jacobians)
    wall_time_s: float = 0.0


# --------------------------------------------------------------------------------------------
# Kinematics and the Lagrangian terms (paper Eq. 1, 2, 4, 5)
# --------------------------------------------------------------------------------------------


def _a_matrix(chain: RefChain) -> np.ndarray:
    """a_ij (row i = mass of link i, column j = link j): r_i = sum_j a_ij u_j (paper Eq. 1)."""
    n = chain.n
    a = np.tril(np.broadcast_to(chain.lengths, (n, n)), k=-1).copy()
    a[np.arange(n), np.arange(n)] = chain.com_fractions * chain.lengths
    return a


def _big_a_matrix(chain: RefChain) -> np.ndarray:
    """A_jk = sum_i m_i a_ij a_ik."""
    a = _a_matrix(chain)
    return a.T @ (chain.masses[:, None] * a)


def joint_positions(chain: RefChain, theta) -> np.ndarray:
    """Joint positions p_0 .. p_N, shape (N+1, 2); p_0 is the base (origin), p_N the tip."""
    theta = np.asarray(theta, dtype=float)
    steps = chain.lengths[:, None] * np.stack([np.cos(theta), np.sin(theta)], axis=1)
    return np.vstack([np.zeros((1, 2)), np.cumsum(steps, axis=0)])


def mass_matrix(chain: RefChain, theta) -> np.ndarray:
    """M_jk = A_jk cos(theta_j - theta_k) + delta_jk I_j (paper Eq. 5, inertia matrix)."""
    theta = np.asarray(theta, dtype=float)
    diff = theta[:, None] - theta[None, :]
    return _big_a_matrix(chain) * np.cos(diff) + np.diag(chain.inertias)


def bias(chain: RefChain, theta, omega) -> np.ndarray:
    """Velocity terms sum_k A_jk sin(theta_j - theta_k) w_k^2 (paper Eq. 5, the C term)."""
    theta = np.asarray(theta, dtype=float)
    omega = np.asarray(omega, dtype=float)
    diff = theta[:, None] - theta[None, :]
    return (_big_a_matrix(chain) * np.sin(diff)) @ (omega**2)


def kinetic_energy(chain: RefChain, theta, omega) -> float:
    """T = 1/2 w^T M w (paper Eq. 2 plus the rotational inertia of each link)."""
    omega = np.asarray(omega, dtype=float)
    return 0.5 * float(omega @ mass_matrix(chain, theta) @ omega)


def _relative(x: np.ndarray) -> np.ndarray:
    """x_i - x_{i-1} with x_0 = 0 (joint-relative angles or rates)."""
    return np.diff(x, prepend=0.0)


def spring_energy(chain: RefChain, theta) -> float:
    """V = 1/2 sum_i k_i (theta_i - theta_{i-1} - phi_i)^2 with theta_0 = 0."""
    e = _relative(np.asarray(theta, dtype=float)) - chain.rest_angles
    return 0.5 * float(np.sum(chain.stiffness * e**2))


def _joint_generalised(coef: np.ndarray, rel: np.ndarray) -> np.ndarray:
    """d/dx_j of 1/2 sum_i coef_i rel_i^2 with rel_i = x_i - x_{i-1}: f_j - f_{j+1}, f = coef*rel.

    With the dissipation function D of paper Eq. 3 this is dD/dw_j, i.e. B w with the paper's
    tridiagonal B (whose printed last row should read [-b, b])."""
    f = coef * rel
    out = f.copy()
    out[:-1] -= f[1:]
    return out


# --------------------------------------------------------------------------------------------
# Torque profile
# --------------------------------------------------------------------------------------------


def _torque_function(torque):
    if np.ndim(torque) == 0:
        value = float(torque)
        return lambda t: value
    times, values = torque
    times = np.asarray(times, dtype=float)
    values = np.asarray(values, dtype=float)
    if times.ndim != 1 or times.shape != values.shape or times.size < 1:
        raise ValueError("piecewise torque: times and values must be 1-D of equal length >= 1")
    if np.any(np.diff(times) <= 0):
        raise ValueError("piecewise torque: times must be strictly increasing")
    # np.interp holds the end values outside [times[0], times[-1]].
    return lambda t: float(np.interp(t, times, values))


# --------------------------------------------------------------------------------------------
# Contact geometry
# --------------------------------------------------------------------------------------------


def _pair_geometry(chain: RefChain, theta: np.ndarray, obstacles: np.ndarray):
    """For every (link, obstacle) pair: event value g, depth d, clamped arc fraction s.

    g = d for link 1 and min(d, sigma L_i) for links i >= 2 (a touch at the proximal joint of
    link i belongs to link i-1). All arrays have shape (N, K)."""
    p = joint_positions(chain, theta)
    p0 = p[:-1]  # (N, 2) proximal joints
    seg = p[1:] - p0  # (N, 2) = L_i u_i
    centres = obstacles[:, :2]  # (K, 2)
    radius = obstacles[:, 2] + chain.thickness  # (K,)
    w = centres[None, :, :] - p0[:, None, :]  # (N, K, 2)
    sigma = np.einsum("nkd,nd->nk", w, seg) / (chain.lengths[:, None] ** 2)
    s = np.clip(sigma, 0.0, 1.0)
    q = p0[:, None, :] + s[:, :, None] * seg[:, None, :]
    dist = np.linalg.norm(q - centres[None, :, :], axis=2)
    depth = radius[None, :] - dist
    g = depth.copy()
    g[1:] = np.minimum(depth[1:], sigma[1:] * chain.lengths[1:, None])
    return g, depth, s


def _contact_terms(
    chain: RefChain,
    theta: np.ndarray,
    omega: np.ndarray,
    p: np.ndarray,
    obstacle: np.ndarray,
    link: int,
    xi: np.ndarray,
    law: RefContact,
):
    """Generalised force (paper Eq. 6) and slip rate of one active contact.

    Batched over m states: theta, omega (N, m), p (N+1, 2, m), xi (m,); link is 0-based.
    Returns Q (N, m) and xi_dot (m,)."""
    L = chain.lengths
    p0 = p[link]  # (2, m)
    seg = p[link + 1] - p0
    centre = obstacle[:2, None]
    radius = obstacle[2] + chain.thickness
    s = np.clip(np.sum((centre - p0) * seg, axis=0) / L[link] ** 2, 0.0, 1.0)  # (m,)
    rel = p0 + s * seg - centre  # q - o
    dist = np.hypot(rel[0], rel[1])
    depth = radius - dist
    # Degenerate case (centre exactly on the link axis): fall back to the link normal.
    safe = dist > 0.0
    nx = np.where(safe, rel[0] / np.where(safe, dist, 1.0), -np.sin(theta[link]))
    ny = np.where(safe, rel[1] / np.where(safe, dist, 1.0), np.cos(theta[link]))
    tx, ty = -ny, nx  # t = n_perp

    # dq/dtheta_j of the material point at arc fraction s (held fixed), j = 0 .. link.
    k = link + 1
    frac = np.repeat(L[:k, None], s.size, axis=1)
    frac[link] *= s
    jx = -np.sin(theta[:k]) * frac  # (k, m)
    jy = np.cos(theta[:k]) * frac
    vx = np.sum(jx * omega[:k], axis=0)
    vy = np.sum(jy * omega[:k], axis=0)
    v_n = vx * nx + vy * ny
    v_t = vx * tx + vy * ty

    kc, cc, mu = law.stiffness, law.damping, law.friction
    f_n = np.maximum(0.0, kc * depth - cc * v_n)
    mu_eff = mu
    if mu == 0.0:  # frictionless
        f_t = np.zeros_like(f_n)
        xi_dot = np.zeros_like(f_n)
    else:
        trial = kc * xi + cc * v_t
        if math.isinf(mu):  # never slips
            stick = np.ones(trial.shape, dtype=bool)
            cap = np.zeros_like(trial)
        else:
            if law.slip_cap > 0.0:
                mu_eff = _capped_friction(chain, theta, jx, jy, nx, ny, tx, ty, np.sign(trial), law)
            cap = mu_eff * f_n
            stick = np.abs(trial) <= cap
        # stick: F_t = -trial, xi' = v_t. slip: the spring-damper element sits in series with a
        # Coulomb slider and carries exactly the cap, k xi + c xi' = mu F_n sign(trial), which keeps
        # the law passive and xi' continuous at the stick/slip boundary.
        f_t = np.where(stick, -trial, -cap * np.sign(trial))
        relax = (cap * np.sign(trial) - kc * xi) / cc if cc > 0 else np.zeros_like(xi)
        xi_dot = np.where(stick, v_t, relax)
    fx = f_n * nx + f_t * tx
    fy = f_n * ny + f_t * ty
    Q = np.zeros((chain.n, s.size))
    Q[:k] = jx * fx + jy * fy  # paper Eq. 6: tau = J^T F
    return Q, xi_dot


def _capped_friction(chain, theta, jx, jy, nx, ny, tx, ty, sigma, law: RefContact) -> np.ndarray:
    """The Painlevé cap (RefContact.slip_cap): min(mu, f W_nn / (sigma W_nt)) where sigma W_nt > 0,
    else mu, batched over m states. W_ab = a^T J M^-1 J^T b is the contact point's inverse inertia
    in the directions a, b (n or t); sigma is the sign of the tangential trial force (the
    friction force is -mu F_n sigma t)."""
    n, k = chain.n, jx.shape[0]
    diff = (theta[:, None, :] - theta[None, :, :]).transpose(2, 0, 1)  # (m, N, N)
    mass = _big_a_matrix(chain) * np.cos(diff) + np.diag(chain.inertias)
    jn = np.zeros((theta.shape[1], n))
    jt = np.zeros((theta.shape[1], n))
    jn[:, :k] = (jx * nx + jy * ny).T
    jt[:, :k] = (jx * tx + jy * ty).T
    z = np.linalg.solve(mass, np.stack([jn, jt], axis=2))  # (m, N, 2)
    w_nn = np.einsum("mj,mj->m", jn, z[:, :, 0])
    w_nt = np.einsum("mj,mj->m", jn, z[:, :, 1])
    sw = sigma * w_nt
    bound = law.slip_cap * w_nn / np.where(sw > 0.0, sw, 1.0)
    return np.where(sw > 0.0, np.minimum(law.friction, bound), law.friction)


# --------------------------------------------------------------------------------------------
# Right-hand side
# --------------------------------------------------------------------------------------------


class _Model:
    """Precomputed constants and the right-hand side for one active set.

    The right-hand side is written for a batch of states y of shape (dim, m) (solve_ivp's
    ``vectorized=True``), so SciPy's finite-difference Jacobian costs one call instead of dim."""

    def __init__(self, chain, torque_fn, obstacles, law, gravity):
        self.chain = chain
        self.n = chain.n
        self.A = _big_a_matrix(chain)
        self.torque_fn = torque_fn
        self.obstacles = obstacles
        self.law = law
        self.gravity = np.asarray(gravity, dtype=float)
        # Gravity: Q_j += sum_i m_i a_ij g . u_j_perp.
        self.grav_weight = chain.masses @ _a_matrix(chain)
        self.inertia_diag = np.diag(chain.inertias)
        self.has_springs = bool(np.any(chain.stiffness != 0.0))
        self.nfev = 0

    def generalised_forces(self, t, theta, omega, active, xi):
        """Q without the velocity terms (N, m), and the slip rates of the active contacts."""
        ch = self.chain
        m = theta.shape[1]
        Q = np.zeros((self.n, m))
        Q[0] += self.torque_fn(t)
        # -dD/dw with the dissipation function of paper Eq. 3 (theta_dot_0 = 0).
        rel_w = np.diff(omega, axis=0, prepend=0.0)
        Q -= _joint_generalised(ch.damping[:, None], rel_w)
        # -dV/dtheta, V = 1/2 sum k_i (theta_i - theta_{i-1} - phi_i)^2 (theta_0 = 0).
        if self.has_springs:
            rel_th = np.diff(theta, axis=0, prepend=0.0) - ch.rest_angles[:, None]
            Q -= _joint_generalised(ch.stiffness[:, None], rel_th)
        if self.gravity[0] != 0.0 or self.gravity[1] != 0.0:
            Q += self.grav_weight[:, None] * (
                -self.gravity[0] * np.sin(theta) + self.gravity[1] * np.cos(theta)
            )
        xi_dot = np.zeros((len(active), m))
        if active:
            steps = ch.lengths[:, None, None] * np.stack([np.cos(theta), np.sin(theta)], axis=1)
            p = np.concatenate([np.zeros((1, 2, m)), np.cumsum(steps, axis=0)])  # (N+1, 2, m)
            for idx, (link, obs) in enumerate(active):
                Qc, xi_dot[idx] = _contact_terms(
                    ch, theta, omega, p, self.obstacles[obs], link, xi[idx], self.law
                )
                Q += Qc
        return Q, xi_dot

    def rhs(self, t, y, active):
        """y: (dim, m) -> dy/dt (dim, m)."""
        n = self.n
        m = y.shape[1]
        self.nfev += m
        theta, omega, xi = y[:n], y[n : 2 * n], y[2 * n :]
        diff = (theta[:, None, :] - theta[None, :, :]).transpose(2, 0, 1)  # (m, N, N)
        M = self.A * np.cos(diff) + self.inertia_diag
        Q, xi_dot = self.generalised_forces(t, theta, omega, active, xi)
        # paper Eq. 5: M theta'' = Q - C(theta) w^2
        rhs = Q.T - np.einsum("mjk,mk->mj", self.A * np.sin(diff), (omega**2).T)
        alpha = np.linalg.solve(M, rhs[:, :, None])[:, :, 0].T  # (N, m)
        return np.concatenate([omega, alpha, xi_dot])


def _accelerations(chain, theta, omega, torque=0.0, obstacles=(), contact=None, gravity=(0, 0)):
    """theta'' of the free chain or with all pairs currently touching active (xi = 0).

    Helper for the self-tests."""
    obs = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    model = _Model(chain, _torque_function(torque), obs, contact or RefContact(), gravity)
    active = []
    if obs.size:
        g, _, _ = _pair_geometry(chain, np.asarray(theta, dtype=float), obs)
        active = [tuple(map(int, ij)) for ij in np.argwhere(g > 0)]
    y = np.concatenate([theta, omega, np.zeros(len(active))])[:, None]
    return model.rhs(0.0, y, active)[chain.n : 2 * chain.n, 0]


class _ChatterGuard:
    """Raises ChatteringError when one pair changes state too often in a short time."""

    def __init__(self, max_changes=CHATTER_MAX_CHANGES, window=CHATTER_WINDOW_S):
        self.max_changes = max_changes
        self.window = window
        self.history: dict = {}

    def record(self, pair, t):
        times = self.history.setdefault(pair, deque())
        times.append(t)
        while times and times[0] < t - self.window:
            times.popleft()
        if len(times) > self.max_changes:
            raise ChatteringError(
                f"contact (link {pair[0]}, obstacle {pair[1]}) changed state {len(times)} times "
                f"within {self.window:g} s (up to t = {t:.9g} s)"
            )


# --------------------------------------------------------------------------------------------
# Simulation
# --------------------------------------------------------------------------------------------


def simulate_ref(
    chain: RefChain,
    theta0,
    omega0,
    torque,
    obstacles,
    contact: RefContact | None = None,
    gravity=(0.0, 0.0),
    t_end: float = 0.5,
    output_dt: float = 1e-3,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    method: str = "Radau",
    max_step: float | None = None,
) -> RefResult:
    """Integrate the model with solve_ivp, restarting at every located contact event.

    Pairs already touching (g > 0) at t = 0 start active, with an "onset" event at t = 0.

    ``max_step`` (default ``DEFAULT_MAX_STEP`` = 10 ms) caps the solver's step. Events are only
    looked for between step ends, so without a cap a smooth free motion (e.g. a rigid rotation,
    which an implicit method integrates in one huge step) can carry a link through an obstacle
    unseen. At trunk speeds (<= a few m/s) 10 ms is a few cm, less than the obstacle diameters of
    the paper's scenes; pass a smaller value for small obstacles or fast chains."""
    wall0 = time.perf_counter()
    law = contact if contact is not None else RefContact()
    n = chain.n
    theta0 = _per_link(theta0, n, "theta0")
    omega0 = _per_link(omega0, n, "omega0")
    obs = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    n_obs = obs.shape[0]
    if np.any(obs[:, 2] < 0):
        raise ValueError("obstacle radii must be >= 0")
    if not (t_end > 0 and output_dt > 0):
        raise ValueError("t_end and output_dt must be > 0")
    model = _Model(chain, _torque_function(torque), obs, law, gravity)

    # Output grid: 0, dt, 2 dt, ... <= t_end, plus t_end if it is not on the grid.
    n_steps = int(math.floor(t_end / output_dt + 1e-9))
    grid = np.arange(n_steps + 1) * output_dt
    grid = grid[grid <= t_end * (1 + 1e-12)]
    if t_end - grid[-1] > 1e-9 * output_dt:
        grid = np.append(grid, t_end)
    grid[-1] = min(grid[-1], t_end)
    n_out = grid.size
    out_y = np.zeros((n_out, 2 * n))
    out_nc = np.zeros(n_out, dtype=int)
    out_ce = np.zeros(n_out)

    pairs = [(i, k) for i in range(n) for k in range(n_obs)]
    events: list = []
    guard = _ChatterGuard()

    # Active contacts, kept sorted by (link, obstacle): the fixed order of xi in the state.
    active: list = []
    xi = np.zeros(0)
    if n_obs:
        g0, _, s0 = _pair_geometry(chain, theta0, obs)
        for i, k in pairs:
            if g0[i, k] > 0:
                active.append((i, k))
                events.append((0.0, i, k, "onset", float(s0[i, k])))
        xi = np.zeros(len(active))

    # Event functions: one per pair, all evaluated from one cached geometry per (t, y).
    cache = {"key": None, "g": None}

    def pair_g(y):
        theta = y[:n]
        key = theta.tobytes()
        if cache["key"] != key:
            cache["g"] = _pair_geometry(chain, theta, obs)[0]
            cache["key"] = key
        return cache["g"]

    def make_event(i, k, direction):
        def ev(t, y):
            return pair_g(y)[i, k]

        ev.terminal = True
        ev.direction = direction
        return ev

    def sample(sol, lo, hi, include_hi, act):
        mask = (grid >= lo) & ((grid <= hi) if include_hi else (grid < hi))
        if not np.any(mask):
            return
        idx = np.nonzero(mask)[0]
        ys = sol(grid[idx])  # (dim, m)
        out_y[idx] = ys[: 2 * n].T
        out_nc[idx] = len(act)
        for col, j in enumerate(idx):
            energy = 0.0
            if act:
                _, depth, _ = _pair_geometry(chain, ys[:n, col], obs)
                for a_idx, (li, ki) in enumerate(act):
                    energy += 0.5 * law.stiffness * max(depth[li, ki], 0.0) ** 2
                    energy += 0.5 * law.stiffness * ys[2 * n + a_idx, col] ** 2
            out_ce[j] = energy

    t0 = 0.0
    y0 = np.concatenate([theta0, omega0, xi])
    while True:
        act = list(active)
        evs = [make_event(i, k, -1 if (i, k) in act else +1) for (i, k) in pairs]
        sol = solve_ivp(
            lambda t, y, act=act: model.rhs(t, y, act),
            (t0, t_end),
            y0,
            method=method,
            rtol=rtol,
            atol=atol,
            dense_output=True,
            events=evs or None,
            vectorized=True,
            max_step=DEFAULT_MAX_STEP if max_step is None else max_step,
        )
        if sol.status == -1:
            raise RuntimeError(f"solve_ivp failed at t = {sol.t[-1]:.9g}: {sol.message}")
        if sol.status == 0:  # reached t_end
            sample(sol.sol, t0, t_end, True, act)
            break

        # A terminal event: the earliest located event time over all pairs.
        t_ev = min(te[0] for te in sol.t_events if len(te))
        # Restart state: continue the segment's interpolant by the smallest nudge that puts
        # every switched pair strictly on its new side (active <=> g > 0), so the new segment
        # neither re-detects the same crossing nor misses the next one.
        switched = [
            pairs[e] for e, te in enumerate(sol.t_events) if len(te) and te[0] <= t_ev + 1e-15
        ]
        t_r, y_r = t_ev, sol.sol(t_ev)
        for nudge in (0.0, 1e-15, 1e-14, 1e-13, 1e-12, 1e-11, 1e-10):
            t_try = min(t_ev + nudge * max(1.0, t_ev), t_end)
            y_try = sol.sol(t_try)
            g_try = pair_g(y_try)
            if all((g_try[i, k] < 0) if (i, k) in act else (g_try[i, k] > 0) for i, k in switched):
                t_r, y_r = t_try, y_try
                break
        sample(sol.sol, t0, t_r, False, act)

        # New active set; keep xi of persisting contacts, xi = 0 at onset, forget at release.
        _, _, s_r = _pair_geometry(chain, y_r[:n], obs)
        old_xi = dict(zip(act, y_r[2 * n :], strict=True))
        for pair in switched:
            kind = "release" if pair in act else "onset"
            events.append((float(t_ev), pair[0], pair[1], kind, float(s_r[pair])))
            guard.record(pair, t_ev)
        new_active = sorted((set(act) - set(switched)) | (set(switched) - set(act)))
        active = new_active
        xi = np.array([old_xi.get(pair, 0.0) for pair in active])
        y0 = np.concatenate([y_r[: 2 * n], xi])
        t0 = t_r
        if t0 >= t_end:
            sample(sol.sol, t0, t_end, True, act)
            break

    theta = out_y[:, :n]
    omega = out_y[:, n:]
    tip = np.array([joint_positions(chain, th)[-1] for th in theta])
    return RefResult(
        t=grid,
        theta=theta,
        omega=omega,
        tip=tip,
        n_contacts=out_nc,
        events=events,
        contact_energy=out_ce,
        nfev=model.nfev,
        wall_time_s=time.perf_counter() - wall0,
    )
