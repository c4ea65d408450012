//! Radau IIA (order 5, 3 stages) with error control and dense output — the stiffly accurate,
//! L-stable collocation method of Hairer & Wanner (Solving ODEs II, §IV.8). The step logic follows
//! SciPy's `solve_ivp(method="Radau")` closely (same constants, simplified Newton iteration,
//! step-size predictor, error estimate), so the two can be compared step for step; what differs is
//! the linear algebra: the real and complex systems `(μ/h I − J) x = r` are solved by the O(N)
//! structured solver of `newton.rs` instead of dense LU.
//! Why hand-written and not diffsol / russell_ode: those crates factor a dense (or sparse) Jacobian
//! matrix; the chain's Newton matrix is dense in absolute angles, so a generic crate would cost
//! O(N³) per factorisation, while the articulated-body recursion costs O(N). See docs/integrator.md.

use crate::dynamics::aba::AbaFactor;
use crate::integrator::newton::Jacobian;
use crate::integrator::stepper::impl_stepper;
use num_complex::Complex64;

/// Collocation nodes.
pub const C: [f64; 3] = [0.155_051_025_721_682_22, 0.644_948_974_278_317_8, 1.0];
const E: [f64; 3] = [
    -10.048_809_399_827_414,
    1.382_142_733_160_748,
    -0.333_333_333_333_333_3,
];
const MU_REAL: f64 = 3.637_834_252_744_496;
const MU_COMPLEX: Complex64 = Complex64::new(2.681_082_873_627_752_3, -3.050_430_199_247_411);
const T: [[f64; 3]; 3] = [
    [
        0.094_438_762_488_975_24,
        -0.141_255_295_020_954_2,
        0.030_029_194_105_147_42,
    ],
    [
        0.250_213_122_965_333_3,
        0.204_129_352_293_799_94,
        -0.382_942_112_757_261_9,
    ],
    [1.0, 1.0, 0.0],
];
const TI: [[f64; 3]; 3] = [
    [
        4.178_718_591_551_904,
        0.327_682_820_761_062_37,
        0.523_376_445_499_449_5,
    ],
    [
        -4.178_718_591_551_904,
        -0.327_682_820_761_062_37,
        0.476_623_554_500_550_44,
    ],
    [
        0.502_872_634_945_786_8,
        -2.571_926_949_855_605,
        0.596_039_204_828_224_9,
    ],
];
/// Dense-output matrix: y(t_old + x h) = y_old + Σ_j (Σ_i Z_i P_ij) x^{j+1}.
const P: [[f64; 3]; 3] = [
    [
        10.048_809_399_827_414,
        -25.629_591_447_076_64,
        15.580_782_047_249_224,
    ],
    [
        -1.382_142_733_160_748,
        10.296_258_113_743_303,
        -8.914_115_380_582_556,
    ],
    [
        0.333_333_333_333_333_3,
        -2.666_666_666_666_666_5,
        3.333_333_333_333_333_5,
    ],
];
const NEWTON_MAXITER: usize = 6;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 10.0;

use super::step_control::StepControl;
use super::system::{rms, start_rhs_and_step};
use super::system::{StepFailure, System};

/// Dense output of the last step: y(t) for t in [t_old, t].
#[derive(Debug, Clone)]
pub struct Dense {
    pub t_old: f64,
    pub h: f64,
    y_old: Vec<f64>,
    q: Vec<[f64; 3]>,
}

impl Dense {
    /// Interpolate the whole state at `t` into `out`.
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        let x = (t - self.t_old) / self.h;
        let (x1, x2, x3) = (x, x * x, x * x * x);
        for (k, o) in out.iter_mut().enumerate() {
            let q = self.q[k];
            *o = self.y_old[k] + q[0] * x1 + q[1] * x2 + q[2] * x3;
        }
    }
    /// Interpolate only the first `m` components (the angles) at `t`.
    pub fn eval_prefix(&self, t: f64, m: usize, out: &mut [f64]) {
        self.eval_range(t, 0, m, out)
    }
    fn eval_range(&self, t: f64, from: usize, to: usize, out: &mut [f64]) {
        let x = (t - self.t_old) / self.h;
        let (x1, x2, x3) = (x, x * x, x * x * x);
        for k in from..to {
            let q = self.q[k];
            out[k - from] = self.y_old[k] + q[0] * x1 + q[1] * x2 + q[2] * x3;
        }
    }
}

