//! The linear systems of the implicit integrator, `(λ I − J) x = r`, solved in O(N) without
//! forming J. Derivation (y = [θ, ω, ξ], J approximated by its stiff parts):
//!   θ̇ = ω;  M ω̇ = Q(θ, ω, ξ) − bias;  ξ̇_c = t_cᵀ J_c ω (sticking contacts).
//! Eliminating x_θ = (r_θ + x_ω)/λ and x_ξ = (r_ξ + T x_ω)/λ gives
//!   [M + (B + Σ J_cᵀ C_c J_c)/λ + (K + Σ J_cᵀ K_c J_c)/λ²] x_ω
//!       = M (r_ω/λ + a_θ r_θ/λ²) + Q_ξ r_ξ/λ²,
//! where `a_θ r_θ`, the θ-derivative of the acceleration along r_θ, is taken exactly (to finite-
//! difference accuracy) by one extra right-hand-side evaluation: with the paper's contact damper
//! c = 5e4 N·s/m on gram-scale links, the rotation of the contact Jacobian times c·v is far too large
//! to neglect, while its part acting on x_ω is O(ω/λ) relative to the damper term kept in H.
//! where B, K are the joint damping/stiffness (diagonal in joint space: "armature") and C_c, K_c the
//! contact damper/spring tensors (point "masses" at the contact point q). The neglected parts —
//! velocity-product terms and the rotation of contact normals — are small against 1/h; Radau's
//! simplified Newton iteration converges to the exact collocation solution regardless, only the
//! iteration count depends on this approximation.

use crate::dynamics::aba::{joint_axis, AbaFactor, Inertia3};
use crate::dynamics::contact::Active;
use crate::dynamics::model::{Model, Workspace};
use crate::scalar::Scalar;

/// What the Newton matrix needs about one active contact, frozen at the Jacobian state.
#[derive(Debug, Clone, Copy)]
struct JacContact {
    link: usize,
    s: f64,
    q: [f64; 2],
    n: [f64; 2],
    t: [f64; 2],
    normal_active: bool,
    sticking: bool,
    /// Sign of the tangential trial force k ξ + c v_t (the direction friction opposes).
    slip_sign: f64,
    /// The friction coefficient for that sign (μ, or the slip cap's, `Model::contact_friction`).
    friction: f64,
}

/// Reusable buffers of one factorisation and solve (generic over the number type), so that the
/// hot loop allocates nothing once they have grown to the problem size.
#[derive(Debug, Clone)]
pub struct Scratch<T: Scalar> {
    bodies: Vec<Inertia3<T>>,
    armature: Vec<T>,
    axes: Vec<[f64; 3]>,
    force: Vec<[T; 2]>,
    moment: Vec<T>,
    tau: Vec<T>,
    v: Vec<T>,
    jv: Vec<[T; 2]>,
    re: Vec<f64>,
    im: Vec<f64>,
    dre: Vec<f64>,
    dim: Vec<f64>,
    yp: Vec<f64>,
    fp: Vec<f64>,
    /// Rigid contact: constraint rows of the right side, unit responses, Schur system.
    rg_r: Vec<T>,
    rz: Vec<T>,
    rs: Vec<T>,
    rs_work: Vec<T>,
    rb: Vec<T>,
    /// `rz` and `rs` hold the responses of the factor last made by `factor_into`.
    rz_ready: bool,
}

impl<T: Scalar> Default for Scratch<T> {
    fn default() -> Self {
        Scratch {
            bodies: Vec::new(),
            armature: Vec::new(),
            axes: Vec::new(),
            force: Vec::new(),
            moment: Vec::new(),
            tau: Vec::new(),
            v: Vec::new(),
            jv: Vec::new(),
            re: Vec::new(),
            im: Vec::new(),
            dre: Vec::new(),
            dim: Vec::new(),
            yp: Vec::new(),
            fp: Vec::new(),
            rg_r: Vec::new(),
            rz: Vec::new(),
            rs: Vec::new(),
            rs_work: Vec::new(),
            rb: Vec::new(),
            rz_ready: false,
        }
    }
}

