//! Variable-order BDF (the numerical differentiation formulas, NDF, of orders 1–5) for the smooth
//! phases between contact events, following SciPy's `solve_ivp(method="BDF")` step for step
//! (Shampine & Reichelt, "The MATLAB ODE Suite", SIAM J. Sci. Comput. 18 (1997); the quasi-constant
//! step form with backward differences D rescaled when the step changes).
//!
//! Why BDF there: a step is one implicit solve, not five stages. Its Newton iteration keeps one
//! Jacobian snapshot over many steps and refreshes it only when Newton fails with a stale one;
//! the structured O(N) matrix of newton.rs is re-factored (about one right-hand side's cost)
//! whenever the step or the order changes.
//!
//! The angle rows `θ − c ω = ψ_θ + ...` are linear: the iterate satisfies them exactly (as the DIRK
//! stages do), so the residual's θ part is zero and the structured solve needs no
//! finite-difference θ-derivative.

use super::step_control::StepControl;
use super::system::{
    record_dominant_of, rms, start_rhs_and_step, ErrorWeights, StepFailure, System,
};
use crate::dynamics::aba::AbaFactor;
use crate::integrator::newton::{Jacobian, Scratch};
use crate::integrator::stepper::impl_stepper;

/// Highest order.
pub const MAX_ORDER: usize = 5;
const NEWTON_MAXITER: usize = 4;
const MIN_FACTOR: f64 = 0.2;
/// Solves in a row accepted after one Newton iteration on a carried rate before one more
/// iteration re-measures the rate.
const RATE_REUSE: usize = 4;
const MAX_FACTOR: f64 = 10.0;
/// Klopfenstein–Shampine NDF coefficients κ (SciPy's, order 1..5; index 0 unused).
const KAPPA: [f64; MAX_ORDER + 1] = [0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0];
const ROWS: usize = MAX_ORDER + 3;

#[derive(Debug, Clone, Copy)]
struct Coeffs {
    gamma: [f64; MAX_ORDER + 1],
    alpha: [f64; MAX_ORDER + 1],
    error_const: [f64; MAX_ORDER + 1],
}

fn coeffs() -> Coeffs {
    let mut gamma = [0.0; MAX_ORDER + 1];
    for k in 1..=MAX_ORDER {
        gamma[k] = gamma[k - 1] + 1.0 / k as f64;
    }
    let mut alpha = [0.0; MAX_ORDER + 1];
    let mut error_const = [0.0; MAX_ORDER + 1];
    for k in 0..=MAX_ORDER {
        alpha[k] = (1.0 - KAPPA[k]) * gamma[k];
        error_const[k] = KAPPA[k] * gamma[k] + 1.0 / (k as f64 + 1.0);
    }
    Coeffs {
        gamma,
        alpha,
        error_const,
    }
}

type Square = [[f64; MAX_ORDER + 1]; MAX_ORDER + 1];

/// SciPy's `compute_R`: the matrix that re-expresses backward differences of order `order` for a
/// step scaled by `factor`.
fn compute_r(order: usize, factor: f64) -> Square {
    let mut m = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
    for j in 0..=order {
        m[0][j] = 1.0;
    }
    for i in 1..=order {
        for j in 1..=order {
            m[i][j] = (i as f64 - 1.0 - factor * j as f64) / i as f64;
        }
    }
    for i in 1..=order {
        for j in 0..=order {
            m[i][j] *= m[i - 1][j];
        }
    }
    m
}

/// `compute_r(order, 1)` of every order (index 0 unused): the constant half of `change_d`'s
/// product.
fn unit_r() -> [Square; MAX_ORDER + 1] {
    std::array::from_fn(|order| compute_r(order, 1.0))
}

/// Rescale the differences (rows `0..=order` of `d`, `dim` values each, row-major) for a step
/// multiplied by `factor`; `u` is `compute_r(order, 1)` and `tmp` scratch.
fn change_d(d: &mut [f64], dim: usize, order: usize, factor: f64, u: &Square, tmp: &mut Vec<f64>) {
    let r = compute_r(order, factor);
    let mut ru = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
    for i in 0..=order {
        for j in 0..=order {
            ru[i][j] = (0..=order).map(|k| r[i][k] * u[k][j]).sum();
        }
    }
    let rows = (order + 1) * dim;
    tmp.clear();
    tmp.resize(rows, 0.0);
    for (i, row) in tmp.chunks_exact_mut(dim).enumerate() {
        for (k, dk) in d[..rows].chunks_exact(dim).enumerate() {
            let w = ru[k][i];
            for (x, v) in row.iter_mut().zip(dk) {
                *x += w * v;
            }
        }
    }
    d[..rows].copy_from_slice(tmp);
}