/// The integrator state.
pub struct Radau {
    pub t: f64,
    pub y: Vec<f64>,
    f: Vec<f64>,
    h_abs: f64,
    control: StepControl,
    jac: Option<Jacobian>,
    current_jac: bool,
    lu: Option<(AbaFactor<f64>, AbaFactor<Complex64>, f64)>,
    pub dense: Option<Dense>,
    z: [Vec<f64>; 3],
    rtol: f64,
    atol: Vec<f64>,
    max_step: f64,
    newton_tol: f64,
}

impl Radau {
    /// Start at (t0, y0). `atol` per component; `h0` a suggested first step (≤ 0: choose).
    pub fn new(
        sys: &mut System,
        t0: f64,
        y0: Vec<f64>,
        rtol: f64,
        atol: Vec<f64>,
        max_step: f64,
        h0: f64,
    ) -> Radau {
        let n = y0.len();
        let newton_tol = (10.0 * f64::EPSILON / rtol).max(0.03f64.min(rtol.sqrt()));
        let (f, h_abs) = start_rhs_and_step(sys, t0, &y0, rtol, &atol, max_step, h0);
        Radau {
            t: t0,
            y: y0,
            f,
            h_abs: h_abs.min(max_step),
            control: StepControl::new(MIN_FACTOR, MAX_FACTOR),
            jac: None,
            current_jac: false,
            lu: None,
            dense: None,
            z: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            rtol,
            atol,
            max_step,
            newton_tol,
        }
    }

    /// The step size the controller proposes next.
    pub fn next_step(&self) -> f64 {
        self.h_abs
    }

    /// Take one accepted step towards `t_bound` (never past it).
    pub fn step(&mut self, sys: &mut System, t_bound: f64) -> Result<(), StepFailure> {
        let n = self.y.len();
        let t = self.t;
        let min_step = StepControl::min_step(t);
        let mut h_abs = self.h_abs;
        if h_abs > self.max_step {
            h_abs = self.max_step;
            self.control.forget();
        } else if h_abs < min_step {
            h_abs = min_step;
            self.control.forget();
        }
        if self.jac.is_none() {
            self.jac = Some(jacobian_at(sys, &self.y));
            self.current_jac = true;
        }
        let mut rejected = false;
        let mut scale = vec![0.0; n];
        let mut z = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        loop {
            if h_abs < min_step {
                return Err(StepFailure::TooSmall { h: h_abs });
            }
            let (t_new, h, _) = StepControl::clip(t, h_abs, t_bound);
            h_abs = h;
            let z0 = self.extrapolated_stages(t, h);
            for k in 0..n {
                scale[k] = self.atol[k] + self.y[k].abs() * self.rtol;
            }
            let Some((n_iter, rate)) = self.converged_stages(sys, t, h, &z0, &scale, &mut z) else {
                h_abs *= 0.5;
                self.lu = None;
                rejected = true;
                sys.stats.rejected(true);
                continue;
            };
            let y_new: Vec<f64> = (0..n).map(|k| self.y[k] + z[2][k]).collect();
            let err_norm = self.error_norm(sys, t, h, &z, &y_new, rejected, &mut scale);
            let safety = StepControl::newton_safety(NEWTON_MAXITER, n_iter);
            if !err_norm.is_finite() || err_norm > 1.0 {
                let predicted = self.control.predictive(h_abs, err_norm);
                h_abs *= self.control.rejected(err_norm, safety, predicted);
                self.lu = None;
                rejected = true;
                sys.stats.rejected(false);
                continue;
            }
            self.accept(sys, t_new, h, y_new, z, err_norm, (n_iter, rate, safety));
            return Ok(());
        }
    }

    /// Initial guess of the stage increments of a step `h` from `t`: the previous collocation
    /// polynomial extrapolated (zero before the first step).
    fn extrapolated_stages(&self, t: f64, h: f64) -> [Vec<f64>; 3] {
        let n = self.y.len();
        let mut z0 = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        if let Some(d) = &self.dense {
            for (i, zi) in z0.iter_mut().enumerate() {
                d.eval(t + h * C[i], zi);
                for k in 0..n {
                    zi[k] -= self.y[k];
                }
            }
        }
        z0
    }