/// A frozen approximation of the Jacobian at one state (re-used over stages and steps).
#[derive(Debug, Clone, Default)]
pub struct Jacobian {
    n: usize,
    /// The state and its right-hand side, for the directional derivative a_θ r_θ.
    y: Vec<f64>,
    f: Vec<f64>,
    active: Vec<Active>,
    sin: Vec<f64>,
    cos: Vec<f64>,
    joints: Vec<[f64; 2]>,
    mass_points: Vec<[f64; 2]>,
    contacts: Vec<JacContact>,
    /// Rigid contacts: (contact, row direction, force direction, normal row?) per multiplier.
    rigid_rows: Vec<(usize, [f64; 2], [f64; 2], bool)>,
}

impl Jacobian {
    /// Snapshot at state `y` with active set `active`.
    pub fn at(model: &Model, y: &[f64], active: &[Active], ws: &mut Workspace) -> Jacobian {
        let mut f = vec![0.0; y.len()];
        model.rhs(0.0, y, active, &mut f, ws);
        Jacobian::at_with_rhs(model, y, f, active, ws)
    }

    /// Snapshot at state `y` whose right-hand side `f` (at any time: the torque does not depend on
    /// the state) is already known.
    pub fn at_with_rhs(
        model: &Model,
        y: &[f64],
        f: Vec<f64>,
        active: &[Active],
        ws: &mut Workspace,
    ) -> Jacobian {
        let mut j = Jacobian::default();
        j.update(model, y, &f, active, ws);
        j
    }

    /// Re-take the snapshot at `y` (right-hand side `f`) in place, re-using the buffers.
    pub fn update(
        &mut self,
        model: &Model,
        y: &[f64],
        f: &[f64],
        active: &[Active],
        ws: &mut Workspace,
    ) {
        model.kinematics(&y[..model.n], ws);
        self.update_after_rhs(model, y, f, active, ws);
    }

    /// [`Jacobian::update`] when `ws` already holds the kinematics of `y`, as it does right after
    /// `model.rhs(t, y, ..)` (saves the sines and cosines of every angle).
    pub fn update_after_rhs(
        &mut self,
        model: &Model,
        y: &[f64],
        f: &[f64],
        active: &[Active],
        ws: &mut Workspace,
    ) {
        let n = model.n;
        self.n = n;
        self.mass_points.clear();
        self.mass_points
            .extend((0..n).map(|i| model.mass_point(i, ws)));
        self.contacts.clear();
        for (c, a) in active.iter().enumerate() {
            // The regime is the frozen one the right-hand side uses: the Jacobian is exact for it.
            let xi = y[2 * n + c];
            let (g, _, _, v) = model.switching(a.pair, y, xi, ws);
            let tt = [-g.normal[1], g.normal[0]];
            let vt = v[0] * tt[0] + v[1] * tt[1];
            let trial_t = model.law.stiffness * xi + model.law.damping * vt;
            let regime = if a.live {
                model.regime_at(a.pair, &g, v, xi, ws)
            } else {
                a.regime
            };
            let slip_sign = if model.law.rigid() {
                f64::from(regime.dir)
            } else {
                trial_t.signum()
            };
            let friction = if model.slip_capped() && !regime.stick {
                let mu = model.contact_friction(a.pair, &g, ws);
                crate::dynamics::contact::mu_for(mu, slip_sign)
            } else {
                model.law.friction
            };
            self.contacts.push(JacContact {
                link: a.pair.link,
                s: g.s,
                q: g.q,
                n: g.normal,
                t: tt,
                normal_active: regime.normal,
                sticking: regime.stick && model.law.friction > 0.0,
                slip_sign,
                friction,
            });
        }
        self.rigid_rows.clear();
        if model.law.rigid() {
            for (ci, c) in self.contacts.iter().enumerate() {
                if c.sticking {
                    self.rigid_rows.push((ci, c.n, c.n, true));
                    self.rigid_rows.push((ci, c.t, c.t, false));
                } else {
                    let k = c.friction * c.slip_sign;
                    let k = if k.is_finite() { k } else { 0.0 };
                    let f = [c.n[0] - k * c.t[0], c.n[1] - k * c.t[1]];
                    self.rigid_rows.push((ci, c.n, f, true));
                }
            }
        }
        copy_into(&mut self.y, y);
        copy_into(&mut self.f, f);
        copy_into(&mut self.active, active);
        copy_into(&mut self.sin, &ws.sin);
        copy_into(&mut self.cos, &ws.cos);
        copy_into(&mut self.joints, &ws.joints);
    }

