//! The equations of motion of the N-link chain (docs/model.md, paper Eq. 1–6) in O(N).
//!
//! State `y = [θ (N), ω (N), ξ (one per active contact)]`, absolute angles from +x.
//! `M(θ) θ̈ + bias(θ, ω) = Q` with `M_jk = A_jk cos(θ_j − θ_k) + δ_jk I_j` and
//! `bias_j = Σ_k A_jk sin(θ_j − θ_k) ω_k²` (Eq. 5). `A_jk` has rank-one off-diagonal structure,
//! `A_jk = L_j g_k` for j < k with `g_k = L_k (Σ_{i>k} m_i + m_k c_k)`, so the bias costs O(N)
//! with prefix/suffix sums, and `M θ̈ = Q − bias` is solved by the articulated-body recursion.
//! Generalised forces are gathered as forces at points of links and converted to joint space as
//! `τ_j = Σ_{i≥j} (x × F + torque)_i − p_j × Σ_{i≥j} F_i` — the Eq. 6 Jacobian transpose, in O(N).

use crate::dynamics::aba::{mass_step, MassFactor};
use crate::dynamics::contact::{self, Active, ContactGeometry, Pair};
use crate::dynamics::geometry::sincos;
use crate::dynamics::rigid::{self, Point, Problem};
use crate::error::{Result, TrunkError};
use crate::params::{Chain, ContactLaw, Obstacle, Torque};
use crate::scalar::Scalar;

/// Precomputed, immutable description of one simulation's physics.
#[derive(Debug, Clone)]
pub struct Model {
    pub n: usize,
    pub lengths: Vec<f64>,
    pub masses: Vec<f64>,
    pub com: Vec<f64>,
    pub inertias: Vec<f64>,
    pub damping: Vec<f64>,
    pub stiffness: Vec<f64>,
    pub rest: Vec<f64>,
    /// Obstacles as (x, y, contact radius R = r + thickness).
    pub obstacles: Vec<[f64; 3]>,
    pub law: ContactLaw,
    pub gravity: [f64; 2],
    pub torque: Torque,
    /// `g_k = L_k (Σ_{i>k} m_i + m_k c_k)`.
    g_coef: Vec<f64>,
    /// `c_k L_k`: the distance from joint k to link k's centre of mass, m.
    com_lengths: Vec<f64>,
    /// `m_k g`: the weight of link k, N.
    weights: Vec<[f64; 2]>,
    /// `m_k c_k L_k`, kg·m, and `m_k (c_k L_k)² + I_k`, kg·m²: link k's first and second moment
    /// of mass about its joint.
    mass_arms: Vec<f64>,
    joint_inertias: Vec<f64>,
}

/// Scratch buffers reused across right-hand-side evaluations (no allocation in the hot loop).
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    pub sin: Vec<f64>,
    pub cos: Vec<f64>,
    pub joints: Vec<[f64; 2]>,
    /// The links' centres of mass (filled by `Model::rhs` under gravity only).
    pub(crate) mass_points: Vec<[f64; 2]>,
    /// The mass matrix's factor of the last right-hand side's angles.
    pub(crate) factor: MassFactor,
    pub(crate) tau: Vec<f64>,
    link_moment: Vec<f64>,
    /// The contact forces of the right-hand side: (link, force, moment about the origin).
    loads: Vec<(usize, [f64; 2], f64)>,
    /// Rigid contact: the contact problem of the last right-hand side, its free values and
    /// targets, and the forces (F_n, F_t) it found, one per active contact.
    pub(crate) rigid: rigid::Problem,
    rigid_pairs: Vec<Pair>,
    rigid_modes: Vec<rigid::Mode>,
    rigid_free: Vec<[f64; 2]>,
    rigid_target: Vec<[f64; 2]>,
    rigid_values: Vec<[f64; 2]>,
    pub rigid_forces: Vec<[f64; 2]>,
    /// Slip cap: the unit responses of one contact point (2 columns of N).
    cap_z: Vec<f64>,
}

