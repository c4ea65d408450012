//! Rigid contact (`[contact] model = "rigid"`, docs/model.md "Rigid contact"): the limit of the
//! penalty law as its spring and damper grow. An active contact is a unilateral constraint on the
//! gap `g = |q − o| − R = 0` of the link's closest point q, with Coulomb friction on the slip
//! velocity `v_t` of the material point at q. Each contact is in one mode:
//!
//! - **stick**: `g̈ = 0` and `v̇_t = 0`, the force `F_n n + F_t t` with `|F_t| ≤ μ F_n`;
//! - **slip** along `σ = ±1`: `g̈ = 0`, the force `F_n (n − μ σ t)`, σ the sign of `v_t`;
//!
//! and `F_n ≥ 0` in both. The multipliers come from the contact points' inverse inertia
//! (Delassus matrix) `W = J M⁻¹ Jᵀ`, whose columns are O(N) articulated-body solves of unit
//! forces (the factor of M is the one the right-hand side already has), so a step costs
//! O(N m + m³) for m contacts. Drift of the gap and of the sticking slip velocity is held by
//! Baumgarte terms: `g̈ + 2α ġ + α² g = 0`, `v̇_t + β v_t = 0`.
//!
//! Mode changes are events: a release when `F_n` falls below zero, stick → slip when
//! `|F_t| > μ F_n`, slip → stick or reversal when `v_t` changes sign. At an onset the impact is
//! plastic with Coulomb friction: an impulse P (`P_n ≥ 0`) that stops the normal approach and,
//! when `|P_t| ≤ μ P_n` allows it, the slip. Modes after an event, and impulses, are chosen by
//! [`select`], which tries every combination of modes of the (few) contacts involved and takes
//! the first consistent one.
//!
//! This module is the contact problem's algebra and needs nothing of the model: the contact
//! points' kinematics ([`Point`] from `Model::contact_point`, the Jacobian rows
//! `Model::contact_row`) and the assembly of a [`Problem`] from the model (`Problem::build`,
//! `Problem::assemble`, `Problem::project`) are in `model.rs`, whose right-hand side uses them.

use crate::dynamics::contact::{capped_friction, mu_for, Pair, Regime};
use crate::scalar::Scalar;

/// Baumgarte rate of the gap, 1/s (`g̈ + 2α ġ + α² g = 0`). The integrator's Newton matrix
/// includes these terms, so a large rate costs nothing in stability; it bounds the drift of a
/// 1e-6 relative integration error to well below a micrometre.
pub const ALPHA: f64 = 1000.0;
/// Baumgarte rate of a sticking contact's slip velocity, 1/s.
pub const BETA: f64 = 1000.0;
/// A pair comes into contact when its event function exceeds this depth, m: a contact released
/// at zero gap is not re-detected by the roundoff of its gap.
pub const ONSET_DEPTH: f64 = 1e-10;
/// Force slack of the mode tests, N: a mode is left when its force is beyond its bound by more
/// than this, and chosen when within half of it (so that a new mode is not left at once).
pub const FORCE_SLACK: f64 = 1e-9;
/// Below this slip speed, m/s, a contact may be set to stick (or to slip either way).
pub const STICK_SPEED: f64 = 1e-6;
/// Relative diagonal regularisation of the contact problems (see `solve_modes`).
pub const REGULARISATION: f64 = 1e-9;
/// Largest number of contacts in one mode selection (4^m combinations are tried).
pub const MAX_SELECT: usize = 6;

/// The kinematics of one contact point at a state.
#[derive(Debug, Clone, Copy)]
pub struct Point {
    pub pair: Pair,
    /// Arc fraction of the closest point on the link.
    pub s: f64,
    /// The closest point q, m.
    pub q: [f64; 2],
    /// Outward normal and tangent `t = n⊥`.
    pub n: [f64; 2],
    pub t: [f64; 2],
    /// Gap `g = |q − o| − R`, m (negative inside).
    pub gap: f64,
    /// Normal and tangential velocity of the material point at q, m/s.
    pub vn: f64,
    pub vt: f64,
    /// The parts of `g̈` and `v̇_t` that do not depend on θ̈, m/s².
    pub bias: [f64; 2],
}