    /// Factor `λ I − J` for a (real or complex) shift λ.
    pub fn factor<T: Scalar>(&self, model: &Model, lambda: T) -> AbaFactor<T> {
        let mut f = AbaFactor::new();
        self.factor_into(model, lambda, &mut f, &mut Scratch::default());
        f
    }

    /// Factor `λ I − J` into `f`, re-using its storage and that of `sc`.
    pub fn factor_into<T: Scalar>(
        &self,
        model: &Model,
        lambda: T,
        f: &mut AbaFactor<T>,
        sc: &mut Scratch<T>,
    ) {
        let n = self.n;
        let inv = T::from(1.0) / lambda;
        let inv2 = inv * inv;
        sc.bodies.clear();
        sc.armature.clear();
        sc.axes.clear();
        for i in 0..n {
            let mut b = Inertia3::<T>::zero();
            let m = T::from(model.masses[i]);
            b.add_point(self.mass_points[i], m, T::zero(), m);
            b.add_rotational(T::from(model.inertias[i]));
            sc.bodies.push(b);
            sc.armature
                .push(inv * model.damping[i] + inv2 * model.stiffness[i]);
            sc.axes.push(joint_axis(self.joints[i]));
        }
        let w = inv * model.law.damping + inv2 * model.law.stiffness;
        // Rigid contacts enter the solve as constraints (see `rigid_correction`), not here.
        let penalty_contacts = if model.law.rigid() {
            &self.contacts[..0]
        } else {
            &self.contacts[..]
        };
        for c in penalty_contacts {
            let (n, t) = (c.n, c.t);
            if c.normal_active {
                // Normal: F = F_n (n − μ σ t) with F_n = k d − c v_n; the friction part only while
                // slipping (σ = sign of the tangential trial force), making W non-symmetric.
                let (fx, fy) = if c.sticking || model.law.friction == 0.0 {
                    (n[0], n[1])
                } else {
                    let m = c.friction * c.slip_sign;
                    (n[0] - m * t[0], n[1] - m * t[1])
                };
                sc.bodies[c.link].add_point_general(
                    c.q,
                    w * (fx * n[0]),
                    w * (fx * n[1]),
                    w * (fy * n[0]),
                    w * (fy * n[1]),
                );
            }
            if c.sticking {
                sc.bodies[c.link].add_point(
                    c.q,
                    w * (t[0] * t[0]),
                    w * (t[0] * t[1]),
                    w * (t[1] * t[1]),
                );
            }
        }
        f.factor(&sc.bodies, &sc.armature, &sc.axes);
        sc.rz_ready = false;
        if !self.rigid_rows.is_empty() {
            self.rigid_responses(model, f, sc);
            sc.rz_ready = true;
        }
    }

    #[inline]
    fn point_rate<T: Scalar>(
        &self,
        model: &Model,
        link: usize,
        s: f64,
        rates: &[T],
        jv: &[[T; 2]],
    ) -> [T; 2] {
        let f = rates[link] * (s * model.lengths[link]);
        [
            jv[link][0] - f * self.sin[link],
            jv[link][1] + f * self.cos[link],
        ]
    }

    /// The joint rates `out[j]` (j = 0..=n) of absolute link rates `rates`, by prefix sums.
    fn joint_rates_into<T: Scalar>(&self, model: &Model, rates: &[T], out: &mut Vec<[T; 2]>) {
        self.joint_rates_upto(model, rates, self.n, out);
    }

    /// [`Jacobian::joint_rates_into`] for the joints `0..=upto` only (the same sums in the same
    /// order, so the same bits).
    fn joint_rates_upto<T: Scalar>(
        &self,
        model: &Model,
        rates: &[T],
        upto: usize,
        out: &mut Vec<[T; 2]>,
    ) {
        let (rates, len) = (&rates[..upto], &model.lengths[..upto]);
        let (sin, cos) = (&self.sin[..upto], &self.cos[..upto]);
        out.clear();
        let mut v = [T::zero(), T::zero()];
        out.push(v);
        for i in 0..upto {
            let f = rates[i] * len[i];
            v = [v[0] - f * sin[i], v[1] + f * cos[i]];
            out.push(v);
        }
    }

