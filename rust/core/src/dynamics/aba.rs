//! O(N) solver for the joint-space inertia system of the planar chain (Featherstone's
//! articulated-body recursion with zero velocity), expressed in world coordinates with spatial
//! vectors `[ω, v_ox, v_oy]` at the world origin so that no frame transforms are needed.
//!
//! The same recursion solves both the forward dynamics `M θ̈ = Q` (paper Eq. 5) and the Newton
//! matrix of the implicit integrator, `M + (B + Σ JᵀCJ)/λ + (K + Σ JᵀKJ)/λ²`: damping and joint
//! stiffness enter as joint "armature", contact springs/dampers as extra point "masses". That is why
//! a 200-link chain costs about 20× a 10-link one instead of 8000× with a dense LU.
//! Coordinates: relative joint angles `q_i = θ_i − θ_{i−1}`; callers convert with prefix/suffix sums.

use crate::scalar::Scalar;

/// A 3×3 spatial inertia, row-major. General (not symmetric): in the Newton matrix a slipping
/// contact's friction force follows the normal force, which makes its point "mass" non-symmetric.
#[derive(Debug, Clone, Copy)]
pub struct Inertia3<T: Scalar>(pub [T; 9]);

impl<T: Scalar> Inertia3<T> {
    pub fn zero() -> Self {
        Inertia3([T::zero(); 9])
    }
    /// `IA s` for a joint axis `s = (1, s₁, s₂)` (the product with the 1 is exact and left out).
    #[inline]
    fn mul_vec_real(&self, s: [f64; 3]) -> [T; 3] {
        let m = &self.0;
        [
            m[0] + m[1] * s[1] + m[2] * s[2],
            m[3] + m[4] * s[1] + m[5] * s[2],
            m[6] + m[7] * s[1] + m[8] * s[2],
        ]
    }
    /// `IAᵀ s` for a joint axis `s = (1, s₁, s₂)`.
    #[inline]
    fn tmul_vec_real(&self, s: [f64; 3]) -> [T; 3] {
        let m = &self.0;
        [
            m[0] + m[3] * s[1] + m[6] * s[2],
            m[1] + m[4] * s[1] + m[7] * s[2],
            m[2] + m[5] * s[1] + m[8] * s[2],
        ]
    }
    /// Add a rotational inertia `i` (about any point: it only enters the ω-ω entry).
    #[inline]
    pub fn add_rotational(&mut self, i: T) {
        self.0[0] += i;
    }
    /// Add the spatial inertia of a translational "mass" `W` (2×2, symmetric: w12 = w21) located
    /// at world point `c`.
    #[inline]
    pub fn add_point(&mut self, c: [f64; 2], w11: T, w12: T, w22: T) {
        self.add_point_general(c, w11, w12, w12, w22)
    }
    /// Add `Eᵀ W E` for a general 2×2 `W = [[w11, w12], [w21, w22]]` at world point `c`, with
    /// `E = [[−c_y, 1, 0], [c_x, 0, 1]]` mapping spatial velocity to the point's velocity.
    #[inline]
    pub fn add_point_general(&mut self, c: [f64; 2], w11: T, w12: T, w21: T, w22: T) {
        let (x, y) = (c[0], c[1]);
        let m = &mut self.0;
        m[0] += w11 * (y * y) - (w12 + w21) * (x * y) + w22 * (x * x);
        m[1] += w21 * x - w11 * y;
        m[2] += w22 * x - w12 * y;
        m[3] += w12 * x - w11 * y;
        m[4] += w11;
        m[5] += w12;
        m[6] += w22 * x - w21 * y;
        m[7] += w21;
        m[8] += w22;
    }
    /// `IA − u vᵀ / d`.
    #[inline]
    fn sub_outer_scaled(&mut self, u: [T; 3], v: [T; 3], inv_d: T) {
        let m = &mut self.0;
        for r in 0..3 {
            let ur = u[r] * inv_d;
            for c in 0..3 {
                m[3 * r + c] -= ur * v[c];
            }
        }
    }
    #[inline]
    fn add(&mut self, o: &Inertia3<T>) {
        for k in 0..9 {
            self.0[k] += o.0[k];
        }
    }
}