    /// Newton on the collocation system from `z0` into `z`, factoring for `h` when needed and
    /// retrying once with a fresh Jacobian when a stale one fails: the iterations and the last
    /// contraction rate, or None when it does not converge.
    fn converged_stages(
        &mut self,
        sys: &mut System,
        t: f64,
        h: f64,
        z0: &[Vec<f64>; 3],
        scale: &[f64],
        z: &mut [Vec<f64>; 3],
    ) -> Option<(usize, Option<f64>)> {
        loop {
            if self.lu.as_ref().is_none_or(|l| l.2 != h) {
                let jac = self.jac.as_ref().expect("jacobian set above");
                let lr = jac.factor(sys.model, MU_REAL / h);
                let lc = jac.factor(sys.model, MU_COMPLEX / h);
                sys.stats.factorizations += 2;
                self.lu = Some((lr, lc, h));
            }
            let (ok, it, rate) = self.solve_collocation(sys, t, h, z0, scale, z);
            sys.stats.newton(it, sys.active.len());
            if ok {
                return Some((it, rate));
            }
            sys.stats.newton_failures += 1;
            if self.current_jac {
                return None;
            }
            self.jac = Some(jacobian_at(sys, &self.y));
            self.current_jac = true;
            self.lu = None;
        }
    }

    /// The weighted norm of Hairer's error estimate (as in SciPy), (μ/h − J)^{-1} (f + Zᵀ E / h),
    /// re-estimated from f at y + err after a rejection in this step; `scale` is set to the
    /// weights of the step's ends.
    #[allow(clippy::too_many_arguments)]
    fn error_norm(
        &self,
        sys: &mut System,
        t: f64,
        h: f64,
        z: &[Vec<f64>; 3],
        y_new: &[f64],
        rejected: bool,
        scale: &mut [f64],
    ) -> f64 {
        let n = self.y.len();
        let ze: Vec<f64> = (0..n)
            .map(|k| (z[0][k] * E[0] + z[1][k] * E[1] + z[2][k] * E[2]) / h)
            .collect();
        let mut err: Vec<f64> = (0..n).map(|k| self.f[k] + ze[k]).collect();
        let (lr, _, _) = self.lu.as_ref().expect("factored above");
        let jac = self.jac.as_ref().expect("jacobian set above");
        jac.solve(sys.model, MU_REAL / h, lr, &mut err, &mut sys.ws);
        for k in 0..n {
            scale[k] = self.atol[k] + self.y[k].abs().max(y_new[k].abs()) * self.rtol;
        }
        let mut err_norm = rms(&err, scale);
        if rejected && err_norm > 1.0 {
            let yp: Vec<f64> = (0..n).map(|k| self.y[k] + err[k]).collect();
            let mut fp = vec![0.0; n];
            sys.rhs(t, &yp, &mut fp);
            for k in 0..n {
                err[k] = fp[k] + ze[k];
            }
            jac.solve(sys.model, MU_REAL / h, lr, &mut err, &mut sys.ws);
            err_norm = rms(&err, scale);
        }
        err_norm
    }

    /// Move to the accepted step's end `t_new` (size `h`, state `y_new`, stage increments `z`,
    /// error norm `err_norm`; Newton's iterations, last rate and safety factor): the next step
    /// size, the Jacobian's refresh, f there and the dense output.
    #[allow(clippy::too_many_arguments)]
    fn accept(
        &mut self,
        sys: &mut System,
        t_new: f64,
        h: f64,
        y_new: Vec<f64>,
        z: [Vec<f64>; 3],
        err_norm: f64,
        (n_iter, rate, safety): (usize, Option<f64>, f64),
    ) {
        let n = self.y.len();
        let t = self.t;
        let recompute_jac = n_iter > 2 && rate.is_some_and(|r| r > 1e-3);
        let mut factor = self
            .control
            .accepted_predictive(self.h_abs, h, err_norm, safety);
        if !recompute_jac && factor < 1.2 {
            factor = 1.0;
        } else {
            self.lu = None;
        }
        let mut f_new = vec![0.0; n];
        sys.rhs(t_new, &y_new, &mut f_new);
        if recompute_jac {
            self.jac = Some(jacobian_at(sys, &y_new));
            self.current_jac = true;
        } else {
            self.current_jac = false;
        }
        sys.stats.accepted(h, sys.active.len());
        self.h_abs = h * factor;
        // Dense output from the stage increments.
        let q = (0..n)
            .map(|k| {
                let mut row = [0.0; 3];
                for (j, r) in row.iter_mut().enumerate() {
                    *r = z[0][k] * P[0][j] + z[1][k] * P[1][j] + z[2][k] * P[2][j];
                }
                row
            })
            .collect();
        let y_old = std::mem::replace(&mut self.y, y_new);
        self.dense = Some(Dense {
            t_old: t,
            h,
            y_old,
            q,
        });
        self.t = t_new;
        self.f = f_new;
        self.z = z;
    }