    /// Directional θ-derivative of the accelerations and slip rates along a real direction `v`
    /// (forward difference of the right-hand side): `out[..n] = a_θ v`, `out[n..] = ξ̇_θ v`.
    fn theta_derivative(
        &self,
        model: &Model,
        v: &[f64],
        ws: &mut Workspace,
        yp: &mut Vec<f64>,
        fp: &mut Vec<f64>,
        out: &mut [f64],
    ) {
        let n = self.n;
        let vmax = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if vmax == 0.0 {
            out.iter_mut().for_each(|o| *o = 0.0);
            return;
        }
        let tmax = self.y[..n].iter().fold(1.0f64, |m, x| m.max(x.abs()));
        let eps = 1e-7 * tmax / vmax;
        copy_into(yp, &self.y);
        for i in 0..n {
            yp[i] += eps * v[i];
        }
        fp.clear();
        fp.resize(yp.len(), 0.0);
        model.rhs(0.0, yp, &self.active, fp, ws);
        for (i, o) in out.iter_mut().enumerate() {
            *o = (fp[n + i] - self.f[n + i]) / eps;
        }
    }

    /// Solve `(λ I − J) x = r` in place, with `fac` = `self.factor(model, λ)` (allocates its
    /// buffers; the steppers' hot loops use [`Jacobian::solve_with`]).
    pub fn solve<T: Scalar>(
        &self,
        model: &Model,
        lambda: T,
        fac: &AbaFactor<T>,
        r: &mut [T],
        ws: &mut Workspace,
    ) {
        self.solve_with(model, lambda, fac, r, ws, &mut Scratch::default())
    }

    /// Solve `(λ I − J) x = r` in place with caller-owned buffers. When `r_θ = 0` (true after the
    /// first Newton iteration of an SDIRK stage, whose θ rows are linear) the finite-difference
    /// θ-derivative, one right-hand side, is skipped.
    pub fn solve_with<T: Scalar>(
        &self,
        model: &Model,
        lambda: T,
        fac: &AbaFactor<T>,
        r: &mut [T],
        ws: &mut Workspace,
        sc: &mut Scratch<T>,
    ) {
        let n = self.n;
        let (r_theta, rest) = r.split_at_mut(n);
        let (r_omega, r_xi) = rest.split_at_mut(n);
        let zero2 = [T::zero(), T::zero()];
        sc.force.clear();
        sc.force.resize(n, zero2);
        sc.moment.clear();
        sc.moment.resize(n, T::zero());
        sc.tau.clear();
        sc.tau.resize(n, T::zero());
        let rigid = !self.rigid_rows.is_empty();
        if rigid {
            self.rigid_rows_of_rhs(model, lambda, r_theta, r_omega, sc);
        }
        self.rates_with_theta_coupling(model, lambda, r_theta, r_omega, r_xi, ws, sc);
        let mut jv = std::mem::take(&mut sc.jv);
        self.inertia_and_spring_forces(model, lambda, r_xi, rigid, &mut jv, sc);
        self.joint_space_solve(lambda, fac, r_theta, r_omega, sc);
        if rigid {
            self.rigid_correction(model, lambda, fac, r_theta, r_omega, sc);
            let inv = T::from(1.0) / lambda;
            for x in r_xi.iter_mut() {
                *x *= inv; // ξ̇ = 0 in the rigid model
            }
        } else if !self.contacts.is_empty() {
            self.slip_rows(model, lambda, r_omega, r_xi, &mut jv);
        }
        sc.jv = jv;
    }

    /// `v = r_ω/λ + a_θ r_θ/λ²` into `sc.v`, and the slip-rate derivative `ξ̇_θ r_θ / λ` added to
    /// `r_ξ` (finite differences, real and imaginary parts separately; skipped when `r_θ = 0`).
    #[allow(clippy::too_many_arguments)]
    fn rates_with_theta_coupling<T: Scalar>(
        &self,
        model: &Model,
        lambda: T,
        r_theta: &[T],
        r_omega: &[T],
        r_xi: &mut [T],
        ws: &mut Workspace,
        sc: &mut Scratch<T>,
    ) {
        let n = self.n;
        let m = self.contacts.len();
        let inv = T::from(1.0) / lambda;
        let inv2 = inv * inv;
        sc.v.clear();
        sc.v.extend(r_omega.iter().map(|&x| x * inv));
        let theta_zero = r_theta.iter().all(|x| {
            let (a, b) = x.parts();
            a == 0.0 && b == 0.0
        });
        if theta_zero {
            return;
        }
        sc.re.clear();
        sc.re.extend(r_theta.iter().map(|x| x.parts().0));
        sc.im.clear();
        sc.im.extend(r_theta.iter().map(|x| x.parts().1));
        sc.dre.clear();
        sc.dre.resize(n + m, 0.0);
        sc.dim.clear();
        sc.dim.resize(n + m, 0.0);
        self.theta_derivative(model, &sc.re, ws, &mut sc.yp, &mut sc.fp, &mut sc.dre);
        if sc.im.iter().any(|&x| x != 0.0) {
            self.theta_derivative(model, &sc.im, ws, &mut sc.yp, &mut sc.fp, &mut sc.dim);
        }
        for i in 0..n {
            sc.v[i] += T::from_parts(sc.dre[i], sc.dim[i]) * inv2;
        }
        for c in 0..m {
            // r_ξ + ξ̇_θ r_θ / λ enters like r_ξ (its x_ω part is O(ω/λ) and dropped).
            r_xi[c] += T::from_parts(sc.dre[n + c], sc.dim[n + c]) * inv;
        }
    }

