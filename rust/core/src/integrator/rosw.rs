//! Rang & Angermann's Rosenbrock-W method ROS34PW2 for the smooth phases between contact events.
//!
//! Why a Rosenbrock-W method there: a DIRK step (sdirk.rs) solves five implicit stages by Newton,
//! two to three iterations each, about 15 right-hand sides and as many structured solves per step.
//! A Rosenbrock method is linearly implicit: each of its four stages takes one right-hand side and
//! one solve with the same factorisation, and no iteration. A *W*-method keeps its order with any
//! matrix in place of the Jacobian, so the structured O(N) matrix of newton.rs (the stiff parts of
//! J: damping, springs, the mass matrix frozen at the step start) is exactly what it needs, and
//! the matrix may be reused over steps.
//!
//! ROS34PW2 (J. Rang, L. Angermann, BIT 45 (2005) 761-787): 4 stages, order 3 as a W-method with an
//! embedded order-2 estimate, L-stable and stiffly accurate. The coefficients are those of the
//! paper, in the (α, Γ) form; the stepper runs the transformed form of Hairer & Wanner (Solving
//! ODEs II, §IV.7, eq. 7.25), which needs only solves with `(1/(hγ) − A)` and never `A` itself:
//!   (1/(hγ) − A) u_i = f(t + α_i h, y + Σ_j a_ij u_j) + Σ_j (c_ij / h) u_j + γ_i h f_t,
//!   y₁ = y + Σ m_i u_i,   error = Σ (m_i − m̂_i) u_i.
//!
//! The angle rows. The structured solve eliminates x_θ = (r_θ + x_ω)/λ, and for r_θ ≠ 0 it takes
//! the θ-derivative of the accelerations along r_θ by one finite-difference right-hand side. Without
//! joint springs and contacts that derivative holds only velocity-product terms, which are not
//! stiff; the stepper then solves with r_θ = 0 and adds r_θ/λ to x_θ afterwards. That is the exact
//! inverse of `λ − A` with `A = [[0, I], [0, −M⁻¹B]]`, a legitimate W-matrix, and saves one
//! right-hand side per stage. With joint springs or contacts the full solve is used.
//!
//! Dense output is the DIRK steppers' cubic Hermite interpolant through (y, f) at both ends of the
//! step; f at the new point is the next step's first stage, so it costs nothing extra.

use super::system::{initial_step, record_dominant, rms, ErrorWeights, StepFailure, System};
use crate::aba::AbaFactor;
use crate::newton::{Jacobian, Scratch};
use crate::params::Torque;
use crate::sdirk::Hermite;

/// Stages of ROS34PW2.
pub const STAGES: usize = 4;

/// A Rosenbrock(-W) method in the (α, Γ) form of Hairer & Wanner (§IV.7, eq. 7.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RosTableau {
    /// Diagonal of Γ.
    pub gamma: f64,
    /// Strictly lower α.
    pub alpha: [[f64; STAGES]; STAGES],
    /// Strictly lower part of Γ.
    pub gamma_off: [[f64; STAGES]; STAGES],
    pub b: [f64; STAGES],
    /// Embedded (order one less) weights.
    pub b_hat: [f64; STAGES],
    /// Order of the embedded method + 1 (the controller's exponent is −1/this).
    pub est_order: f64,
}