/// Joint motion vector of a revolute joint at world point `p`: `(1, p_y, −p_x)`.
#[inline]
pub fn joint_axis(p: [f64; 2]) -> [f64; 3] {
    [1.0, p[1], -p[0]]
}

/// Factorisation of the joint-space system: per joint `U_i = IA_i S_i`, `V_i = IA_iᵀ S_i` and
/// `D_i = S_iᵀ U_i + d_i`.
#[derive(Debug, Clone)]
pub struct AbaFactor<T: Scalar> {
    pub axes: Vec<[f64; 3]>,
    pub u: Vec<[T; 3]>,
    pub v: Vec<[T; 3]>,
    pub inv_d: Vec<T>,
}

impl<T: Scalar> AbaFactor<T> {
    pub fn new() -> Self {
        AbaFactor {
            axes: Vec::new(),
            u: Vec::new(),
            v: Vec::new(),
            inv_d: Vec::new(),
        }
    }

    /// Factor: `bodies[i]` is the spatial inertia of link i, `armature[i]` the joint-space diagonal
    /// term of joint i, `axes[i]` its motion vector ([`joint_axis`]: its first entry is 1, and the
    /// products with it are left out, as exact).
    pub fn factor(&mut self, bodies: &[Inertia3<T>], armature: &[T], axes: &[[f64; 3]]) {
        let n = bodies.len();
        self.axes.clear();
        self.axes.extend_from_slice(axes);
        // Every entry is written below: size the buffers, do not clear them.
        self.u.resize(n, [T::zero(); 3]);
        self.v.resize(n, [T::zero(); 3]);
        self.inv_d.resize(n, T::zero());
        let mut child = Inertia3::<T>::zero();
        for i in (0..n).rev() {
            let mut ia = bodies[i];
            ia.add(&child);
            let s = axes[i];
            debug_assert!(s[0] == 1.0, "a revolute joint's axis (joint_axis)");
            let u = ia.mul_vec_real(s);
            let v = ia.tmul_vec_real(s);
            let d = u[0] + u[1] * s[1] + u[2] * s[2] + armature[i];
            let inv_d = T::from(1.0) / d;
            self.u[i] = u;
            self.v[i] = v;
            self.inv_d[i] = inv_d;
            ia.sub_outer_scaled(u, v, inv_d);
            child = ia;
        }
    }

    /// Solve `H y = tau` in place (tau: joint-space generalised forces → y: joint accelerations).
    /// Zipped slices instead of indexing: no bounds checks in the two passes (this solve is
    /// about a quarter of a planner run's time).
    pub fn solve(&self, tau: &mut [T]) {
        let n = tau.len();
        let (axes, u, v, inv_d) = (
            &self.axes[..n],
            &self.u[..n],
            &self.v[..n],
            &self.inv_d[..n],
        );
        let mut pa = [T::zero(); 3];
        // Backward: u_i = τ_i − S_iᵀ pA_i, then the parent's pA gains U_i u_i / D_i.
        for (((t, s), ui), d) in tau.iter_mut().zip(axes).zip(u).zip(inv_d).rev() {
            let r = *t - (pa[0] + pa[1] * s[1] + pa[2] * s[2]);
            *t = r;
            let f = r * *d;
            pa[0] += ui[0] * f;
            pa[1] += ui[1] * f;
            pa[2] += ui[2] * f;
        }
        // Forward: y_i = (u_i − V_iᵀ a_parent) / D_i, a_i = a_parent + S_i y_i.
        let mut a = [T::zero(); 3];
        for (((t, s), vi), d) in tau.iter_mut().zip(axes).zip(v).zip(inv_d) {
            let y = (*t - (vi[0] * a[0] + vi[1] * a[1] + vi[2] * a[2])) * *d;
            *t = y;
            a[0] += y;
            a[1] += y * s[1];
            a[2] += y * s[2];
        }
    }
}

