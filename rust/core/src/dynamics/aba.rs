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
    /// `IA s`.
    #[inline]
    fn mul_vec_real(&self, s: [f64; 3]) -> [T; 3] {
        let m = &self.0;
        [
            m[0] * s[0] + m[1] * s[1] + m[2] * s[2],
            m[3] * s[0] + m[4] * s[1] + m[5] * s[2],
            m[6] * s[0] + m[7] * s[1] + m[8] * s[2],
        ]
    }
    /// `IAᵀ s`.
    #[inline]
    fn tmul_vec_real(&self, s: [f64; 3]) -> [T; 3] {
        let m = &self.0;
        [
            m[0] * s[0] + m[3] * s[1] + m[6] * s[2],
            m[1] * s[0] + m[4] * s[1] + m[7] * s[2],
            m[2] * s[0] + m[5] * s[1] + m[8] * s[2],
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
    /// term of joint i, `axes[i]` its motion vector.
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
            let u = ia.mul_vec_real(s);
            let v = ia.tmul_vec_real(s);
            let d = u[0] * s[0] + u[1] * s[1] + u[2] * s[2] + armature[i];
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
            let r = *t - (pa[0] * s[0] + pa[1] * s[1] + pa[2] * s[2]);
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
            a[0] += y * s[0];
            a[1] += y * s[1];
            a[2] += y * s[2];
        }
    }
}

/// One joint of [`AbaFactor::factor`] for link `i` of the mass matrix (paper Eq. 5): the body is
/// a point mass `m` at `x` with rotational inertia `inertia` and the joint, at `p`, has no
/// armature. `child` is the articulated inertia the links beyond pass on, and is replaced by
/// this link's. Returns `(S_i, U_i, V_i, 1/D_i)`. The same operations as the general recursion on
/// the body `add_point(x, m, 0, m)` + `add_rotational(inertia)`, without the products with the
/// structural zeros and ones (each of which is exact), so the same bits at far fewer operations.
#[inline(always)]
pub(crate) fn mass_step(
    child: &mut [f64; 9],
    p: [f64; 2],
    x: [f64; 2],
    m: f64,
    inertia: f64,
) -> ([f64; 3], [f64; 3], [f64; 3], f64) {
    let c = *child;
    let (my, mx) = (m * x[1], m * x[0]);
    let ia = [
        (m * (x[1] * x[1]) + m * (x[0] * x[0]) + inertia) + c[0],
        c[1] - my,
        mx + c[2],
        c[3] - my,
        m + c[4],
        c[5],
        mx + c[6],
        c[7],
        m + c[8],
    ];
    let (px, py) = (p[0], p[1]);
    let u = [
        (ia[0] + ia[1] * py) - ia[2] * px,
        (ia[3] + ia[4] * py) - ia[5] * px,
        (ia[6] + ia[7] * py) - ia[8] * px,
    ];
    let v = [
        (ia[0] + ia[3] * py) - ia[6] * px,
        (ia[1] + ia[4] * py) - ia[7] * px,
        (ia[2] + ia[5] * py) - ia[8] * px,
    ];
    let inv_d = 1.0 / ((u[0] + u[1] * py) - u[2] * px);
    for r in 0..3 {
        let ur = u[r] * inv_d;
        for k in 0..3 {
            child[3 * r + k] = ia[3 * r + k] - ur * v[k];
        }
    }
    ([1.0, py, -px], u, v, inv_d)
}

impl AbaFactor<f64> {
    /// Size the factor for `n` joints (the entries are left to be written).
    pub(crate) fn resize(&mut self, n: usize) {
        self.axes.resize(n, [0.0; 3]);
        self.u.resize(n, [0.0; 3]);
        self.v.resize(n, [0.0; 3]);
        self.inv_d.resize(n, 0.0);
    }

    /// [`AbaFactor::factor`] of the mass matrix (paper Eq. 5) of a chain with joints `joints`
    /// whose link i is a point mass `masses[i]` at `points[i]` with rotational inertia
    /// `inertias[i]` ([`mass_step`]; the same bits as the general recursion).
    pub fn factor_mass(
        &mut self,
        joints: &[[f64; 2]],
        points: &[[f64; 2]],
        masses: &[f64],
        inertias: &[f64],
    ) {
        let n = points.len();
        self.resize(n);
        let (joints, masses, inertias) = (&joints[..n], &masses[..n], &inertias[..n]);
        let mut child = [0.0; 9];
        for i in (0..n).rev() {
            let (s, u, v, inv_d) =
                mass_step(&mut child, joints[i], points[i], masses[i], inertias[i]);
            self.axes[i] = s;
            self.u[i] = u;
            self.v[i] = v;
            self.inv_d[i] = inv_d;
        }
    }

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
                    let r = *t - (p[0] * s[0] + p[1] * s[1] + p[2] * s[2]);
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
                    q[0] += y * s[0];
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

    #[test]
    fn the_mass_matrix_factor_is_the_general_one_bit_for_bit() {
        let mut x = 0.61_f64;
        let mut next = || {
            x = (x * 3.7 + 0.13).fract();
            x
        };
        let n = 9;
        let (mut joints, mut points, mut masses, mut inertias) = (vec![], vec![], vec![], vec![]);
        let (mut bodies, mut axes) = (vec![], vec![]);
        let mut p = [0.0, 0.0];
        for i in 0..n {
            joints.push(p);
            axes.push(joint_axis(p));
            let q = [p[0] + 0.05 * (next() - 0.3), p[1] + 0.05 * (next() - 0.5)];
            let c = next();
            let xm = [p[0] + c * (q[0] - p[0]), p[1] + c * (q[1] - p[1])];
            let (m, rot) = (0.01 + next(), if i % 2 == 0 { 0.0 } else { 1e-4 * next() });
            let mut b = Inertia3::zero();
            b.add_point(xm, m, 0.0, m);
            b.add_rotational(rot);
            bodies.push(b);
            points.push(xm);
            masses.push(m);
            inertias.push(rot);
            p = q;
        }
        let mut general = AbaFactor::new();
        general.factor(&bodies, &vec![0.0; n], &axes);
        let mut mass = AbaFactor::new();
        mass.factor_mass(&joints, &points, &masses, &inertias);
        assert_eq!(general.axes, mass.axes);
        assert_eq!(general.u, mass.u);
        assert_eq!(general.v, mass.v);
        assert_eq!(general.inv_d, mass.inv_d);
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