/// What the contact forces were at a state (for output and checks).
#[derive(Debug, Clone, Copy)]
pub struct ContactReport {
    pub pair: Pair,
    pub geometry: ContactGeometry,
    pub force: contact::ContactForce,
}

#[inline]
fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

impl Model {
    /// Build the model; validates every part.
    pub fn new(
        chain: &Chain,
        obstacles: &[Obstacle],
        law: ContactLaw,
        gravity: [f64; 2],
        torque: Torque,
    ) -> Result<Model> {
        chain.validate()?;
        law.validate()?;
        torque.validate()?;
        for (i, o) in obstacles.iter().enumerate() {
            o.validate(i)?;
        }
        for (i, g) in gravity.iter().enumerate() {
            if !g.is_finite() {
                return Err(TrunkError::invalid(
                    format!("sim.gravity[{i}]"),
                    g,
                    "must be finite",
                ));
            }
        }
        let n = chain.n();
        let mut tail_mass = vec![0.0; n];
        let mut acc = 0.0;
        for k in (0..n).rev() {
            tail_mass[k] = acc;
            acc += chain.masses[k];
        }
        let g_coef = (0..n)
            .map(|k| chain.lengths[k] * (tail_mass[k] + chain.masses[k] * chain.com_fractions[k]))
            .collect();
        let com_lengths = (0..n)
            .map(|k| chain.com_fractions[k] * chain.lengths[k])
            .collect();
        let mass_arms = (0..n)
            .map(|k| chain.masses[k] * (chain.com_fractions[k] * chain.lengths[k]))
            .collect();
        let joint_inertias = (0..n)
            .map(|k| {
                let r = chain.com_fractions[k] * chain.lengths[k];
                chain.masses[k] * (r * r) + chain.inertias[k]
            })
            .collect();
        let weights = chain
            .masses
            .iter()
            .map(|&m| [m * gravity[0], m * gravity[1]])
            .collect();
        Ok(Model {
            n,
            lengths: chain.lengths.clone(),
            masses: chain.masses.clone(),
            com: chain.com_fractions.clone(),
            inertias: chain.inertias.clone(),
            damping: chain.damping.clone(),
            stiffness: chain.stiffness.clone(),
            rest: chain.rest_angles.clone(),
            obstacles: obstacles
                .iter()
                .map(|o| [o.x, o.y, o.radius + chain.thickness])
                .collect(),
            law,
            gravity,
            torque,
            g_coef,
            com_lengths,
            weights,
            mass_arms,
            joint_inertias,
        })
    }

    /// A workspace sized for this model.
    pub fn workspace(&self) -> Workspace {
        let n = self.n;
        Workspace {
            sin: vec![0.0; n],
            cos: vec![0.0; n],
            joints: vec![[0.0; 2]; n + 1],
            mass_points: vec![[0.0; 2]; n],
            factor: MassFactor::default(),
            tau: vec![0.0; n],
            link_moment: vec![0.0; n],
            ..Workspace::default()
        }
    }

    /// Fill sines, cosines and joint positions for angles `theta`.
    pub fn kinematics(&self, theta: &[f64], ws: &mut Workspace) {
        self.kinematics_to(theta, self.n, ws);
    }

    /// [`Model::kinematics`] of links `0..m` only: the sines, cosines and joints `0..=m` (what
    /// the geometry of a pair on link `m − 1` reads), bit for bit as the full one.
    #[inline]
    pub fn kinematics_to(&self, theta: &[f64], m: usize, ws: &mut Workspace) {
        let n = m.min(self.n);
        let (theta, len) = (&theta[..n], &self.lengths[..n]);
        let (sin, cos, joints) = (&mut ws.sin[..n], &mut ws.cos[..n], &mut ws.joints[..=n]);
        let mut p = [0.0, 0.0];
        joints[0] = p;
        for i in 0..n {
            // libm's, inlined (`geometry::sincos`): within 1 ulp, the same on every platform.
            let (s, c) = sincos(theta[i]);
            sin[i] = s;
            cos[i] = c;
            p = [p[0] + len[i] * c, p[1] + len[i] * s];
            joints[i + 1] = p;
        }
    }

