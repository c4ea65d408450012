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