/// Dense output of the last step: the polynomial through the last `order + 1` points.
#[derive(Debug, Clone, Default)]
pub struct BdfDense {
    pub t_old: f64,
    t: f64,
    h: f64,
    order: usize,
    /// The differences D_0 … D_order, `dim` values each, row-major.
    d: Vec<f64>,
}

impl BdfDense {
    /// The whole state at `t` in [t_old, t_new].
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        let dim = out.len();
        let mut rows = self.d.chunks_exact(dim);
        out.copy_from_slice(rows.next().expect("D_0"));
        let mut p = 1.0;
        for (j, row) in rows.enumerate().take(self.order) {
            // (t − t_shift_j) / denom_j with t_shift_j = t_new − j h, denom_j = (j + 1) h.
            p *= (t - (self.t - j as f64 * self.h)) / ((j as f64 + 1.0) * self.h);
            for (o, v) in out.iter_mut().zip(row) {
                *o += p * v;
            }
        }
    }
}

/// The integrator state. Every buffer lives here, so a step allocates nothing once grown.
pub struct Bdf {
    pub t: f64,
    pub y: Vec<f64>,
    h_abs: f64,
    pub dense: Option<BdfDense>,
    weights: ErrorWeights,
    max_step: f64,
    control: StepControl,
    newton_tol: f64,
    co: Coeffs,
    order: usize,
    n_equal_steps: usize,
    /// The differences D_0 … D_{MAX_ORDER + 2}, `dim` values each, row-major.
    d: Vec<f64>,
    dim: usize,
    /// `compute_r(order, 1)` of every order.
    unit_r: [Square; MAX_ORDER + 1],
    jac: Jacobian,
    /// Whether `jac` has been taken during the current step (SciPy's `current_jac`).
    have_jac: bool,
    /// The last measured Newton contraction rate with the current Jacobian (NaN: none), the `c`
    /// it was measured at, and how many solves since accepted after one iteration on it.
    rate: f64,
    rate_c: f64,
    rate_uses: usize,
    /// The shift the factor is for (NaN: none).
    fac_lambda: f64,
    fac: AbaFactor<f64>,
    scratch: Scratch<f64>,
    ypred: Vec<f64>,
    psi: Vec<f64>,
    ycur: Vec<f64>,
    dcur: Vec<f64>,
    fcur: Vec<f64>,
    dy: Vec<f64>,
    scale: Vec<f64>,
    tmp: Vec<f64>,
    /// Constant step and order, no error control (for verifying the order of the formulas).
    fixed: bool,
}

impl Bdf {
    /// Start at (t0, y0); `h0` a suggested first step (≤ 0: the starting-step heuristic). `atol`
    /// holds one absolute tolerance per component (see `ErrorWeights`).
    pub fn new(
        sys: &mut System,
        t0: f64,
        y0: Vec<f64>,
        rtol: f64,
        atol: Vec<f64>,
        max_step: f64,
        h0: f64,
    ) -> Bdf {
        let dim = y0.len();
        let (f, h) = start_rhs_and_step(sys, t0, &y0, rtol, &atol, max_step, h0);
        let h = h.min(max_step);
        let mut d = vec![0.0; ROWS * dim];
        d[..dim].copy_from_slice(&y0);
        for (x, v) in d[dim..2 * dim].iter_mut().zip(&f) {
            *x = v * h;
        }
        let mut jac = Jacobian::default();
        jac.update(sys.model, &y0, &f, &sys.active, &mut sys.ws);
        sys.stats.jacobian_evaluations += 1;
        let z = || vec![0.0; dim];
        Bdf {
            t: t0,
            y: y0,
            h_abs: h,
            dense: None,
            weights: ErrorWeights {
                n: sys.model.n,
                rtol,
                atol,
            },
            max_step,
            control: StepControl::new(MIN_FACTOR, MAX_FACTOR),
            newton_tol: (10.0 * f64::EPSILON / rtol).max(0.03f64.min(rtol.sqrt())),
            co: coeffs(),
            order: 1,
            n_equal_steps: 0,
            d,
            dim,
            unit_r: unit_r(),
            jac,
            have_jac: true,
            rate: f64::NAN,
            rate_c: f64::NAN,
            rate_uses: 0,
            fac_lambda: f64::NAN,
            fac: AbaFactor::new(),
            scratch: Scratch::default(),
            ypred: z(),
            psi: z(),
            ycur: z(),
            dcur: z(),
            fcur: f,
            dy: z(),
            scale: z(),
            tmp: Vec::new(),
            fixed: false,
        }
    }