    /// The forces and moments on the links of `M v` (momenta of the mass points for rates
    /// `sc.v`, plus rotational inertia) and of `Q_ξ r_ξ/λ²` (the tangential springs of sticking
    /// penalty contacts), into `sc.force` and `sc.moment`; `jv` is scratch for joint rates.
    fn inertia_and_spring_forces<T: Scalar>(
        &self,
        model: &Model,
        lambda: T,
        r_xi: &[T],
        rigid: bool,
        jv: &mut Vec<[T; 2]>,
        sc: &mut Scratch<T>,
    ) {
        let n = self.n;
        let inv = T::from(1.0) / lambda;
        let inv2 = inv * inv;
        self.joint_rates_into(model, &sc.v, jv);
        // The point rates of `point_rate` at the centres of mass, on slices of length n (no
        // bounds checks in the loop; the same operations, so the same bits).
        let (v, jv_n) = (&sc.v[..n], &jv[..n]);
        let (len, com) = (&model.lengths[..n], &model.com[..n]);
        let (masses, inertias) = (&model.masses[..n], &model.inertias[..n]);
        let (sin, cos, points) = (&self.sin[..n], &self.cos[..n], &self.mass_points[..n]);
        let (force, moment) = (&mut sc.force[..n], &mut sc.moment[..n]);
        for i in 0..n {
            let fr = v[i] * (com[i] * len[i]);
            let p = [jv_n[i][0] - fr * sin[i], jv_n[i][1] + fr * cos[i]];
            let mi = masses[i];
            let f = [p[0] * mi, p[1] * mi];
            let x = points[i];
            force[i][0] += f[0];
            force[i][1] += f[1];
            moment[i] += f[1] * x[0] - f[0] * x[1] + v[i] * inertias[i];
        }
        let k = model.law.stiffness;
        for (ci, c) in self.contacts.iter().enumerate() {
            if c.sticking && !rigid {
                let f = [
                    r_xi[ci] * (-k * c.t[0]) * inv2,
                    r_xi[ci] * (-k * c.t[1]) * inv2,
                ];
                sc.force[c.link][0] += f[0];
                sc.force[c.link][1] += f[1];
                sc.moment[c.link] += f[1] * c.q[0] - f[0] * c.q[1];
            }
        }
    }

    /// The link forces to joint space (suffix sums), the articulated-body solve, and back to
    /// absolute rates (prefix sums): `x_ω` into `r_ω`, `x_θ = (r_θ + x_ω)/λ` into `r_θ`.
    fn joint_space_solve<T: Scalar>(
        &self,
        lambda: T,
        fac: &AbaFactor<T>,
        r_theta: &mut [T],
        r_omega: &mut [T],
        sc: &mut Scratch<T>,
    ) {
        let n = self.n;
        let inv = T::from(1.0) / lambda;
        let mut fs = [T::zero(), T::zero()];
        let mut ms = T::zero();
        {
            let (force, moment) = (&sc.force[..n], &sc.moment[..n]);
            let (joints, tau) = (&self.joints[..n], &mut sc.tau[..n]);
            for j in (0..n).rev() {
                fs[0] += force[j][0];
                fs[1] += force[j][1];
                ms += moment[j];
                let p = joints[j];
                tau[j] += ms - (fs[1] * p[0] - fs[0] * p[1]);
            }
        }
        fac.solve(&mut sc.tau);
        let mut acc = T::zero();
        let (tau, r_omega, r_theta) = (&sc.tau[..n], &mut r_omega[..n], &mut r_theta[..n]);
        for j in 0..n {
            acc += tau[j];
            r_omega[j] = acc; // x_ω
            r_theta[j] = (r_theta[j] + acc) * inv; // x_θ
        }
    }

