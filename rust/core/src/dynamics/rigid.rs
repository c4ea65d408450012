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

use crate::dynamics::contact::{capped_friction, mu_for, Pair, Regime};
use crate::dynamics::model::{Model, Workspace};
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

/// The contact point of `pair` at rates `omega` (after `model.kinematics(θ)`).
pub fn point(model: &Model, pair: Pair, omega: &[f64], ws: &Workspace) -> Point {
    let i = pair.link;
    let g = model.pair_geometry(pair, ws);
    // Velocity and centripetal acceleration of the link's proximal joint (prefix sums).
    let (mut va, mut aa) = ([0.0; 2], [0.0; 2]);
    for j in 0..i {
        let (l, w) = (model.lengths[j], omega[j]);
        let (s, c) = (ws.sin[j], ws.cos[j]);
        va[0] -= l * w * s;
        va[1] += l * w * c;
        aa[0] -= l * w * w * c;
        aa[1] -= l * w * w * s;
    }
    let (l, w) = (model.lengths[i], omega[i]);
    let u = [ws.cos[i], ws.sin[i]];
    let up = [-u[1], u[0]];
    let sl = g.s * l;
    let v = [va[0] + sl * w * up[0], va[1] + sl * w * up[1]];
    let cent = [aa[0] - sl * w * w * u[0], aa[1] - sl * w * w * u[1]];
    let o = model.obstacles[pair.obstacle];
    let a = ws.joints[i];
    // The closest point moves along the link while it is interior: s = (o − a)·u / L.
    let sdot = if g.s > 0.0 && g.s < 1.0 {
        (-(va[0] * u[0] + va[1] * u[1]) + w * ((o[0] - a[0]) * up[0] + (o[1] - a[1]) * up[1])) / l
    } else {
        0.0
    };
    let qdot = [v[0] + sdot * l * u[0], v[1] + sdot * l * u[1]];
    let rho = o[2] - g.depth;
    let n = g.normal;
    let t = [-n[1], n[0]];
    let qn = qdot[0] * n[0] + qdot[1] * n[1];
    let ndot = if rho > 0.0 {
        [(qdot[0] - qn * n[0]) / rho, (qdot[1] - qn * n[1]) / rho]
    } else {
        [0.0, 0.0]
    };
    let tdot = [-ndot[1], ndot[0]];
    // d/dt v(s(t)) = a(s) + ṡ ∂v/∂s, with ∂v/∂s = L ω u⊥; a(s) = J θ̈ + centripetal part.
    let a0 = [
        cent[0] + sdot * l * w * up[0],
        cent[1] + sdot * l * w * up[1],
    ];
    Point {
        pair,
        s: g.s,
        q: g.q,
        n,
        t,
        gap: -g.depth,
        vn: n[0] * v[0] + n[1] * v[1],
        vt: t[0] * v[0] + t[1] * v[1],
        bias: [
            n[0] * a0[0] + n[1] * a0[1] + ndot[0] * v[0] + ndot[1] * v[1],
            t[0] * a0[0] + t[1] * a0[1] + tdot[0] * v[0] + tdot[1] * v[1],
        ],
    }
}

/// Joint-space generalised forces `out` (length N) of a unit force `f` at point `q` of link
/// `link` (paper Eq. 6), for the kinematics in `ws`.
fn unit_force_torques(
    model: &Model,
    link: usize,
    q: [f64; 2],
    f: [f64; 2],
    ws: &Workspace,
    out: &mut [f64],
) {
    for (j, o) in out.iter_mut().enumerate().take(model.n) {
        *o = if j <= link {
            let p = ws.joints[j];
            (q[0] - p[0]) * f[1] - (q[1] - p[1]) * f[0]
        } else {
            0.0
        };
    }
}