    /// Constant step `h` and order `order` from an exact history `hist` (y at t − order·h, …,
    /// t − h, t, oldest first), without error control: for verifying the formulas' order.
    pub fn with_fixed_history(mut self, h: f64, order: usize, hist: &[Vec<f64>]) -> Self {
        assert!(hist.len() == order + 1 && (1..=MAX_ORDER).contains(&order));
        // D[j] = ∇^j y_n, the backward differences at the constant step.
        let dim = self.dim;
        let mut level: Vec<Vec<f64>> = hist.to_vec();
        for j in 0..=order {
            self.d[j * dim..(j + 1) * dim].copy_from_slice(level.last().expect("non-empty"));
            level = level
                .windows(2)
                .map(|w| w[1].iter().zip(&w[0]).map(|(a, b)| a - b).collect())
                .collect();
        }
        self.d[(order + 1) * dim..].fill(0.0);
        self.y.copy_from_slice(&hist[order]);
        self.h_abs = h;
        self.order = order;
        self.fixed = true;
        self
    }

    /// The step size proposed for the next step.
    pub fn next_step(&self) -> f64 {
        self.h_abs
    }

    /// The current order (1..=5).
    pub fn order(&self) -> usize {
        self.order
    }

    /// Set the θ part of the iterate so that the linear angle rows hold exactly:
    /// d_θ = c ω − ψ_θ, θ = θ_pred + d_θ.
    fn angle_rows(&mut self, n: usize, c: f64) {
        let (theta, omega) = self.ycur.split_at_mut(n);
        let rows = self.dcur[..n].iter_mut().zip(theta).zip(&omega[..n]);
        for (((d, th), &w), (&p, &tp)) in rows.zip(self.psi[..n].iter().zip(&self.ypred[..n])) {
            *d = c * w - p;
            *th = tp + *d;
        }
    }

    /// Add the correction's rate and slip part to the iterate and to d (the angle part then
    /// follows from `angle_rows`).
    fn add_correction(&mut self, n: usize) {
        let rows = self.ycur[n..].iter_mut().zip(&mut self.dcur[n..]);
        for ((y, d), &v) in rows.zip(&self.dy[n..]) {
            *y += v;
            *d += v;
        }
    }