/// The contact problem at one state: the points and the Delassus matrix `W` (2m × 2m, rows and
/// columns ordered (n, t) per contact; entry ((c, e), (d, f)) = e_c · J_c M⁻¹ J_dᵀ f_d).
#[derive(Debug, Clone, Default)]
pub struct Problem {
    pub points: Vec<Point>,
    /// Unit-force responses, 2m columns of N absolute accelerations each, column-major.
    pub z: Vec<f64>,
    pub w: Vec<f64>,
}

impl Problem {
    /// Add `Σ_c M⁻¹ Jᵀ (F_n n + F_t t)` — the absolute accelerations of contact forces, or the
    /// rate jump of contact impulses — to `out` (length N).
    pub fn add_responses(&self, n: usize, forces: &[[f64; 2]], out: &mut [f64]) {
        for (c, f) in forces.iter().enumerate() {
            for (e, fe) in f.iter().enumerate() {
                if *fe == 0.0 {
                    continue;
                }
                let z = &self.z[(2 * c + e) * n..(2 * c + e + 1) * n];
                for (o, zj) in out.iter_mut().zip(z) {
                    *o += fe * zj;
                }
            }
        }
    }
}

/// The wanted (g̈, v̇_t) of a contact on the constraint (Baumgarte-stabilised, see the module
/// docs); the tangential entry is used only while sticking.
#[inline]
pub fn target(p: &Point) -> [f64; 2] {
    [-2.0 * ALPHA * p.vn - ALPHA * ALPHA * p.gap, -BETA * p.vt]
}

/// A contact's mode in a selection.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Off,
    Stick,
    /// Slip along `+t` (`+1`) or `−t` (`−1`).
    Slip(i8),
}

impl Mode {
    /// The regime of an active contact in this mode (`None` for `Off`).
    pub fn regime(self) -> Option<Regime> {
        match self {
            Mode::Off => None,
            Mode::Stick => Some(Regime {
                normal: true,
                stick: true,
                dir: 0,
            }),
            Mode::Slip(d) => Some(Regime {
                normal: true,
                stick: false,
                dir: d,
            }),
        }
    }

    /// The mode of an active contact's regime.
    pub fn of(r: Regime) -> Mode {
        if r.stick {
            Mode::Stick
        } else {
            Mode::Slip(if r.dir < 0 { -1 } else { 1 })
        }
    }
}