    /// Contact geometry, material-point velocity and the law's switching values of active
    /// contact `a` at state `y` (slip state `xi`); requires `kinematics(θ)` first.
    pub fn switching(
        &self,
        a: Pair,
        y: &[f64],
        xi: f64,
        ws: &Workspace,
    ) -> (ContactGeometry, f64, f64, [f64; 2]) {
        let n = self.n;
        let omega = &y[n..2 * n];
        let g = self.pair_geometry(a, ws);
        // Velocity of joint `link` and then of the material point at s (prefix sum).
        let mut v = [0.0, 0.0];
        for i in 0..a.link {
            let f = omega[i] * self.lengths[i];
            v = [v[0] - f * ws.sin[i], v[1] + f * ws.cos[i]];
        }
        let f = omega[a.link] * g.s * self.lengths[a.link];
        let vq = [v[0] - f * ws.sin[a.link], v[1] + f * ws.cos[a.link]];
        let mu = self.contact_friction(a, &g, ws);
        let (gn, gt) =
            contact::CappedLaw { law: &self.law, mu }.switching_values(g.depth, g.normal, vq, xi);
        (g, gn, gt, vq)
    }

    /// The regime the law selects for pair `pair` with geometry `g`, material-point velocity `v`
    /// and slip state `xi` (after `kinematics(θ)`), with the slip cap's friction.
    pub fn regime_at(
        &self,
        pair: Pair,
        g: &ContactGeometry,
        v: [f64; 2],
        xi: f64,
        ws: &Workspace,
    ) -> contact::Regime {
        let mu = self.contact_friction(pair, g, ws);
        contact::CappedLaw { law: &self.law, mu }.regime(g.depth, g.normal, v, xi)
    }

    /// The friction coefficients `[μ₊, μ₋]` of pair `pair` with geometry `g` at the kinematics
    /// in `ws` ([`contact::capped_friction`]); both μ without the slip cap. Factors the mass
    /// matrix itself (the factor in `ws` may belong to another state).
    pub fn contact_friction(&self, pair: Pair, g: &ContactGeometry, ws: &Workspace) -> [f64; 2] {
        let mu = self.law.friction;
        if !self.slip_capped() {
            return [mu, mu];
        }
        let mut factor = MassFactor::default();
        self.factor_mass(&ws.sin, &ws.cos, &mut factor);
        let mut z = Vec::new();
        let (w_nn, w_nt) = self.point_mobility(&factor, pair.link, g, ws, &mut z);
        contact::capped_friction(mu, self.law.slip_cap, w_nn, w_nt)
    }

    /// Does the slip cap act (penalty or rigid, finite μ > 0, `slip_cap` > 0)?
    #[inline]
    pub fn slip_capped(&self) -> bool {
        let mu = self.law.friction;
        self.law.slip_cap > 0.0 && mu > 0.0 && mu.is_finite()
    }

    /// `(W_nn, W_nt)`, 1/kg: the inverse inertia `n·J M⁻¹ Jᵀ e` (e = n, t) of the material point
    /// at the closest point of link `link` (geometry `g`), with the mass factor `factor` of the
    /// kinematics in `ws`; `z` is scratch.
    fn point_mobility(
        &self,
        factor: &MassFactor,
        link: usize,
        g: &ContactGeometry,
        ws: &Workspace,
        z: &mut Vec<f64>,
    ) -> (f64, f64) {
        let n = self.n;
        let (q, nrm) = (g.q, g.normal);
        let t = [-nrm[1], nrm[0]];
        z.clear();
        z.resize(2 * n, 0.0);
        for (col, e) in [nrm, t].into_iter().enumerate() {
            for j in 0..=link {
                let p = ws.joints[j];
                z[col * n + j] = (q[0] - p[0]) * e[1] - (q[1] - p[1]) * e[0];
            }
        }
        factor.solve_many(z, n);
        let w_nn = self.contact_row(link, g.s, nrm, &ws.sin, &ws.cos, &z[..n]);
        let w_nt = self.contact_row(link, g.s, nrm, &ws.sin, &ws.cos, &z[n..]);
        (w_nn, w_nt)
    }