    /// The slip rows `x_ξ` of penalty contacts from `x_ω` (in `x_omega`): sticking ones follow
    /// the contact point's tangential rate, slipping ones relax with `k/c` and, while the normal
    /// force acts, follow its friction share.
    fn slip_rows<T: Scalar>(
        &self,
        model: &Model,
        lambda: T,
        x_omega: &[T],
        r_xi: &mut [T],
        jv: &mut Vec<[T; 2]>,
    ) {
        let inv = T::from(1.0) / lambda;
        // Only the joints up to the farthest contact's link are read.
        let upto = self.contacts.iter().map(|c| c.link + 1).max().unwrap_or(0);
        self.joint_rates_upto(model, x_omega, upto, jv);
        for (ci, c) in self.contacts.iter().enumerate() {
            if c.sticking {
                let w = self.point_rate(model, c.link, c.s, x_omega, jv);
                r_xi[ci] = (r_xi[ci] + (w[0] * c.t[0] + w[1] * c.t[1])) * inv;
            } else if model.law.friction > 0.0 && model.law.damping > 0.0 {
                // Slipping: ξ̇ = (μ F_n σ − k ξ)/c, so ∂ξ̇/∂ξ = −k/c and, through
                // F_n = k d − c v_n, ∂ξ̇/∂ω x_ω = −μ σ n·(J x_ω).
                let decay = model.law.stiffness / model.law.damping;
                let mut rhs = r_xi[ci];
                if c.normal_active {
                    let w = self.point_rate(model, c.link, c.s, x_omega, jv);
                    let wn = w[0] * c.n[0] + w[1] * c.n[1];
                    rhs -= wn * (c.friction * c.slip_sign);
                }
                r_xi[ci] = rhs / (lambda + T::from(decay));
            } else {
                r_xi[ci] *= inv;
            }
        }
    }

    /// Store the constraint targets `G x_ω` of the rigid contacts for the right side `r`:
    /// linearising `G ω̇ = −bias − 2α ġ − α² g` (normal rows) and `−β v_t` (tangential rows) gives
    /// `(λ + 2α + α²/λ) G x_ω = G r_ω − (α²/λ) G r_θ` and `(λ + β) G x_ω = G r_ω`; the
    /// projector M⁻¹-orthogonal to the constraint removes the rest of J from these rows.
    fn rigid_rows_of_rhs<T: Scalar>(
        &self,
        model: &Model,
        lambda: T,
        r_theta: &[T],
        r_omega: &[T],
        sc: &mut Scratch<T>,
    ) {
        use crate::dynamics::rigid::{ALPHA, BETA};
        let inv = T::from(1.0) / lambda;
        sc.rg_r.clear();
        for &(ci, e, _, normal) in &self.rigid_rows {
            let c = &self.contacts[ci];
            let gw = model.contact_row(c.link, c.s, e, &self.sin, &self.cos, r_omega);
            let target = if normal {
                let gt = model.contact_row(c.link, c.s, e, &self.sin, &self.cos, r_theta);
                let a2 = T::from(ALPHA * ALPHA);
                (gw - a2 * inv * gt) / (lambda + T::from(2.0 * ALPHA) + a2 * inv)
            } else {
                gw / (lambda + T::from(BETA))
            };
            sc.rg_r.push(target);
        }
    }