/// `e · (J x)` for the material point at arc fraction `s` of link `link`: the point's velocity
/// (or acceleration, without its centripetal part) along `e` for absolute rates `x`.
#[inline]
pub fn row<T: Scalar>(
    model: &Model,
    link: usize,
    s: f64,
    e: [f64; 2],
    sin: &[f64],
    cos: &[f64],
    x: &[T],
) -> T {
    let mut acc = T::zero();
    for j in 0..=link {
        let l = if j == link {
            s * model.lengths[j]
        } else {
            model.lengths[j]
        };
        // u_j⊥ = (−sin, cos)
        acc += x[j] * (l * (e[1] * cos[j] - e[0] * sin[j]));
    }
    acc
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
    /// Build for `pairs` at state `y` (angles and rates) and time `t`; computes the
    /// unconstrained accelerations into `free` (length N) as a side product.
    pub fn build(
        &mut self,
        model: &Model,
        t: f64,
        y: &[f64],
        pairs: &[Pair],
        ws: &mut Workspace,
        free: &mut [f64],
    ) {
        let n = model.n;
        let mut f = vec![0.0; 2 * n];
        model.rhs(t, &y[..2 * n], &[], &mut f, ws);
        free.copy_from_slice(&f[n..2 * n]);
        self.assemble(model, &y[n..2 * n], pairs, ws, None);
    }

    /// Points, responses and `W` for `pairs` at rates `omega`; needs the kinematics and the mass
    /// factor of the current angles in `ws` (as left by `model.rhs`). `free`, if given, holds
    /// joint-space generalised forces (N) and is replaced by the absolute accelerations they
    /// cause, solved in the same pass as the unit responses.
    pub fn assemble(
        &mut self,
        model: &Model,
        omega: &[f64],
        pairs: &[Pair],
        ws: &mut Workspace,
        free: Option<&mut [f64]>,
    ) {
        let n = model.n;
        let m = pairs.len();
        self.points.clear();
        self.points
            .extend(pairs.iter().map(|&p| point(model, p, omega, ws)));
        // Unit responses M⁻¹ Jᵀ e of every contact direction: joint-space forces, all solved in
        // one pass with the mass-matrix factor of `ws`, then turned into absolute accelerations.
        self.z.clear();
        self.z.resize(2 * m * n, 0.0);
        for c in 0..m {
            let p = self.points[c];
            for (e, dir) in [p.n, p.t].into_iter().enumerate() {
                let col = 2 * c + e;
                unit_force_torques(
                    model,
                    p.pair.link,
                    p.q,
                    dir,
                    ws,
                    &mut self.z[col * n..(col + 1) * n],
                );
            }
        }
        if let Some(f) = &free {
            self.z.extend_from_slice(f);
        }
        ws.factor.solve_many(&mut self.z, n);
        for col in self.z.chunks_mut(n) {
            let mut acc = 0.0;
            for v in col.iter_mut() {
                acc += *v;
                *v = acc;
            }
        }
        if let Some(f) = free {
            f.copy_from_slice(&self.z[2 * m * n..]);
            self.z.truncate(2 * m * n);
        }
        self.w.clear();
        self.w.resize(4 * m * m, 0.0);
        for r in 0..2 * m {
            let p = self.points[r / 2];
            let e = if r % 2 == 0 { p.n } else { p.t };
            for col in 0..2 * m {
                self.w[r * 2 * m + col] = row(
                    model,
                    p.pair.link,
                    p.s,
                    e,
                    &ws.sin,
                    &ws.cos,
                    &self.z[col * n..(col + 1) * n],
                );
            }
        }
    }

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

    /// Normal and tangential components, at every point, of `J x` for absolute rates `x`.
    pub fn project(
        &self,
        model: &Model,
        sin: &[f64],
        cos: &[f64],
        x: &[f64],
        out: &mut Vec<[f64; 2]>,
    ) {
        out.clear();
        for p in &self.points {
            out.push([
                row(model, p.pair.link, p.s, p.n, sin, cos, x),
                row(model, p.pair.link, p.s, p.t, sin, cos, x),
            ]);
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