    /// Factor the mass matrix of the angles whose sines and cosines are `sin`, `cos` into
    /// `factor` (the right-hand side's tip sweep does the same, link by link).
    fn factor_mass(&self, sin: &[f64], cos: &[f64], factor: &mut MassFactor) {
        let n = self.n;
        factor.resize(n);
        let (sin, cos, len) = (&sin[..n], &cos[..n], &self.lengths[..n]);
        let (arms, d0, masses) = (
            &self.mass_arms[..n],
            &self.joint_inertias[..n],
            &self.masses[..n],
        );
        let (rho, q, inv_d) = (
            &mut factor.rho[..n],
            &mut factor.q[..n],
            &mut factor.inv_d[..n],
        );
        let mut k = [0.0; 3];
        for i in (0..n).rev() {
            let (s, c) = (sin[i], cos[i]);
            let r = [len[i] * c, len[i] * s];
            let (qi, di) = mass_step(&mut k, r, [-(arms[i] * s), arms[i] * c], d0[i], masses[i]);
            rho[i] = r;
            q[i] = qi;
            inv_d[i] = di;
        }
    }

    /// Position of link i's centre of mass (after `kinematics`).
    #[inline]
    pub fn mass_point(&self, i: usize, ws: &Workspace) -> [f64; 2] {
        let f = self.com_lengths[i];
        [
            ws.joints[i][0] + f * ws.cos[i],
            ws.joints[i][1] + f * ws.sin[i],
        ]
    }

    /// Geometry of link `link` against obstacle `obstacle` (after `kinematics`).
    #[inline]
    pub fn pair_geometry(&self, pair: Pair, ws: &Workspace) -> ContactGeometry {
        let o = self.obstacles[pair.obstacle];
        contact::geometry(
            pair.link,
            ws.joints[pair.link],
            ws.joints[pair.link + 1],
            self.lengths[pair.link],
            [o[0], o[1]],
            o[2],
        )
    }

    /// Velocity of the material point at arc fraction `s` of link `i` at rates `omega`: the
    /// joint velocities as prefix sums up to link `i` only.
    #[inline]
    fn material_velocity(&self, i: usize, s: f64, omega: &[f64], ws: &Workspace) -> [f64; 2] {
        let (len, sin, cos) = (&self.lengths[..=i], &ws.sin[..=i], &ws.cos[..=i]);
        let mut v = [0.0, 0.0];
        for j in 0..i {
            let f = omega[j] * len[j];
            v = [v[0] - f * sin[j], v[1] + f * cos[j]];
        }
        let f = omega[i] * (s * len[i]);
        [v[0] - f * sin[i], v[1] + f * cos[i]]
    }