    /// SciPy's `solve_bdf_system`: Newton on `c f(y) − ψ − d = 0`, `y = y_pred + d`.
    /// Returns (converged, iterations).
    fn newton(&mut self, sys: &mut System, t_new: f64, c: f64) -> (bool, usize) {
        let n = sys.model.n;
        let lambda = 1.0 / c;
        self.ycur.copy_from_slice(&self.ypred);
        self.dcur.fill(0.0);
        self.angle_rows(n, c);
        let mut dy_norm_old: Option<f64> = None;
        // The fixed-step order check iterates to the rounding level.
        let maxiter = if self.fixed { 30 } else { NEWTON_MAXITER };
        for k in 0..maxiter {
            sys.rhs(t_new, &self.ycur, &mut self.fcur);
            if !self.fcur.iter().fold(true, |ok, v| ok & v.is_finite()) {
                return (false, k + 1);
            }
            // (I − cJ) dy = c f − ψ − d  ⇔  (λ − J) dy = λ (c f − ψ − d); θ part exactly 0.
            self.dy[..n].fill(0.0);
            let rows = self.dy[n..].iter_mut().zip(&self.fcur[n..]);
            for ((x, &f), (&p, &d)) in rows.zip(self.psi[n..].iter().zip(&self.dcur[n..])) {
                *x = lambda * (c * f - p - d);
            }
            self.jac.solve_with(
                sys.model,
                lambda,
                &self.fac,
                &mut self.dy,
                &mut sys.ws,
                &mut self.scratch,
            );
            let dy_norm = rms(&self.dy, &self.scale);
            if !dy_norm.is_finite() {
                return (false, k + 1);
            }
            let rate = dy_norm_old.map(|old| dy_norm / old);
            if k == 0 && !self.fixed && self.rate.is_finite() && self.rate_uses < RATE_REUSE {
                // One iteration suffices when the rate last measured with this Jacobian
                // (scaled up with c: the contraction grows with c ‖J − J̃‖) bounds the
                // remaining error below the tolerance.
                let r = self.rate * (c / self.rate_c).max(1.0);
                if r < 1.0 && r / (1.0 - r) * dy_norm < self.newton_tol {
                    self.add_correction(n);
                    self.angle_rows(n, c);
                    self.rate_uses += 1;
                    return (true, 1);
                }
            }
            if let Some(r) = rate {
                self.rate = r;
                self.rate_c = c;
                self.rate_uses = 0;
                if r >= 1.0 || r.powi((maxiter - k) as i32) / (1.0 - r) * dy_norm > self.newton_tol
                {
                    return (false, k + 1);
                }
            }
            self.add_correction(n);
            self.angle_rows(n, c);
            if dy_norm == 0.0 || rate.is_some_and(|r| r / (1.0 - r) * dy_norm < self.newton_tol) {
                return (true, k + 1);
            }
            dy_norm_old = Some(dy_norm);
        }
        (false, maxiter)
    }

    fn factor(&mut self, sys: &mut System, lambda: f64) {
        if self.fac_lambda != lambda {
            self.jac
                .factor_into(sys.model, lambda, &mut self.fac, &mut self.scratch);
            sys.stats.factorizations += 1;
            self.fac_lambda = lambda;
        }
    }

    fn rescale(&mut self, factor: f64) {
        let order = self.order;
        let u = &self.unit_r[order];
        change_d(&mut self.d, self.dim, order, factor, u, &mut self.tmp);
        self.n_equal_steps = 0;
    }

    /// One accepted step towards `t_bound` (never past it).
    pub fn step(&mut self, sys: &mut System, t_bound: f64) -> Result<(), StepFailure> {
        let contacts = sys.active.len();
        let t = self.t;
        let min_step = StepControl::min_step(t);
        let mut h_abs = self.h_abs;
        if h_abs > self.max_step {
            self.rescale(self.max_step / h_abs);
            h_abs = self.max_step;
        } else if h_abs < min_step {
            self.rescale(min_step / h_abs);
            h_abs = min_step;
        }
        let order = self.order;
        self.have_jac = false;
        let (t_new, error_norm, safety) = loop {
            if h_abs < min_step {
                return Err(StepFailure::TooSmall { h: h_abs });
            }
            let (t_new, h, cut) = StepControl::clip(t, h_abs, t_bound);
            if cut {
                self.rescale((t_new - t) / h_abs);
            }
            h_abs = h;
            self.predict(order);
            let c = h / self.co.alpha[order];
            let (converged, iters) = self.solve_implicit(sys, t_new, c);
            if !converged {
                sys.stats.newton_failures += 1;
                sys.stats.rejected(true);
                h_abs *= 0.5;
                self.rescale(0.5);
                continue;
            }
            let safety = StepControl::newton_safety(NEWTON_MAXITER, iters);
            let error_norm = self.error_norm(sys, order);
            if !self.fixed && (!error_norm.is_finite() || error_norm > 1.0) {
                sys.stats.rejected(false);
                let elementary = StepControl::elementary(error_norm, order as f64 + 1.0);
                let factor = self.control.rejected(error_norm, safety, elementary);
                h_abs *= factor;
                self.rescale(factor);
                continue;
            }
            break (t_new, error_norm, safety);
        };
        sys.stats.accepted(h_abs, contacts);
        self.n_equal_steps += 1;
        self.t = t_new;
        self.y.copy_from_slice(&self.ycur);
        self.h_abs = h_abs;
        self.update_differences(order);
        self.store_dense(t, order);
        if self.fixed || self.n_equal_steps < order + 1 {
            return Ok(());
        }
        self.change_order(order, error_norm, safety);
        Ok(())
    }