    /// Simplified Newton iteration for the collocation system (SciPy's `solve_collocation_system`).
    fn solve_collocation(
        &self,
        sys: &mut System,
        t: f64,
        h: f64,
        z0: &[Vec<f64>; 3],
        scale: &[f64],
        z: &mut [Vec<f64>; 3],
    ) -> (bool, usize, Option<f64>) {
        let n = self.y.len();
        let (lr, lc, _) = self.lu.as_ref().expect("factored");
        let jac = self.jac.as_ref().expect("jacobian");
        let m_real = MU_REAL / h;
        let m_complex = MU_COMPLEX / h;
        // W = TI Z0
        let mut w = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        for (i, wi) in w.iter_mut().enumerate() {
            for k in 0..n {
                wi[k] = TI[i][0] * z0[0][k] + TI[i][1] * z0[1][k] + TI[i][2] * z0[2][k];
            }
        }
        for (i, zi) in z.iter_mut().enumerate() {
            zi.copy_from_slice(&z0[i]);
        }
        let mut f = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        let mut ys = vec![0.0; n];
        let mut dw_norm_old: Option<f64> = None;
        let mut rate: Option<f64> = None;
        let mut d_real = vec![0.0; n];
        let mut d_cplx = vec![Complex64::new(0.0, 0.0); n];
        for k in 0..NEWTON_MAXITER {
            for i in 0..3 {
                for c in 0..n {
                    ys[c] = self.y[c] + z[i][c];
                }
                sys.rhs(t + C[i] * h, &ys, &mut f[i]);
            }
            if f.iter().any(|fi| fi.iter().any(|v| !v.is_finite())) {
                return (false, k + 1, rate);
            }
            for c in 0..n {
                let fr = f[0][c] * TI[0][0] + f[1][c] * TI[0][1] + f[2][c] * TI[0][2];
                d_real[c] = fr - m_real * w[0][c];
                let fc = Complex64::new(
                    f[0][c] * TI[1][0] + f[1][c] * TI[1][1] + f[2][c] * TI[1][2],
                    f[0][c] * TI[2][0] + f[1][c] * TI[2][1] + f[2][c] * TI[2][2],
                );
                d_cplx[c] = fc - m_complex * Complex64::new(w[1][c], w[2][c]);
            }
            jac.solve(sys.model, m_real, lr, &mut d_real, &mut sys.ws);
            jac.solve(sys.model, m_complex, lc, &mut d_cplx, &mut sys.ws);
            let mut s = 0.0;
            for c in 0..n {
                let sc = scale[c];
                s += (d_real[c] / sc).powi(2)
                    + (d_cplx[c].re / sc).powi(2)
                    + (d_cplx[c].im / sc).powi(2);
            }
            let dw_norm = (s / (3 * n) as f64).sqrt();
            if !dw_norm.is_finite() {
                return (false, k + 1, rate);
            }
            if let Some(old) = dw_norm_old {
                rate = Some(dw_norm / old);
            }
            if let Some(r) = rate {
                if r >= 1.0
                    || r.powi((NEWTON_MAXITER - k) as i32) / (1.0 - r) * dw_norm > self.newton_tol
                {
                    return (false, k + 1, rate);
                }
            }
            for c in 0..n {
                w[0][c] += d_real[c];
                w[1][c] += d_cplx[c].re;
                w[2][c] += d_cplx[c].im;
            }
            for (i, zi) in z.iter_mut().enumerate() {
                for c in 0..n {
                    zi[c] = T[i][0] * w[0][c] + T[i][1] * w[1][c] + T[i][2] * w[2][c];
                }
            }
            if dw_norm == 0.0 || rate.is_some_and(|r| r / (1.0 - r) * dw_norm < self.newton_tol) {
                return (true, k + 1, rate);
            }
            dw_norm_old = Some(dw_norm);
        }
        (false, NEWTON_MAXITER, rate)
    }
}

/// A counted Jacobian snapshot at `y`.
fn jacobian_at(sys: &mut System, y: &[f64]) -> Jacobian {
    sys.stats.jacobian_evaluations += 1;
    Jacobian::at(sys.model, y, &sys.active, &mut sys.ws)
}

impl_stepper!(Radau, Dense);