/// The mass matrix's factor (paper Eq. 5) by the same recursion, in each joint's own frame.
///
/// In the mass matrix no joint has armature, so what the links beyond joint i pass on through
/// its pin is a 2×2 translational inertia `K_i` at the joint (the rotational row and column of
/// the general recursion's `IA − U Vᵀ/D` vanish there). With the link vector `ρ_i` and the centre
/// of mass at `r_i` from the joint (`⊥` turns a vector by +90°):
///
/// * `q_i = m_i r_i⊥ + K_{i+1} ρ_i⊥`, `D_i = m_i |r_i|² + I_i + ρ_i⊥ · K_{i+1} ρ_i⊥`,
///   `K_i = K_{i+1} + m_i 1 − q_i q_iᵀ / D_i`;
/// * the solve, from the tip: `y_i = (τ_i − τ_{i+1} − ρ_i × F_{i+1}) / D_i` and the force
///   through the joint `F_i = F_{i+1} + q_i y_i`; from the base, the absolute
///   `θ̈_i = y_i − q_i · a_i / D_i` and the next joint's acceleration `a_{i+1} = a_i + θ̈_i ρ_i⊥`.
///
/// Three numbers carried per joint instead of the general recursion's nine, and the solve gives
/// absolute angular accelerations directly. The same mass matrix; the rounding differs.
#[derive(Debug, Clone, Default)]
pub struct MassFactor {
    /// `ρ_i`, m.
    pub(crate) rho: Vec<[f64; 2]>,
    /// `q_i`, kg·m.
    pub(crate) q: Vec<[f64; 2]>,
    /// `1/D_i`, 1/(kg·m²).
    pub(crate) inv_d: Vec<f64>,
}

/// One joint of [`MassFactor`]: `k` holds `K_{i+1}` (xx, xy, yy) and is replaced by `K_i`; `rho`
/// is `ρ_i`, `mr` is `m_i r_i⊥`, `d0` is `m_i |r_i|² + I_i`. Returns `(q_i, 1/D_i)`.
#[inline(always)]
pub(crate) fn mass_step(
    k: &mut [f64; 3],
    rho: [f64; 2],
    mr: [f64; 2],
    d0: f64,
    m: f64,
) -> ([f64; 2], f64) {
    let rp = [-rho[1], rho[0]];
    let kr = [k[0] * rp[0] + k[1] * rp[1], k[1] * rp[0] + k[2] * rp[1]];
    let q = [mr[0] + kr[0], mr[1] + kr[1]];
    let inv_d = 1.0 / (d0 + (rp[0] * kr[0] + rp[1] * kr[1]));
    let g = [q[0] * inv_d, q[1] * inv_d];
    *k = [
        (k[0] + m) - g[0] * q[0],
        k[1] - g[0] * q[1],
        (k[2] + m) - g[1] * q[1],
    ];
    (q, inv_d)
}

impl MassFactor {
    /// Size for `n` joints (the entries are left to be written).
    #[inline]
    pub(crate) fn resize(&mut self, n: usize) {
        self.rho.resize(n, [0.0; 2]);
        self.q.resize(n, [0.0; 2]);
        self.inv_d.resize(n, 0.0);
    }

    /// Factor for the link vectors `rho`, `mr[i] = m_i r_i⊥`, `d0[i] = m_i |r_i|² + I_i` and
    /// the masses.
    pub fn factor(&mut self, rho: &[[f64; 2]], mr: &[[f64; 2]], d0: &[f64], masses: &[f64]) {
        let n = rho.len();
        self.resize(n);
        let (mr, d0, masses) = (&mr[..n], &d0[..n], &masses[..n]);
        let mut k = [0.0; 3];
        for i in (0..n).rev() {
            let (q, inv_d) = mass_step(&mut k, rho[i], mr[i], d0[i], masses[i]);
            self.rho[i] = rho[i];
            self.q[i] = q;
            self.inv_d[i] = inv_d;
        }
    }