    /// Right-hand side `ẏ = f(t, y)` with the active contact set `active` (ξ in the same order).
    /// A non-finite state gives non-finite rates.
    ///
    /// Three sweeps over the links: from the base, the kinematics, the bias's prefix sums and
    /// the joint forces; from the tip, the bias's suffix sums, the link forces to joint space
    /// (Eq. 6), the mass matrix's factor ([`MassFactor`]) and the first half of its solve; from
    /// the base, the second half, which gives the absolute accelerations.
    pub fn rhs(&self, t: f64, y: &[f64], active: &[Active], out: &mut [f64], ws: &mut Workspace) {
        let n = self.n;
        let (theta, rest) = y.split_at(n);
        let (omega, xi) = rest.split_at(n);
        let rigid_contacts = self.law.rigid() && !active.is_empty();
        self.base_sweep(theta, omega, ws);
        ws.tau[0] += self.torque.at(t);
        ws.loads.clear();
        if rigid_contacts {
            for k in 0..active.len() {
                out[2 * n + k] = 0.0; // no slip state: ξ is unused by the rigid model
            }
            self.tip_sweep::<true, false>(omega, ws);
            let mut tau = std::mem::take(&mut ws.tau);
            // The free accelerations are solved in one pass with the contacts' unit responses.
            self.rigid_constraint_forces(omega, active, &mut tau, out, ws);
            ws.tau = tau;
            out[..n].copy_from_slice(omega);
            return;
        }
        // The slip cap reads the contact points' inverse inertia from the mass factor: then the
        // factor comes first, and the tip sweep only solves with it.
        let capped = self.slip_capped();
        let factor_first = capped && active.iter().any(|a| a.live || !a.regime.stick);
        if factor_first {
            let mut factor = std::mem::take(&mut ws.factor);
            self.factor_mass(&ws.sin, &ws.cos, &mut factor);
            ws.factor = factor;
        }
        if !active.is_empty() {
            let mut z = std::mem::take(&mut ws.cap_z);
            for (k, a) in active.iter().enumerate() {
                let g = self.pair_geometry(a.pair, ws);
                let v = self.material_velocity(a.pair.link, g.s, omega, ws);
                let mu = if capped && (a.live || !a.regime.stick) {
                    let (w_nn, w_nt) = self.point_mobility(&ws.factor, a.pair.link, &g, ws, &mut z);
                    contact::capped_friction(self.law.friction, self.law.slip_cap, w_nn, w_nt)
                } else {
                    [self.law.friction; 2]
                };
                let law = contact::CappedLaw { law: &self.law, mu };
                let cf = if a.live {
                    law.force(g.depth, g.normal, v, xi[k])
                } else {
                    law.force_in(a.regime, g.depth, g.normal, v, xi[k])
                };
                ws.loads.push((a.pair.link, cf.force, cross(g.q, cf.force)));
                out[2 * n + k] = cf.xi_rate;
            }
            ws.cap_z = z;
        }
        if factor_first {
            self.tip_sweep::<false, true>(omega, ws);
        } else {
            self.tip_sweep::<true, true>(omega, ws);
        }
        // The solve's second half (`MassFactor::solve`): the absolute θ̈.
        let f = &ws.factor;
        let (rho, q, inv_d) = (&f.rho[..n], &f.q[..n], &f.inv_d[..n]);
        let tau = &ws.tau[..n];
        let acc_out = &mut out[n..2 * n];
        let mut a = [0.0; 2];
        for j in 0..n {
            let acc = tau[j] - (q[j][0] * a[0] + q[j][1] * a[1]) * inv_d[j];
            acc_out[j] = acc;
            a[0] -= acc * rho[j][1];
            a[1] += acc * rho[j][0];
        }
        out[..n].copy_from_slice(omega);
    }

    /// The right-hand side's sweep from the base: sines, cosines, joints, the link vectors (into
    /// the factor) and, under gravity, the mass points (as `kinematics` and `mass_point`); the
    /// bias's prefix sums into `ws.link_moment` and the joint forces of damping and springs
    /// (Eq. 3) into `ws.tau`.
    #[inline]
    fn base_sweep(&self, theta: &[f64], omega: &[f64], ws: &mut Workspace) {
        let n = self.n;
        let (theta, omega) = (&theta[..n], &omega[..n]);
        let (len, com_len, g) = (
            &self.lengths[..n],
            &self.com_lengths[..n],
            &self.g_coef[..n],
        );
        let (b, k, rest) = (&self.damping[..n], &self.stiffness[..n], &self.rest[..n]);
        let gravity = self.gravity != [0.0, 0.0];
        ws.factor.resize(n);
        let (sin, cos) = (&mut ws.sin[..n], &mut ws.cos[..n]);
        let (joints, points) = (&mut ws.joints[..=n], &mut ws.mass_points[..n]);
        let rho = &mut ws.factor.rho[..n];
        let (lm, tau) = (&mut ws.link_moment[..n], &mut ws.tau[..n]);
        let mut p = [0.0, 0.0];
        joints[0] = p;
        let mut cl = 0.0; // Σ_{k<j} L_k cos θ_k ω_k² (Eq. 5's bias, prefix part)
        let mut sl = 0.0;
        let (mut w_prev, mut th_prev) = (0.0, 0.0);
        for i in 0..n {
            // libm's, inlined (`geometry::sincos`): within 1 ulp, the same on every platform.
            let (s, c) = sincos(theta[i]);
            sin[i] = s;
            cos[i] = c;
            if gravity {
                let f = com_len[i];
                points[i] = [p[0] + f * c, p[1] + f * s];
            }
            let r = [len[i] * c, len[i] * s];
            rho[i] = r;
            p = [p[0] + r[0], p[1] + r[1]];
            joints[i + 1] = p;
            let w = omega[i];
            let w2 = w * w;
            lm[i] = 0.0 - g[i] * (s * cl - c * sl);
            cl += r[0] * w2;
            sl += r[1] * w2;
            tau[i] = -b[i] * (w - w_prev) - k[i] * (theta[i] - th_prev - rest[i]);
            w_prev = w;
            th_prev = theta[i];
        }
    }