/// ROS34PW2 (Rang & Angermann 2005, Table 4.1 of the paper; γ = 0.435866521508459, the L-stable
/// root of the order-3 stability polynomial).
pub const ROS34PW2: RosTableau = RosTableau {
    gamma: 4.358_665_215_084_590e-1,
    alpha: [
        [0.0; 4],
        [8.717_330_430_169_180e-1, 0.0, 0.0, 0.0],
        [8.445_706_001_536_942e-1, -1.129_906_423_648_418e-1, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ],
    gamma_off: [
        [0.0; 4],
        [-8.717_330_430_169_180e-1, 0.0, 0.0, 0.0],
        [-9.033_805_701_304_408e-1, 5.418_067_238_809_533e-2, 0.0, 0.0],
        [
            2.421_238_070_609_535e-1,
            -1.223_250_583_904_515,
            5.452_602_553_351_021e-1,
            0.0,
        ],
    ],
    b: [
        2.421_238_070_609_535e-1,
        -1.223_250_583_904_515,
        1.545_260_255_335_102,
        4.358_665_215_084_590e-1,
    ],
    b_hat: [
        3.781_090_314_581_937e-1,
        -9.604_229_221_242_318e-2,
        0.5,
        2.179_332_607_542_295e-1,
    ],
    est_order: 3.0,
};

/// The tableau in the transformed variables u = Γ k, which the stepper runs.
#[derive(Debug, Clone, Copy)]
struct Transformed {
    gamma: f64,
    /// a = α Γ⁻¹ (strictly lower).
    a: [[f64; STAGES]; STAGES],
    /// c = diag(1/γ) − Γ⁻¹ (strictly lower).
    c: [[f64; STAGES]; STAGES],
    /// Stage times α_i = Σ_j α_ij.
    alpha_sum: [f64; STAGES],
    /// γ_i = Σ_j Γ_ij (the f_t coefficients).
    gamma_sum: [f64; STAGES],
    /// m = bᵀ Γ⁻¹ and m − m̂.
    m: [f64; STAGES],
    m_err: [f64; STAGES],
    est_order: f64,
}

impl Transformed {
    fn of(t: &RosTableau) -> Transformed {
        let s = STAGES;
        let mut g = [[0.0; STAGES]; STAGES];
        for i in 0..s {
            for j in 0..i {
                g[i][j] = t.gamma_off[i][j];
            }
            g[i][i] = t.gamma;
        }
        // Γ⁻¹ by forward substitution (lower triangular).
        let mut gi = [[0.0; STAGES]; STAGES];
        for col in 0..s {
            for i in 0..s {
                let mut v = if i == col { 1.0 } else { 0.0 };
                for (j, gij) in g[i].iter().enumerate().take(i) {
                    v -= gij * gi[j][col];
                }
                gi[i][col] = v / g[i][i];
            }
        }
        let mut a = [[0.0; STAGES]; STAGES];
        let mut c = [[0.0; STAGES]; STAGES];
        let mut alpha_sum = [0.0; STAGES];
        let mut gamma_sum = [0.0; STAGES];
        let mut m = [0.0; STAGES];
        let mut m_hat = [0.0; STAGES];
        for i in 0..s {
            for j in 0..s {
                let mut v = 0.0;
                for (k, aik) in t.alpha[i].iter().enumerate() {
                    v += aik * gi[k][j];
                }
                a[i][j] = v;
                if j < i {
                    c[i][j] = -gi[i][j];
                }
                m[i] += t.b[j] * gi[j][i];
                m_hat[i] += t.b_hat[j] * gi[j][i];
            }
            alpha_sum[i] = t.alpha[i].iter().sum();
            gamma_sum[i] = g[i].iter().sum();
        }
        let mut m_err = [0.0; STAGES];
        for i in 0..s {
            m_err[i] = m[i] - m_hat[i];
        }
        Transformed {
            gamma: t.gamma,
            a,
            c,
            alpha_sum,
            gamma_sum,
            m,
            m_err,
            est_order: t.est_order,
        }
    }
}

const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 5.0;

/// The integrator state. Every buffer lives here, so a step allocates nothing.
pub struct RosW {
    pub t: f64,
    pub y: Vec<f64>,
    f: Vec<f64>,
    h: f64,
    pub dense: Option<Hermite>,
    weights: ErrorWeights,
    max_step: f64,
    err_old: Option<f64>,
    /// Constant step without error control (for convergence-order checks).
    fixed_step: Option<f64>,
    tab: Transformed,
    jac: Jacobian,
    /// The Jacobian snapshot is of the current step start.
    jac_current: bool,
    fac: AbaFactor<f64>,
    scratch: Scratch<f64>,
    u: [Vec<f64>; STAGES],
    ystage: Vec<f64>,
    fstage: Vec<f64>,
    ynew: Vec<f64>,
    fnew: Vec<f64>,
    ft: Vec<f64>,
    rth: Vec<f64>,
    scale: Vec<f64>,
    err: Vec<f64>,
    /// Experimental: a dense finite-difference Jacobian, refreshed every `dense_every` steps.
    dense_every: usize,
    dense_age: usize,
    dense_j: Option<nalgebra::DMatrix<f64>>,
    dense_lu: Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>>,
}

impl RosW {
    /// Start at (t0, y0); `h0` a suggested first step (≤ 0: the starting-step heuristic). `atol` holds
    /// one absolute tolerance per component (see `ErrorWeights`).
    pub fn new(
        sys: &mut System,
        t0: f64,
        y0: Vec<f64>,
        rtol: f64,
        atol: Vec<f64>,
        max_step: f64,
        h0: f64,
    ) -> RosW {
        let d = y0.len();
        let mut f = vec![0.0; d];
        sys.rhs(t0, &y0, &mut f);
        let h = if h0 > 0.0 {
            h0
        } else {
            initial_step(sys, t0, &y0, &f, rtol, &atol, max_step)
        };
        let z = || vec![0.0; d];
        RosW {
            t: t0,
            y: y0,
            f,
            h: h.min(max_step),
            dense: None,
            weights: ErrorWeights {
                n: sys.model.n,
                rtol,
                atol,
            },
            max_step,
            err_old: None,
            fixed_step: None,
            tab: Transformed::of(&ROS34PW2),
            jac: Jacobian::default(),
            jac_current: false,
            fac: AbaFactor::new(),
            scratch: Scratch::default(),
            u: [z(), z(), z(), z()],
            ystage: z(),
            fstage: z(),
            ynew: z(),
            fnew: z(),
            ft: Vec::new(),
            rth: Vec::new(),
            scale: z(),
            err: z(),
            dense_every: std::env::var("ROSW_DENSE")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(0),
            dense_age: usize::MAX,
            dense_j: None,
            dense_lu: None,
        }
    }

    /// Use another tableau (the default is [`ROS34PW2`]; tests use this to check the form).
    pub fn with_tableau(mut self, tab: RosTableau) -> Self {
        self.tab = Transformed::of(&tab);
        self
    }

    /// Switch off error control: every step is `h` (for verifying the order of the method).
    pub fn with_fixed_step(mut self, h: f64) -> Self {
        self.fixed_step = Some(h);
        self.h = h;
        self
    }

    /// The step size the controller proposes next.
    pub fn next_step(&self) -> f64 {
        self.h
    }

    /// Solve `(λ − A) x = r` in place (see the module comment for the angle rows).
    fn solve(&mut self, sys: &mut System, lambda: f64, r: &mut [f64], cheap_theta: bool) {
        let n = sys.model.n;
        if let Some(lu) = &self.dense_lu {
            let mut v = nalgebra::DVector::from_column_slice(r);
            lu.solve_mut(&mut v);
            r.copy_from_slice(v.as_slice());
            return;
        }
        if cheap_theta {
            self.rth.clear();
            self.rth.extend_from_slice(&r[..n]);
            r[..n].fill(0.0);
        }
        self.jac.solve_with(
            sys.model,
            lambda,
            &self.fac,
            r,
            &mut sys.ws,
            &mut self.scratch,
        );
        if cheap_theta {
            let inv = 1.0 / lambda;
            for (x, rt) in r[..n].iter_mut().zip(&self.rth) {
                *x += rt * inv;
            }
        }
    }

    /// One accepted step towards `t_bound` (never past it).
    pub fn step(&mut self, sys: &mut System, t_bound: f64) -> Result<(), StepFailure> {
        let d = self.y.len();
        let n = sys.model.n;
        let contacts = sys.active.len();
        let t = self.t;
        let min_step = 10.0 * (t.abs() * f64::EPSILON).max(1e-300);
        let mut h = self.h.min(self.max_step);
        let cheap_theta = std::env::var_os("ROSW_FD").is_none() && sys.active.is_empty() && sys.model.stiffness.iter().all(|&k| k == 0.0);
        let torque_varies = !matches!(sys.model.torque, Torque::Constant(_));
        let tab = self.tab;
        let mut rejected_here = false;
        if self.dense_every > 0 && (self.dense_j.is_none() || self.dense_age >= self.dense_every) {
            let mut j = nalgebra::DMatrix::zeros(d, d);
            let mut yp = self.y.clone();
            let mut fp = vec![0.0; d];
            for k in 0..d {
                let e = 1.5e-8 * self.y[k].abs().max(1e-3);
                yp[k] = self.y[k] + e;
                sys.rhs(t, &yp, &mut fp);
                for i in 0..d {
                    j[(i, k)] = (fp[i] - self.f[i]) / e;
                }
                yp[k] = self.y[k];
            }
            self.dense_j = Some(j);
            self.dense_age = 0;
            sys.stats.jacobian_evaluations += 1;
        }
        if !self.jac_current && self.dense_every == 0 {
            // The matrix is taken at the step start, where y and f are known; a W-method keeps
            // its order with it for every attempt of this step.
            self.jac
                .update(sys.model, &self.y, &self.f, &sys.active, &mut sys.ws);
            sys.stats.jacobian_evaluations += 1;
            self.jac_current = true;
        }
        loop {
            if h < min_step {
                return Err(StepFailure::TooSmall { h });
            }
            let t_new = if t + h > t_bound { t_bound } else { t + h };
            h = t_new - t;
            let lambda = 1.0 / (h * tab.gamma);
            if let Some(j) = &self.dense_j {
                let mut w = -j.clone();
                for k in 0..d {
                    w[(k, k)] += lambda;
                }
                self.dense_lu = Some(w.lu());
            } else {
                self.jac
                    .factor_into(sys.model, lambda, &mut self.fac, &mut self.scratch);
            }
            sys.stats.factorizations += 1;
            if torque_varies {
                // The torque is linear inside a segment (breakpoints restart it), so f is affine
                // in t there and this difference is its exact time derivative.
                self.ft.resize(d, 0.0);
                sys.rhs(t_new, &self.y, &mut self.ft);
                for (a, b) in self.ft.iter_mut().zip(&self.f) {
                    *a = (*a - b) / h;
                }
            }
            let mut finite = true;
            for i in 0..STAGES {
                // Stage value y + Σ a_ij u_j and its right-hand side (stage 1: f at the start).
                let fi: &[f64] = if i == 0 {
                    &self.f
                } else {
                    self.ystage.copy_from_slice(&self.y);
                    for j in 0..i {
                        let w = tab.a[i][j];
                        if w != 0.0 {
                            for (s, u) in self.ystage.iter_mut().zip(&self.u[j]) {
                                *s += w * u;
                            }
                        }
                    }
                    sys.rhs(t + tab.alpha_sum[i] * h, &self.ystage, &mut self.fstage);
                    &self.fstage
                };
                let mut r = std::mem::take(&mut self.u[i]);
                r.copy_from_slice(fi);
                for j in 0..i {
                    let w = tab.c[i][j] / h;
                    for (x, u) in r.iter_mut().zip(&self.u[j]) {
                        *x += w * u;
                    }
                }
                if torque_varies && tab.gamma_sum[i] != 0.0 {
                    let w = tab.gamma_sum[i] * h;
                    for (x, ft) in r.iter_mut().zip(&self.ft) {
                        *x += w * ft;
                    }
                }
                self.solve(sys, lambda, &mut r, cheap_theta);
                finite &= r.iter().all(|v| v.is_finite());
                self.u[i] = r;
                if !finite {
                    break;
                }
            }
            if !finite {
                sys.stats.rejected(false);
                h *= 0.25;
                rejected_here = true;
                continue;
            }
            self.ynew.copy_from_slice(&self.y);
            self.err.fill(0.0);
            for i in 0..STAGES {
                let (m, me) = (tab.m[i], tab.m_err[i]);
                for ((yn, e), u) in self.ynew.iter_mut().zip(self.err.iter_mut()).zip(&self.u[i]) {
                    *yn += m * u;
                    *e += me * u;
                }
            }
            self.weights.fill(&self.y, &self.ynew, &mut self.scale);
            let e = rms(&self.err, &self.scale);
            record_dominant(&self.err, &self.scale, n, &mut sys.stats);
            if self.fixed_step.is_none() && (!e.is_finite() || e > 1.0) {
                sys.stats.rejected(false);
                let fac = if e.is_finite() {
                    (SAFETY * e.powf(-1.0 / tab.est_order)).max(MIN_FACTOR)
                } else {
                    MIN_FACTOR
                };
                h *= fac;
                rejected_here = true;
                continue;
            }
            // Accept. PI-flavoured controller (Gustafsson), as the DIRK steppers.
            let mut fac = SAFETY * e.max(1e-10).powf(-1.0 / tab.est_order);
            if let Some(eo) = self.err_old {
                fac *= (eo.max(1e-10) / e.max(1e-10)).powf(0.08).min(2.0);
            }
            let fac = fac.clamp(MIN_FACTOR, if rejected_here { 1.0 } else { MAX_FACTOR });
            sys.rhs(t_new, &self.ynew, &mut self.fnew);
            sys.stats.accepted(h, contacts);
            let dense = self.dense.get_or_insert_with(Hermite::default);
            dense.t_old = t;
            dense.h = h;
            copy_into(&mut dense.y0, &self.y);
            copy_into(&mut dense.f0, &self.f);
            copy_into(&mut dense.y1, &self.ynew);
            copy_into(&mut dense.f1, &self.fnew);
            self.y.copy_from_slice(&self.ynew);
            self.f.copy_from_slice(&self.fnew);
            self.t = t_new;
            self.err_old = Some(e);
            self.jac_current = false;
            self.dense_age = self.dense_age.saturating_add(1);
            let h_next = (h * fac).min(self.max_step);
            self.h = self.fixed_step.unwrap_or(h_next);
            return Ok(());
        }
    }
}

#[inline]
fn copy_into(dst: &mut Vec<f64>, src: &[f64]) {
    dst.clear();
    dst.extend_from_slice(src);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;
    use crate::params::{Chain, ContactLaw, MassModel};
    use crate::radau::SolverStats;

    fn tip_fixed(h: f64, t_end: f64, links: usize, mass_model: MassModel) -> [f64; 2] {
        let chain = Chain::uniform(links, 0.16, 0.012, mass_model, 2e-3, 0.01).unwrap();
        let model = Model::new(
            &chain,
            &[],
            ContactLaw::default(),
            [0.0, 0.0],
            Torque::Constant(0.01),
        )
        .unwrap();
        let mut sys = System {
            model: &model,
            active: Vec::new(),
            ws: model.workspace(),
            stats: SolverStats::default(),
        };
        let mut y0: Vec<f64> = (0..links).map(|i| 0.3 * i as f64).collect();
        y0.extend((0..links).map(|i| 2.0 - i as f64));
        let n = y0.len();
        let mut st = RosW::new(&mut sys, 0.0, y0, 1e-12, vec![1e-14; n], f64::INFINITY, h)
            .with_fixed_step(h);
        while st.t < t_end - 1e-12 {
            st.step(&mut sys, t_end).unwrap();
        }
        let mut ws = model.workspace();
        model.kinematics(&st.y[..links], &mut ws);
        ws.joints[links]
    }

    #[test]
    fn fixed_step_error_falls_with_the_third_power_of_h() {
        let t_end = 0.1;
        let reference = tip_fixed(1e-3 / 16.0, t_end, 4, MassModel::Rod);
        let errs: Vec<f64> = [1e-2, 5e-3, 2.5e-3]
            .iter()
            .map(|&h| {
                let p = tip_fixed(h, t_end, 4, MassModel::Rod);
                ((p[0] - reference[0]).powi(2) + (p[1] - reference[1]).powi(2)).sqrt()
            })
            .collect();
        let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        eprintln!("ROS34PW2 fixed-step errors {errs:?}, observed orders {orders:?}");
        for p in orders {
            assert!(p > 2.6 && p < 3.6, "observed order {p} (errors {errs:?})");
        }
    }
}