    /// Solve `M θ̈ = τ` in place: `tau` holds joint-space generalised forces (for the joints'
    /// relative angles) and is replaced by the absolute angular accelerations.
    pub fn solve(&self, tau: &mut [f64]) {
        let n = tau.len();
        let (rho, q, inv_d) = (&self.rho[..n], &self.q[..n], &self.inv_d[..n]);
        let mut f = [0.0; 2];
        let mut t_next = 0.0;
        for i in (0..n).rev() {
            let t = tau[i];
            let y = ((t - t_next) - (rho[i][0] * f[1] - rho[i][1] * f[0])) * inv_d[i];
            f[0] += q[i][0] * y;
            f[1] += q[i][1] * y;
            t_next = t;
            tau[i] = y;
        }
        let mut a = [0.0; 2];
        for i in 0..n {
            let acc = tau[i] - (q[i][0] * a[0] + q[i][1] * a[1]) * inv_d[i];
            tau[i] = acc;
            a[0] -= acc * rho[i][1];
            a[1] += acc * rho[i][0];
        }
    }

    /// [`MassFactor::solve`] for several right-hand sides of length `n` stored one after another
    /// in `taus`, in place; up to four independent chains of dependent operations side by side.
    pub fn solve_many(&self, taus: &mut [f64], n: usize) {
        const LANES: usize = 4;
        let (rho, q, inv_d) = (&self.rho[..n], &self.q[..n], &self.inv_d[..n]);
        for group in taus.chunks_mut(LANES * n) {
            let k = group.len() / n;
            let mut f = [[0.0f64; 2]; LANES];
            let mut t_next = [0.0f64; LANES];
            for i in (0..n).rev() {
                let (r, qi, d) = (rho[i], q[i], inv_d[i]);
                for (j, (fj, tj)) in f.iter_mut().zip(t_next.iter_mut()).enumerate().take(k) {
                    let x = &mut group[j * n + i];
                    let t = *x;
                    let y = ((t - *tj) - (r[0] * fj[1] - r[1] * fj[0])) * d;
                    fj[0] += qi[0] * y;
                    fj[1] += qi[1] * y;
                    *tj = t;
                    *x = y;
                }
            }
            let mut a = [[0.0f64; 2]; LANES];
            for i in 0..n {
                let (r, qi, d) = (rho[i], q[i], inv_d[i]);
                for (j, aj) in a.iter_mut().enumerate().take(k) {
                    let x = &mut group[j * n + i];
                    let acc = *x - (qi[0] * aj[0] + qi[1] * aj[1]) * d;
                    *x = acc;
                    aj[0] -= acc * r[1];
                    aj[1] += acc * r[0];
                }
            }
        }
    }
}

impl AbaFactor<f64> {
    /// [`AbaFactor::solve`] for several right-hand sides of length `n` stored one after another
    /// in `taus`, in place. One solve is a chain of dependent multiply-adds, so its speed is set
    /// by their latency; up to four independent chains run side by side here.
    pub fn solve_many(&self, taus: &mut [f64], n: usize) {
        const LANES: usize = 4;
        let (axes, u, v, inv_d) = (
            &self.axes[..n],
            &self.u[..n],
            &self.v[..n],
            &self.inv_d[..n],
        );
        for group in taus.chunks_mut(LANES * n) {
            let k = group.len() / n;
            let mut pa = [[0.0f64; 3]; LANES];
            for i in (0..n).rev() {
                let (s, ui, d) = (axes[i], u[i], inv_d[i]);
                for (j, p) in pa.iter_mut().enumerate().take(k) {
                    let t = &mut group[j * n + i];
                    let r = *t - (p[0] + p[1] * s[1] + p[2] * s[2]);
                    *t = r;
                    let f = r * d;
                    p[0] += ui[0] * f;
                    p[1] += ui[1] * f;
                    p[2] += ui[2] * f;
                }
            }
            let mut a = [[0.0f64; 3]; LANES];
            for i in 0..n {
                let (s, vi, d) = (axes[i], v[i], inv_d[i]);
                for (j, q) in a.iter_mut().enumerate().take(k) {
                    let t = &mut group[j * n + i];
                    let y = (*t - (vi[0] * q[0] + vi[1] * q[1] + vi[2] * q[2])) * d;
                    *t = y;
                    q[0] += y;
                    q[1] += y * s[1];
                    q[2] += y * s[2];
                }
            }
        }
    }
}