    /// Correct the unconstrained solution `x = (x_θ, x_ω)` so that the constraint rows meet
    /// their targets: `x_ω += Z μ` with `Z = H⁻¹ Gfᵀ` (one O(N) solve per multiplier) and
    /// `(G Z) μ = target − G x_ω` (Schur complement of the saddle-point Newton system).
    fn rigid_correction<T: Scalar>(
        &self,
        model: &Model,
        lambda: T,
        fac: &AbaFactor<T>,
        x_theta: &mut [T],
        x_omega: &mut [T],
        sc: &mut Scratch<T>,
    ) {
        use crate::dynamics::rigid::solve_small;
        let n = self.n;
        let inv = T::from(1.0) / lambda;
        let k = self.rigid_rows.len();
        if !sc.rz_ready {
            self.rigid_responses(model, fac, sc);
        }
        sc.rs_work.clear();
        sc.rs_work.extend_from_slice(&sc.rs);
        sc.rb.clear();
        for (r, &(ci, e, _, _)) in self.rigid_rows.iter().enumerate() {
            let c = &self.contacts[ci];
            let gx = model.contact_row(c.link, c.s, e, &self.sin, &self.cos, x_omega);
            sc.rb.push(sc.rg_r[r] - gx);
        }
        // A row the multipliers cannot move (a base-link contact along the link, which the base
        // joint holds): its multiplier is zero, as in the contact problem of the right side.
        let smax = (0..k)
            .map(|r| {
                let (re, im) = sc.rs[r * k + r].parts();
                re.hypot(im)
            })
            .fold(0.0f64, f64::max);
        for r in 0..k {
            let (re, im) = sc.rs[r * k + r].parts();
            if re.hypot(im) <= 1e-12 * smax {
                for col in 0..k {
                    sc.rs_work[r * k + col] = T::zero();
                    sc.rs_work[col * k + r] = T::zero();
                }
                sc.rs_work[r * k + r] = T::from(1.0);
                sc.rb[r] = T::zero();
            }
        }
        // The same relative regularisation as the right side's contact problem, for redundant
        // rows (two contacts at one joint, or a base-link and a next-link contact together).
        for r in 0..k {
            sc.rs_work[r * k + r] += T::from(crate::dynamics::rigid::REGULARISATION * smax);
        }
        if !solve_small(&mut sc.rs_work, &mut sc.rb, k) {
            return; // singular constraint set: leave x unconstrained (Newton will not converge)
        }
        for col in 0..k {
            let mu = sc.rb[col];
            for j in 0..n {
                let d = mu * sc.rz[col * n + j];
                x_omega[j] += d;
                x_theta[j] += d * inv;
            }
        }
    }

    /// `Z = H⁻¹ Gfᵀ` (one O(N) solve per multiplier) and the Schur matrix `G Z` of the rigid
    /// contacts for factor `fac`, into `sc`. [`Jacobian::factor_into`] does this once per
    /// factorisation; a solve with a scratch that was not filled by it computes them itself.
    fn rigid_responses<T: Scalar>(&self, model: &Model, fac: &AbaFactor<T>, sc: &mut Scratch<T>) {
        let n = self.n;
        let k = self.rigid_rows.len();
        sc.rz.clear();
        sc.rz.resize(k * n, T::zero());
        sc.tau.resize(n, T::zero());
        for (col, &(ci, _, f, _)) in self.rigid_rows.iter().enumerate() {
            let c = &self.contacts[ci];
            for j in 0..n {
                sc.tau[j] = if j <= c.link {
                    let p = self.joints[j];
                    T::from((c.q[0] - p[0]) * f[1] - (c.q[1] - p[1]) * f[0])
                } else {
                    T::zero()
                };
            }
            fac.solve(&mut sc.tau);
            let mut acc = T::zero();
            for j in 0..n {
                acc += sc.tau[j];
                sc.rz[col * n + j] = acc;
            }
        }
        sc.rs.clear();
        sc.rs.resize(k * k, T::zero());
        for (r, &(ci, e, _, _)) in self.rigid_rows.iter().enumerate() {
            let c = &self.contacts[ci];
            for col in 0..k {
                sc.rs[r * k + col] = model.contact_row(
                    c.link,
                    c.s,
                    e,
                    &self.sin,
                    &self.cos,
                    &sc.rz[col * n..(col + 1) * n],
                );
            }
        }
    }
}