    /// The right-hand side's sweep from the tip: the bias's suffix sums, gravity and the contact
    /// loads `ws.loads` on each link, the link forces to joint space (Eq. 6, suffix sums) added
    /// to `ws.tau`; with `FACTOR` the mass matrix's factor into `ws.factor` (whose link vectors
    /// the base sweep wrote), with `SOLVE` the first half of its solve (`ws.tau` then holds the
    /// `y_i` of [`MassFactor::solve`]).
    #[inline]
    fn tip_sweep<const FACTOR: bool, const SOLVE: bool>(&self, omega: &[f64], ws: &mut Workspace) {
        let n = self.n;
        let omega = &omega[..n];
        let (len, g) = (&self.lengths[..n], &self.g_coef[..n]);
        let (masses, arms, d0, weights) = (
            &self.masses[..n],
            &self.mass_arms[..n],
            &self.joint_inertias[..n],
            &self.weights[..n],
        );
        let gravity = self.gravity != [0.0, 0.0];
        let (sin, cos) = (&ws.sin[..n], &ws.cos[..n]);
        let (joints, points) = (&ws.joints[..n], &ws.mass_points[..n]);
        let (lm, tau) = (&ws.link_moment[..n], &mut ws.tau[..n]);
        let loads = &ws.loads[..];
        let f = &mut ws.factor;
        let (rho, q, inv_d) = (&f.rho[..n], &mut f.q[..n], &mut f.inv_d[..n]);
        let mut cg = 0.0; // Σ_{k>j} g_k cos θ_k ω_k²
        let mut sg = 0.0;
        let mut fs = [0.0, 0.0];
        let mut ms = 0.0;
        let mut kj = [0.0; 3];
        let mut fj_solve = [0.0; 2];
        let mut t_next = 0.0;
        for j in (0..n).rev() {
            let (s, c) = (sin[j], cos[j]);
            let mut mj = lm[j] - len[j] * (s * cg - c * sg);
            let w2 = omega[j] * omega[j];
            cg += g[j] * c * w2;
            sg += g[j] * s * w2;
            let mut fj = [0.0, 0.0];
            if gravity {
                let w = weights[j];
                fj = [fj[0] + w[0], fj[1] + w[1]];
                mj += cross(points[j], w);
            }
            for &(link, force, moment) in loads {
                if link == j {
                    fj[0] += force[0];
                    fj[1] += force[1];
                    mj += moment;
                }
            }
            fs[0] += fj[0];
            fs[1] += fj[1];
            ms += mj;
            let p = joints[j];
            let t = tau[j] + (ms - (fs[1] * p[0] - fs[0] * p[1]));
            if FACTOR {
                let mr = [-(arms[j] * s), arms[j] * c];
                let (qj, dj) = mass_step(&mut kj, rho[j], mr, d0[j], masses[j]);
                q[j] = qj;
                inv_d[j] = dj;
            }
            if SOLVE {
                // The tip half of `MassFactor::solve`.
                let r = rho[j];
                let y = ((t - t_next) - (r[0] * fj_solve[1] - r[1] * fj_solve[0])) * inv_d[j];
                fj_solve[0] += q[j][0] * y;
                fj_solve[1] += q[j][1] * y;
                t_next = t;
                tau[j] = y;
            } else {
                tau[j] = t;
            }
        }
    }