impl<T: Scalar> Default for AbaFactor<T> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A factor of a random 7-joint chain with point masses and some armature.
    fn factor() -> AbaFactor<f64> {
        let mut x = 0.37_f64;
        let mut next = || {
            x = (x * 3.7 + 0.11).fract();
            x
        };
        let n = 7;
        let mut bodies = Vec::new();
        let mut axes = Vec::new();
        let mut p = [0.0, 0.0];
        for _ in 0..n {
            axes.push(joint_axis(p));
            p = [p[0] + 0.05 * next(), p[1] + 0.05 * (next() - 0.5)];
            let mut b = Inertia3::zero();
            b.add_point(p, 0.01 + next(), 0.0, 0.01 + next());
            bodies.push(b);
        }
        let armature: Vec<f64> = (0..n).map(|_| 1e-3 * next()).collect();
        let mut f = AbaFactor::new();
        f.factor(&bodies, &armature, &axes);
        f
    }

    /// A random 9-link chain: the general factor of its mass matrix, and the joint-frame one.
    fn mass_factors() -> (AbaFactor<f64>, MassFactor) {
        let mut x = 0.61_f64;
        let mut next = || {
            x = (x * 3.7 + 0.13).fract();
            x
        };
        let n = 9;
        let (mut rho, mut mr, mut d0, mut masses) = (vec![], vec![], vec![], vec![]);
        let (mut bodies, mut axes) = (vec![], vec![]);
        let mut p = [0.0, 0.0];
        for i in 0..n {
            axes.push(joint_axis(p));
            let link = [0.05 * (next() - 0.3), 0.05 * (next() - 0.5)];
            let c = next();
            let r = [c * link[0], c * link[1]];
            let (m, rot) = (0.01 + next(), if i % 2 == 0 { 0.0 } else { 1e-4 * next() });
            let mut b = Inertia3::zero();
            b.add_point([p[0] + r[0], p[1] + r[1]], m, 0.0, m);
            b.add_rotational(rot);
            bodies.push(b);
            rho.push(link);
            mr.push([-m * r[1], m * r[0]]);
            d0.push(m * (r[0] * r[0] + r[1] * r[1]) + rot);
            masses.push(m);
            p = [p[0] + link[0], p[1] + link[1]];
        }
        let mut general = AbaFactor::new();
        general.factor(&bodies, &vec![0.0; n], &axes);
        let mut mass = MassFactor::default();
        mass.factor(&rho, &mr, &d0, &masses);
        (general, mass)
    }

    #[test]
    fn the_joint_frame_mass_factor_solves_like_the_general_one() {
        let (general, mass) = mass_factors();
        let n = general.axes.len();
        for k in 0..5 {
            let tau: Vec<f64> = (0..n)
                .map(|i| (((i + 3 * k) * 7919) % 101) as f64 * 1e-3 - 0.05)
                .collect();
            let mut want = tau.clone();
            general.solve(&mut want);
            let mut acc = 0.0;
            for w in want.iter_mut() {
                acc += *w;
                *w = acc; // relative → absolute
            }
            let mut got = tau.clone();
            mass.solve(&mut got);
            let scale = want.iter().fold(0.0f64, |m, w| m.max(w.abs()));
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).abs() <= 1e-12 * scale, "{g} against {w}");
            }
        }
        // Several right-hand sides at once: the same bits as one at a time.
        for k in 1..=9 {
            let rhs: Vec<f64> = (0..k * n)
                .map(|i| ((i * 7919) % 101) as f64 - 50.0)
                .collect();
            let mut many = rhs.clone();
            mass.solve_many(&mut many, n);
            for (col, want) in rhs.chunks(n).zip(many.chunks(n)) {
                let mut one = col.to_vec();
                mass.solve(&mut one);
                assert_eq!(one, want, "{k} right-hand sides");
            }
        }
    }

    #[test]
    fn many_right_hand_sides_solve_like_one_at_a_time() {
        let f = factor();
        let n = f.axes.len();
        for k in 1..=9 {
            let rhs: Vec<f64> = (0..k * n)
                .map(|i| ((i * 7919) % 101) as f64 - 50.0)
                .collect();
            let mut many = rhs.clone();
            f.solve_many(&mut many, n);
            for (col, want) in rhs.chunks(n).zip(many.chunks(n)) {
                let mut one = col.to_vec();
                f.solve(&mut one);
                assert_eq!(one, want, "{k} right-hand sides");
            }
        }
    }
}