/// `dst = src`, re-using `dst`'s storage.
#[inline]
fn copy_into<T: Copy>(dst: &mut Vec<T>, src: &[T]) {
    dst.clear();
    dst.extend_from_slice(src);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::contact::Pair;
    use crate::integrator::test_chain::model_of;
    use crate::params::{Chain, ContactLaw, MassModel, Obstacle, Torque};

    /// Finite-difference Jacobian of the right-hand side (dense, for checks).
    fn fd_jacobian(model: &Model, y: &[f64], active: &[Active]) -> Vec<Vec<f64>> {
        let d = y.len();
        let mut ws = model.workspace();
        let mut f0 = vec![0.0; d];
        model.rhs(0.0, y, active, &mut f0, &mut ws);
        let mut jac = vec![vec![0.0; d]; d];
        for c in 0..d {
            let h = 1e-7 * y[c].abs().max(1e-3);
            let mut yp = y.to_vec();
            yp[c] += h;
            let mut fp = vec![0.0; d];
            model.rhs(0.0, &yp, active, &mut fp, &mut ws);
            let mut ym = y.to_vec();
            ym[c] -= h;
            let mut fm = vec![0.0; d];
            model.rhs(0.0, &ym, active, &mut fm, &mut ws);
            for r in 0..d {
                jac[r][c] = (fp[r] - fm[r]) / (2.0 * h);
            }
        }
        jac
    }

    fn residual(model: &Model, y: &[f64], active: &[Active], lambda: f64) -> f64 {
        let d = y.len();
        let jfd = fd_jacobian(model, y, active);
        let mut ws = model.workspace();
        let jac = Jacobian::at(model, y, active, &mut ws);
        let fac = jac.factor(model, lambda);
        let r: Vec<f64> = (0..d)
            .map(|i| ((i * 7919) % 13) as f64 / 13.0 - 0.4)
            .collect();
        let mut x = r.clone();
        jac.solve(model, lambda, &fac, &mut x, &mut ws);
        let mut worst: f64 = 0.0;
        for i in 0..d {
            let mut s = lambda * x[i];
            for j in 0..d {
                s -= jfd[i][j] * x[j];
            }
            worst = worst.max((s - r[i]).abs());
        }
        let rn = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        worst / rn
    }

    #[test]
    fn structured_solve_inverts_the_stiff_part_of_the_jacobian() {
        let chain = Chain::uniform(6, 0.24, 0.018, MassModel::Center, 5e-3, 0.01).unwrap();
        let model = model_of(&chain, &[], 0.05);
        let y: Vec<f64> = (0..12)
            .map(|i| {
                if i < 6 {
                    0.1 * i as f64
                } else {
                    0.5 - 0.2 * (i - 6) as f64
                }
            })
            .collect();
        for &lambda in &[1e4, 1e6] {
            let res = residual(&model, &y, &[], lambda);
            eprintln!("lambda {lambda:e}: relative residual {res:.3e}");
            assert!(res < 5e-2, "lambda {lambda}: residual {res}");
        }
        let _ = Obstacle {
            x: 0.0,
            y: 0.0,
            radius: 1.0,
        };
    }

    #[test]
    fn structured_solve_with_contact() {
        let chain = Chain::uniform(5, 0.2, 0.015, MassModel::Center, 5e-3, 0.0).unwrap();
        // Link 2 (0.08..0.12 m along x) presses on an obstacle below it by 1e-7 m.
        let r = 0.02;
        for (mu, wz, xi) in [
            (1.0, 0.0, 1e-8),
            (1.0, 0.3, 1e-8),
            (0.0, 0.3, 0.0),
            (0.2, 0.3, 1e-6),
        ] {
            let obstacles = [Obstacle {
                x: 0.1,
                y: -r + 1e-7,
                radius: r,
            }];
            let law = ContactLaw {
                friction: mu,
                ..ContactLaw::default()
            };
            let model =
                Model::new(&chain, &obstacles, law, [0.0, 0.0], Torque::Constant(-0.01)).unwrap();
            let mut y = vec![0.0; 10];
            for i in 5..10 {
                y[i] = wz * (i as f64 - 7.0);
            }
            y.push(xi);
            let pair = Pair {
                link: 2,
                obstacle: 0,
            };
            let mut ws = model.workspace();
            model.kinematics(&y[..5], &mut ws);
            let (g, _, _, v) = model.switching(pair, &y, y[10], &ws);
            let regime =
                crate::dynamics::contact::regime_of(&model.law, g.depth, g.normal, v, y[10]);
            let active = [Active {
                pair,
                regime,
                live: false,
            }];
            // Neglected terms shrink like 1/λ; a sign or index error would not.
            let r5 = residual(&model, &y, &active, 1e5);
            let r6 = residual(&model, &y, &active, 1e6);
            let limit = if wz == 0.0 { 1e-2 } else { 1.0 };
            assert!(
                r6 < limit && r6 < 0.2 * r5,
                "mu {mu} w {wz}: residuals {r5:e}, {r6:e}"
            );
        }
    }
}