    /// The predictor y_pred = Σ D_j, ψ = Σ γ_j D_j / α_k of order `order` from the differences,
    /// and the error weights at the predictor.
    fn predict(&mut self, order: usize) {
        let co = self.co;
        let dim = self.dim;
        let mut rows = self.d.chunks_exact(dim).take(order + 1);
        self.ypred.fill(0.0);
        for (p, v) in self.ypred.iter_mut().zip(rows.next().expect("D_0")) {
            *p += v;
        }
        // Rows 1..=order enter both sums (each in the same order as on its own).
        self.psi.fill(0.0);
        for (j, row) in rows.enumerate() {
            let w = co.gamma[j + 1] / co.alpha[order];
            for ((p, s), v) in self.ypred.iter_mut().zip(self.psi.iter_mut()).zip(row) {
                *p += v;
                *s += w * v;
            }
        }
        self.weights.fill(&self.ypred, &self.ypred, &mut self.scale);
    }

    /// The implicit solve at `t_new` with `c = h / α_k`, retried once with a Jacobian at the
    /// predictor when a stale one fails: (converged, iterations of the last try).
    fn solve_implicit(&mut self, sys: &mut System, t_new: f64, c: f64) -> (bool, usize) {
        loop {
            self.factor(sys, 1.0 / c);
            let (ok, it) = self.newton(sys, t_new, c);
            sys.stats.newton(it, sys.active.len());
            if ok || self.have_jac {
                return (ok, it);
            }
            // A stale Jacobian: take one at the predictor and try again.
            sys.stats.newton_failures += 1;
            sys.rhs(t_new, &self.ypred, &mut self.fcur);
            self.jac
                .update_after_rhs(sys.model, &self.ypred, &self.fcur, &sys.active, &mut sys.ws);
            sys.stats.jacobian_evaluations += 1;
            self.fac_lambda = f64::NAN;
            self.have_jac = true;
            self.rate = f64::NAN;
        }
    }

    /// The weighted norm of the local error estimate C_k d of the converged solve (weights at
    /// the new state).
    fn error_norm(&mut self, sys: &mut System, order: usize) -> f64 {
        self.weights.fill(&self.ycur, &self.ycur, &mut self.scale);
        // rms(C_k d) and the dominant block's count in one pass (the same sums, in order).
        let c = self.co.error_const[order];
        let n = sys.model.n.min(self.dim);
        let (mut total, mut blocks) = (0.0f64, [0.0f64; 3]);
        for (k, (v, w)) in self.dcur.iter().zip(&self.scale).enumerate() {
            let q = (c * v / w) * (c * v / w);
            total += q;
            blocks[usize::from(k >= n) + usize::from(k >= 2 * n)] += q;
        }
        record_dominant_of(blocks, &mut sys.stats);
        (total / self.dim.max(1) as f64).sqrt()
    }

    /// The differences after an accepted step of order `order` with correction d:
    /// D_{k+2} = d − D_{k+1}, D_{k+1} = d, D_i += D_{i+1} for i = k … 0.
    fn update_differences(&mut self, order: usize) {
        let dim = self.dim;
        let (lo, hi) = self.d.split_at_mut((order + 2) * dim);
        let prev = &mut lo[(order + 1) * dim..];
        for ((x, dd), p) in hi[..dim].iter_mut().zip(&self.dcur).zip(prev.iter()) {
            *x = dd - p;
        }
        prev.copy_from_slice(&self.dcur);
        for i in (0..=order).rev() {
            let (a, b) = self.d.split_at_mut((i + 1) * dim);
            for (x, v) in a[i * dim..].iter_mut().zip(&b[..dim]) {
                *x += v;
            }
        }
    }

    /// The dense output of the step from `t_old` just accepted at order `order`.
    fn store_dense(&mut self, t_old: f64, order: usize) {
        let dense = self.dense.get_or_insert_with(BdfDense::default);
        dense.t_old = t_old;
        dense.t = self.t;
        dense.h = self.h_abs;
        dense.order = order;
        dense.d.clear();
        dense.d.extend_from_slice(&self.d[..(order + 1) * self.dim]);
    }