/// Solve the contact problem `W F + a = target` on the modes `modes` (friction `mu`, slip cap
/// `slip_cap` as in `contact::capped_friction`, 0 = off): `a` holds per contact the free (n, t)
/// value (acceleration or velocity), `target` the wanted one. Returns the forces (F_n, F_t) per
/// contact (zero for `Off`) and the resulting (n, t) values, or `None` when the system is
/// singular.
#[allow(clippy::too_many_arguments)]
pub fn solve_modes(
    w: &[f64],
    a: &[[f64; 2]],
    target: &[[f64; 2]],
    modes: &[Mode],
    mu: f64,
    slip_cap: f64,
    forces: &mut Vec<[f64; 2]>,
    values: &mut Vec<[f64; 2]>,
) -> bool {
    let m = modes.len();
    let dim = 2 * m;
    // Unknown k acts on the 2m force components as cols[k] = (component, coefficient) × 2:
    // stick → F_n on e_n and F_t on e_t; slip → F_n on e_n − μ σ e_t.
    // Fixed-size storage: this runs in every right-hand side (at most MAX_SELECT contacts).
    if dim > 2 * MAX_SELECT {
        return false;
    }
    let mut cols = [[(0usize, 0.0f64); 2]; 2 * MAX_SELECT];
    let mut rows = [0usize; 2 * MAX_SELECT];
    let (mut nc, mut nr) = (0, 0);
    let wmax = (0..dim)
        .map(|i| w[i * dim + i].abs())
        .fold(0.0f64, f64::max);
    for (c, &md) in modes.iter().enumerate() {
        match md {
            Mode::Off => {}
            // A contact point that cannot move along t at all (the base link's, whose slip is
            // taken by the base joint) has nothing to stick: its tangential force is zero.
            Mode::Stick if w[(2 * c + 1) * dim + 2 * c + 1] <= 1e-12 * wmax => {
                cols[nc] = [(2 * c, 1.0), (2 * c + 1, 0.0)];
                nc += 1;
                rows[nr] = 2 * c;
                nr += 1;
            }
            Mode::Stick => {
                cols[nc] = [(2 * c, 1.0), (2 * c + 1, 0.0)];
                cols[nc + 1] = [(2 * c + 1, 1.0), (2 * c, 0.0)];
                nc += 2;
                rows[nr] = 2 * c;
                rows[nr + 1] = 2 * c + 1;
                nr += 2;
            }
            Mode::Slip(d) => {
                let mu = mu_for(slip_friction(w, dim, c, mu, slip_cap), f64::from(d));
                let k = if mu > 0.0 { -mu * f64::from(d) } else { 0.0 };
                cols[nc] = [(2 * c, 1.0), (2 * c + 1, k)];
                nc += 1;
                rows[nr] = 2 * c;
                nr += 1;
            }
        }
    }
    let (cols, rows) = (&cols[..nc], &rows[..nr]);
    let k = nr;
    let mut mat = [0.0; 4 * MAX_SELECT * MAX_SELECT];
    let mut rhs = [0.0; 2 * MAX_SELECT];
    for (ri, &r) in rows.iter().enumerate() {
        rhs[ri] = target[r / 2][r % 2] - a[r / 2][r % 2];
        for (ci, col) in cols.iter().enumerate() {
            mat[ri * k + ci] = col
                .iter()
                .map(|&(comp, coef)| coef * w[r * dim + comp])
                .sum();
        }
    }
    // Two contacts at one point (a joint touching the obstacle is the end of one link and the
    // start of the next) give equal rows: the total force is determined, its split is not. A
    // relative regularisation of 1e-9 picks the even split instead of huge cancelling forces;
    // it changes a well-posed solution by about 1e-9 relative.
    let dmax = (0..k).map(|i| mat[i * k + i].abs()).fold(0.0f64, f64::max);
    for i in 0..k {
        mat[i * k + i] += REGULARISATION * dmax;
    }
    if !solve_small(&mut mat[..k * k], &mut rhs[..k], k) {
        return false;
    }
    forces.clear();
    forces.resize(m, [0.0, 0.0]);
    for (ci, col) in cols.iter().enumerate() {
        for &(comp, coef) in col {
            forces[comp / 2][comp % 2] += coef * rhs[ci];
        }
    }
    values.clear();
    for c in 0..m {
        let mut v = a[c];
        for (e, ve) in v.iter_mut().enumerate() {
            let r = 2 * c + e;
            for d in 0..m {
                *ve += w[r * dim + 2 * d] * forces[d][0] + w[r * dim + 2 * d + 1] * forces[d][1];
            }
        }
        values.push(v);
    }
    forces.iter().all(|f| f[0].is_finite() && f[1].is_finite())
}

/// The friction coefficients `[μ₊, μ₋]` of contact `c` of the contact problem `w` (dimension
/// `dim` = 2m) with friction `mu` and slip cap `slip_cap` (`contact::capped_friction`).
#[inline]
pub fn slip_friction(w: &[f64], dim: usize, c: usize, mu: f64, slip_cap: f64) -> [f64; 2] {
    if slip_cap > 0.0 {
        capped_friction(
            mu,
            slip_cap,
            w[2 * c * dim + 2 * c],
            w[2 * c * dim + 2 * c + 1],
        )
    } else {
        [mu, mu]
    }
}

/// Gaussian elimination with partial pivoting, `a` (k × k, row-major) and `b` in place; false
/// when singular. Generic so that the complex Newton systems of Radau IIA can use it.
pub fn solve_small<T: Scalar>(a: &mut [T], b: &mut [T], k: usize) -> bool {
    let mag = |x: T| {
        let (re, im) = x.parts();
        re * re + im * im
    };
    for col in 0..k {
        let piv = (col..k)
            .max_by(|&i, &j| mag(a[i * k + col]).total_cmp(&mag(a[j * k + col])))
            .expect("non-empty range");
        let p = mag(a[piv * k + col]);
        if p.is_nan() || p <= 0.0 {
            return false;
        }
        if piv != col {
            for j in 0..k {
                a.swap(piv * k + j, col * k + j);
            }
            b.swap(piv, col);
        }
        let inv = T::from(1.0) / a[col * k + col];
        for i in col + 1..k {
            let f = a[i * k + col] * inv;
            if mag(f) == 0.0 {
                continue;
            }
            for j in col..k {
                let v = a[col * k + j];
                a[i * k + j] -= f * v;
            }
            let v = b[col];
            b[i] -= f * v;
        }
    }
    for col in (0..k).rev() {
        let mut acc = b[col];
        for j in col + 1..k {
            acc -= a[col * k + j] * b[j];
        }
        b[col] = acc / a[col * k + col];
    }
    true
}