    /// Rigid contact: write into `out[n..2n]` the accelerations of the joint-space forces `tau`
    /// (overwritten) plus those of the constraint forces of the active contacts (on their frozen
    /// modes); the forces are left in `ws.rigid_forces`. A singular contact problem makes the
    /// accelerations NaN, which the steppers treat as a failed step.
    fn rigid_constraint_forces(
        &self,
        omega: &[f64],
        active: &[Active],
        tau: &mut [f64],
        out: &mut [f64],
        ws: &mut Workspace,
    ) {
        let n = self.n;
        let mut prob = std::mem::take(&mut ws.rigid);
        ws.rigid_pairs.clear();
        ws.rigid_pairs.extend(active.iter().map(|a| a.pair));
        let pairs = std::mem::take(&mut ws.rigid_pairs);
        prob.assemble(self, omega, &pairs, ws, Some(tau));
        out[n..2 * n].copy_from_slice(tau);
        prob.project(self, &ws.sin, &ws.cos, &out[n..2 * n], &mut ws.rigid_free);
        ws.rigid_target.clear();
        ws.rigid_modes.clear();
        for (c, p) in prob.points.iter().enumerate() {
            ws.rigid_free[c][0] += p.bias[0];
            ws.rigid_free[c][1] += p.bias[1];
            ws.rigid_target.push(rigid::target(p));
            ws.rigid_modes.push(rigid::Mode::of(active[c].regime));
        }
        let ok = rigid::solve_modes(
            &prob.w,
            &ws.rigid_free,
            &ws.rigid_target,
            &ws.rigid_modes,
            self.law.friction,
            self.law.slip_cap,
            &mut ws.rigid_forces,
            &mut ws.rigid_values,
        );
        if ok {
            prob.add_responses(n, &ws.rigid_forces, &mut out[n..2 * n]);
        } else {
            out[n..2 * n].iter_mut().for_each(|v| *v = f64::NAN);
        }
        ws.rigid = prob;
        ws.rigid_pairs = pairs;
    }