    /// SciPy's order choice after `order + 1` steps of equal size: the order among k − 1, k and
    /// k + 1 whose error estimate allows the largest step, and that step (factor capped at
    /// `max_factor`, with Newton's `safety`).
    fn change_order(&mut self, order: usize, error_norm: f64, safety: f64) {
        let co = self.co;
        let dim = self.dim;
        // rms(C_k D_j) without storing C_k D_j.
        let norm_of = |k: usize, row: &[f64], scale: &[f64]| -> f64 {
            let c = co.error_const[k];
            let s: f64 = row
                .iter()
                .zip(scale)
                .map(|(v, w)| (c * v / w) * (c * v / w))
                .sum();
            (s / dim.max(1) as f64).sqrt()
        };
        let error_m_norm = if order > 1 {
            norm_of(
                order - 1,
                &self.d[order * dim..(order + 1) * dim],
                &self.scale,
            )
        } else {
            f64::INFINITY
        };
        let error_p_norm = if order < MAX_ORDER {
            let row = &self.d[(order + 2) * dim..(order + 3) * dim];
            norm_of(order + 1, row, &self.scale)
        } else {
            f64::INFINITY
        };
        let norms = [error_m_norm, error_norm, error_p_norm];
        let mut best = 0;
        let mut best_factor = f64::NEG_INFINITY;
        for (i, e) in norms.iter().enumerate() {
            let f = if *e == 0.0 {
                f64::INFINITY
            } else {
                e.powf(-1.0 / (order + i) as f64)
            };
            if f > best_factor {
                best_factor = f;
                best = i;
            }
        }
        self.order = order + best - 1;
        let factor = self.control.limited(safety * best_factor);
        self.h_abs *= factor;
        self.rescale(factor);
    }
}

impl_stepper!(Bdf, BdfDense);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::model::Model;
    use crate::integrator::sdirk::{esdirk4, Sdirk};
    use crate::integrator::test_chain::{chain_model, system, y0};

    /// State at `t_end` with BDF at `rtol` (atol = rtol·1e-2), the accepted steps and the highest
    /// order used.
    fn bdf_run(model: &Model, rtol: f64, t_end: f64) -> (Vec<f64>, usize, usize) {
        let mut sys = system(model);
        let d = y0().len();
        let mut st = Bdf::new(&mut sys, 0.0, y0(), rtol, vec![rtol * 1e-2; d], 1.0, 0.0);
        let mut max_order = 1;
        while st.t < t_end {
            st.step(&mut sys, t_end).unwrap();
            max_order = max_order.max(st.order());
        }
        (st.y.clone(), sys.stats.steps, max_order)
    }

    fn max_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn rescaling_the_differences_there_and_back_is_the_identity() {
        let dim = 3;
        let mut d: Vec<f64> = (0..ROWS * dim).map(|i| (i as f64).sin()).collect();
        let orig = d.clone();
        let row = |d: &[f64], i: usize| d[i * dim..(i + 1) * dim].to_vec();
        let u = unit_r();
        let mut tmp = Vec::new();
        for order in 1..=MAX_ORDER {
            change_d(&mut d, dim, order, 1.0, &u[order], &mut tmp);
            assert!(max_diff(&row(&d, 0), &row(&orig, 0)) < 1e-15);
            change_d(&mut d, dim, order, 2.5, &u[order], &mut tmp);
            change_d(&mut d, dim, order, 0.4, &u[order], &mut tmp);
            for i in 0..=order {
                assert!(
                    max_diff(&row(&d, i), &row(&orig, i)) < 1e-12,
                    "order {order}, row {i}: {:?} vs {:?}",
                    row(&d, i),
                    row(&orig, i)
                );
            }
            assert_eq!(
                d[(order + 1) * dim..],
                orig[(order + 1) * dim..],
                "rows above order"
            );
        }
    }

    #[test]
    fn dense_output_interpolates_the_new_and_the_previous_point() {
        let model = chain_model();
        let mut sys = system(&model);
        let d = y0().len();
        let mut st = Bdf::new(&mut sys, 0.0, y0(), 1e-6, vec![1e-8; d], 1.0, 0.0);
        let mut out = vec![0.0; d];
        for _ in 0..40 {
            let y_old = st.y.clone();
            st.step(&mut sys, 1.0).unwrap();
            let dense = st.dense.as_ref().unwrap();
            dense.eval(st.t, &mut out);
            assert!(max_diff(&out, &st.y) < 1e-12, "at t_new");
            dense.eval(dense.t_old, &mut out);
            assert!(
                max_diff(&out, &y_old) < 1e-9,
                "at t_old (order {}): {:?} vs {:?}",
                st.order(),
                out,
                y_old
            );
        }
        assert!(st.order() > 1, "the order rose from 1");
    }

    #[test]
    fn error_falls_with_the_tolerance_and_the_order_rises_to_five() {
        // Smooth, mildly stiff free chain: the error against a tight ESDIRK4 run falls with rtol
        // (by at least 5x per decade here), the controller raises the order to 4-5, and the
        // steps grow more slowly than a low-order method's would (1.2-1.5x per decade).
        let model = chain_model();
        let t_end = 0.2;
        let reference = exact_at(&model, &[t_end])[0].clone();
        let mut last: Option<(f64, usize)> = None;
        for rtol in [1e-5, 1e-6, 1e-7, 1e-8] {
            let (y, steps, max_order) = bdf_run(&model, rtol, t_end);
            let err = max_diff(&y[..4], &reference[..4]);
            eprintln!("BDF rtol {rtol:e}: {steps} steps, max order {max_order}, error {err:.3e}");
            assert!(
                max_order >= 4,
                "rtol {rtol}: order only reached {max_order}"
            );
            assert!(err < 1e3 * rtol, "rtol {rtol}: error {err:e}");
            if let Some((e0, s0)) = last {
                assert!(err < e0 / 3.0, "rtol {rtol}: error {err:e} after {e0:e}");
                let growth = steps as f64 / s0 as f64;
                assert!(growth < 1.8, "rtol {rtol}: steps grew {growth:.2}x");
            }
            last = Some((err, steps));
        }
    }

    /// Exact states (tight ESDIRK4) at the times `ts`.
    fn exact_at(model: &Model, ts: &[f64]) -> Vec<Vec<f64>> {
        let mut sys = system(model);
        let d = y0().len();
        let mut st = Sdirk::new(&mut sys, 0.0, y0(), 1e-13, vec![1e-15; d], 1.0, 0.0)
            .with_tableau(esdirk4());
        ts.iter()
            .map(|&t| {
                while st.t < t {
                    st.step(&mut sys, t).unwrap();
                }
                st.y.clone()
            })
            .collect()
    }

    #[test]
    fn fixed_step_error_falls_with_the_order_of_the_formula() {
        // The NDF formulas of orders 1 and 2, run at a constant step from an exact history: the
        // global error at t_end falls as h^k. (Orders 3-5 are still pre-asymptotic on this
        // chain at steps where the history and the error stay above rounding: observed 1.9-3.4;
        // the tolerance test below checks that the controller reaches them and converges.)
        let model = chain_model();
        let t_end = 0.08;
        let exact_end = exact_at(&model, &[t_end])[0].clone();
        for order in 1..=2 {
            let steps = [2e-3, 1e-3, 5e-4];
            let errs: Vec<f64> = steps
                .iter()
                .map(|&h| {
                    let ts: Vec<f64> = (0..=order).map(|j| j as f64 * h).collect();
                    let hist = exact_at(&model, &ts);
                    let mut sys = system(&model);
                    let d = y0().len();
                    let t0 = ts[order];
                    let mut st = Bdf::new(
                        &mut sys,
                        t0,
                        hist[order].clone(),
                        1e-10,
                        vec![1e-12; d],
                        1.0,
                        h,
                    )
                    .with_fixed_history(h, order, &hist);
                    while st.t < t_end - 1e-12 {
                        st.step(&mut sys, f64::INFINITY).unwrap();
                    }
                    assert!((st.t - t_end).abs() < 1e-9, "ended at {}", st.t);
                    assert_eq!(sys.stats.rejected_steps, 0, "h {h}: a step was rejected");
                    max_diff(&st.y[..4], &exact_end[..4])
                })
                .collect();
            let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
            eprintln!("NDF order {order}: errors {errs:?}, observed {orders:?}");
            for p in &orders {
                assert!(
                    (p - order as f64).abs() < 0.3,
                    "NDF order {order}: observed {p:.2} (errors {errs:?})"
                );
            }
        }
    }
}