    /// The contact point of `pair` at rates `omega` (after `self.kinematics(θ)`).
    pub fn contact_point(&self, pair: Pair, omega: &[f64], ws: &Workspace) -> Point {
        let i = pair.link;
        let g = self.pair_geometry(pair, ws);
        // Velocity and centripetal acceleration of the link's proximal joint (prefix sums).
        let (mut va, mut aa) = ([0.0; 2], [0.0; 2]);
        for j in 0..i {
            let (l, w) = (self.lengths[j], omega[j]);
            let (s, c) = (ws.sin[j], ws.cos[j]);
            va[0] -= l * w * s;
            va[1] += l * w * c;
            aa[0] -= l * w * w * c;
            aa[1] -= l * w * w * s;
        }
        let (l, w) = (self.lengths[i], omega[i]);
        let u = [ws.cos[i], ws.sin[i]];
        let up = [-u[1], u[0]];
        let sl = g.s * l;
        let v = [va[0] + sl * w * up[0], va[1] + sl * w * up[1]];
        let cent = [aa[0] - sl * w * w * u[0], aa[1] - sl * w * w * u[1]];
        let o = self.obstacles[pair.obstacle];
        let a = ws.joints[i];
        // The closest point moves along the link while it is interior: s = (o − a)·u / L.
        let sdot = if g.s > 0.0 && g.s < 1.0 {
            (-(va[0] * u[0] + va[1] * u[1]) + w * ((o[0] - a[0]) * up[0] + (o[1] - a[1]) * up[1]))
                / l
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
        &self,
        link: usize,
        q: [f64; 2],
        f: [f64; 2],
        ws: &Workspace,
        out: &mut [f64],
    ) {
        for (j, o) in out.iter_mut().enumerate().take(self.n) {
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
    pub fn contact_row<T: Scalar>(
        &self,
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
                s * self.lengths[j]
            } else {
                self.lengths[j]
            };
            // u_j⊥ = (−sin, cos)
            acc += x[j] * (l * (e[1] * cos[j] - e[0] * sin[j]));
        }
        acc
    }

    /// Kinetic energy ½ Σ m |v|² + ½ Σ I ω², J (leaves the kinematics of `theta` in `ws`).
    pub fn kinetic_energy(&self, theta: &[f64], omega: &[f64], ws: &mut Workspace) -> f64 {
        self.kinematics(theta, ws);
        // One pass: the joint velocity (prefix sum) and the mass point's velocity on it, with
        // the same operations as `material_velocity`.
        let mut jv = [0.0f64, 0.0];
        let mut e = 0.0;
        for i in 0..self.n {
            let (s, c) = (ws.sin[i], ws.cos[i]);
            let f = omega[i] * (self.com[i] * self.lengths[i]);
            let v = [jv[0] - f * s, jv[1] + f * c];
            e += 0.5 * self.masses[i] * (v[0] * v[0] + v[1] * v[1])
                + 0.5 * self.inertias[i] * omega[i] * omega[i];
            let fj = omega[i] * self.lengths[i];
            jv = [jv[0] - fj * s, jv[1] + fj * c];
        }
        e
    }

    /// Joint spring energy ½ Σ k (θ_i − θ_{i−1} − φ_i)², J.
    pub fn joint_spring_energy(&self, theta: &[f64]) -> f64 {
        let mut e = 0.0;
        let mut prev = 0.0;
        for j in 0..self.n {
            let d = theta[j] - prev - self.rest[j];
            e += 0.5 * self.stiffness[j] * (d * d);
            prev = theta[j];
        }
        e
    }

    /// Dissipation function D = ½ Σ b (ω_i − ω_{i−1})² (paper Eq. 3), W/2.
    pub fn dissipation(&self, omega: &[f64]) -> f64 {
        (0..self.n)
            .map(|j| {
                let prev = if j == 0 { 0.0 } else { omega[j - 1] };
                0.5 * self.damping[j] * (omega[j] - prev).powi(2)
            })
            .sum()
    }

    /// Dense mass matrix (paper Eq. 5), for tests and small-N checks only: O(N²).
    pub fn dense_mass_matrix(&self, theta: &[f64]) -> Vec<Vec<f64>> {
        let n = self.n;
        let a = |i: usize, j: usize| -> f64 {
            if j < i {
                self.lengths[j]
            } else if j == i {
                self.com[i] * self.lengths[i]
            } else {
                0.0
            }
        };
        let mut m = vec![vec![0.0; n]; n];
        for j in 0..n {
            for k in 0..n {
                let ajk: f64 = (0..n).map(|i| self.masses[i] * a(i, j) * a(i, k)).sum();
                m[j][k] =
                    ajk * (theta[j] - theta[k]).cos() + if j == k { self.inertias[j] } else { 0.0 };
            }
        }
        m
    }

    /// Dense bias vector, O(N²), for tests.
    pub fn dense_bias(&self, theta: &[f64], omega: &[f64]) -> Vec<f64> {
        let n = self.n;
        let mut b = vec![0.0; n];
        for j in 0..n {
            for k in 0..n {
                if j == k {
                    continue;
                }
                let (lo, hi) = if j < k { (j, k) } else { (k, j) };
                let ajk = self.lengths[lo] * self.g_coef[hi];
                b[j] += ajk * (theta[j] - theta[k]).sin() * omega[k] * omega[k];
            }
        }
        b
    }
}

/// The contact problem's assembly from the model's kinematics (the problem itself, and its
/// solution on modes, are in `rigid.rs`).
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
            .extend(pairs.iter().map(|&p| model.contact_point(p, omega, ws)));
        // Unit responses M⁻¹ Jᵀ e of every contact direction: joint-space forces, all solved in
        // one pass with the mass-matrix factor of `ws`, then turned into absolute accelerations.
        self.z.clear();
        self.z.resize(2 * m * n, 0.0);
        for c in 0..m {
            let p = self.points[c];
            for (e, dir) in [p.n, p.t].into_iter().enumerate() {
                let col = 2 * c + e;
                model.unit_force_torques(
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
                self.w[r * 2 * m + col] = model.contact_row(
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
                model.contact_row(p.pair.link, p.s, p.n, sin, cos, x),
                model.contact_row(p.pair.link, p.s, p.t, sin, cos, x),
            ]);
        }
    }
}
