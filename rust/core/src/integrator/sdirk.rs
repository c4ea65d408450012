//! L-stable, stiffly accurate SDIRK of order 4 with an embedded order-3 error estimate
//! (Hairer & Wanner, Solving ODEs II, §IV.6, Table 6.5, γ = 1/4), with a FRESH structured Jacobian
//! at every stage. Why this and not Radau IIA (radau.rs, kept for comparison): the paper's contact
//! damper c = 5e4 N·s/m on gram-scale links gives relaxation rates c/m ≈ 1e7 1/s along directions
//! that rotate with the links. Radau's simplified Newton shares one Jacobian across three coupled
//! stages, and the rotation of the stiff direction within a step (≈ h ω) is amplified by c/(m λ):
//! its Newton iteration contracts only for h ≲ 1e-5 s in contact. SDIRK solves its stages one at a
//! time, so each stage gets its own Jacobian at its predictor — affordable because the O(N)
//! articulated-body factorisation costs about one right-hand-side evaluation.
//! Dense output is the cubic Hermite interpolant through (y, f) at both ends of the step.

use crate::newton::Jacobian;
use crate::radau::{StepFailure, System};

const GAMMA: f64 = 0.25;
/// Stage nodes.
const C: [f64; 5] = [0.25, 0.75, 11.0 / 20.0, 0.5, 1.0];
/// Strictly lower part of the Butcher matrix (diagonal = γ).
const A: [[f64; 4]; 5] = [
    [0.0, 0.0, 0.0, 0.0],
    [0.5, 0.0, 0.0, 0.0],
    [17.0 / 50.0, -1.0 / 25.0, 0.0, 0.0],
    [371.0 / 1360.0, -137.0 / 2720.0, 15.0 / 544.0, 0.0],
    [25.0 / 24.0, -49.0 / 48.0, 125.0 / 16.0, -85.0 / 12.0],
];
/// b − b̂ (b is the last row of A: stiffly accurate).
const B_ERR: [f64; 5] = [
    25.0 / 24.0 - 59.0 / 48.0,
    -49.0 / 48.0 + 17.0 / 96.0,
    125.0 / 16.0 - 225.0 / 32.0,
    -85.0 / 12.0 + 85.0 / 12.0,
    0.25,
];
const MAX_NEWTON: usize = 10;
/// Newton stops when its estimated remaining error is below this fraction of the tolerance: the
/// error estimate sums stage increments divided by h γ, so looser Newton errors would swamp it.
const NEWTON_TOL: f64 = 1e-3;
const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 5.0;

/// Cubic Hermite dense output over the last step.
#[derive(Debug, Clone)]
pub struct Hermite {
    pub t_old: f64,
    pub h: f64,
    y0: Vec<f64>,
    f0: Vec<f64>,
    y1: Vec<f64>,
    f1: Vec<f64>,
}

impl Hermite {
    /// Interpolate components `[0, m)` at time `t` into `out`.
    pub fn eval_prefix(&self, t: f64, m: usize, out: &mut [f64]) {
        let s = (t - self.t_old) / self.h;
        let h = self.h;
        for k in 0..m {
            let (y0, y1, f0, f1) = (self.y0[k], self.y1[k], self.f0[k], self.f1[k]);
            out[k] = (1.0 - s) * y0
                + s * y1
                + s * (s - 1.0) * ((1.0 - 2.0 * s) * (y1 - y0) + (s - 1.0) * h * f0 + s * h * f1);
        }
    }
    /// Interpolate the whole state at `t`.
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        self.eval_prefix(t, out.len(), out)
    }
}

fn rms(v: &[f64], scale: &[f64]) -> f64 {
    let s: f64 = v.iter().zip(scale).map(|(a, b)| (a / b) * (a / b)).sum();
    (s / v.len().max(1) as f64).sqrt()
}

/// The integrator state.
pub struct Sdirk {
    pub t: f64,
    pub y: Vec<f64>,
    f: Vec<f64>,
    h: f64,
    pub dense: Option<Hermite>,
    rtol: f64,
    atol: Vec<f64>,
    max_step: f64,
    err_old: Option<f64>,
    /// Constant step without error control (for convergence-order checks).
    fixed_step: Option<f64>,
}

impl Sdirk {
    /// Start at (t0, y0); `h0` a suggested first step (≤ 0: a small safe default).
    pub fn new(
        sys: &mut System,
        t0: f64,
        y0: Vec<f64>,
        rtol: f64,
        atol: Vec<f64>,
        max_step: f64,
        h0: f64,
    ) -> Sdirk {
        let mut f = vec![0.0; y0.len()];
        sys.rhs(t0, &y0, &mut f);
        let h = if h0 > 0.0 { h0 } else { 1e-6 };
        Sdirk {
            t: t0,
            y: y0,
            f,
            h: h.min(max_step),
            dense: None,
            rtol,
            atol,
            max_step,
            err_old: None,
            fixed_step: None,
        }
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

    /// One accepted step towards `t_bound` (never past it).
    pub fn step(&mut self, sys: &mut System, t_bound: f64) -> Result<(), StepFailure> {
        let n = self.y.len();
        let t = self.t;
        let min_step = 10.0 * (t.abs() * f64::EPSILON).max(1e-300);
        let mut h = self.h.min(self.max_step);
        let scale: Vec<f64> = (0..n)
            .map(|k| self.atol[k] + self.y[k].abs() * self.rtol)
            .collect();
        let mut k_st = vec![vec![0.0; n]; 5];
        let mut base = vec![0.0; n];
        let mut ycur = vec![0.0; n];
        let mut fcur = vec![0.0; n];
        let mut delta = vec![0.0; n];
        loop {
            if h < min_step {
                return Err(StepFailure::TooSmall { h });
            }
            let t_new = if t + h > t_bound { t_bound } else { t + h };
            h = t_new - t;
            let lambda = 1.0 / (h * GAMMA);
            let mut ok = true;
            let mut last_jac: Option<Jacobian> = None;
            let mut last_fac = None;
            for i in 0..5 {
                // base = y + h Σ_{j<i} a_ij K_j ; stage Y = base + h γ K_i.
                for c in 0..n {
                    let mut acc = self.y[c];
                    for j in 0..i {
                        acc += h * A[i][j] * k_st[j][c];
                    }
                    base[c] = acc;
                }
                // Predictor: the previous stage derivative (or f at the step start).
                let kprev: &[f64] = if i == 0 { &self.f } else { &k_st[i - 1] };
                for c in 0..n {
                    ycur[c] = base[c] + h * GAMMA * kprev[c];
                }
                let ti = t + C[i] * h;
                let mut converged = false;
                let mut norm_old: Option<f64> = None;
                let mut diverging = 0;
                let mut refresh = true;
                for _ in 0..MAX_NEWTON {
                    sys.rhs(ti, &ycur, &mut fcur);
                    if fcur.iter().any(|v| !v.is_finite()) {
                        break;
                    }
                    // A fresh Jacobian at the stage predictor, kept while Newton contracts fast;
                    // refreshed at the current iterate when it does not. The regime is frozen
                    // inside a segment, so the stage Jacobian changes only with the geometry.
                    if refresh || last_jac.is_none() {
                        let jac = Jacobian::at_with_rhs(
                            sys.model,
                            &ycur,
                            fcur.clone(),
                            &sys.active,
                            &mut sys.ws,
                        );
                        last_fac = Some(jac.factor(sys.model, lambda));
                        last_jac = Some(jac);
                        sys.stats.jacobian_evaluations += 1;
                        sys.stats.factorizations += 1;
                        refresh = false;
                    }
                    // Residual G = Y − base − hγ f(Y); Newton: (λ − J) Δ = −λ G.
                    for c in 0..n {
                        delta[c] = -lambda * (ycur[c] - base[c] - h * GAMMA * fcur[c]);
                    }
                    let (jac, fac) = (
                        last_jac.as_ref().expect("set"),
                        last_fac.as_ref().expect("set"),
                    );
                    jac.solve(sys.model, lambda, fac, &mut delta, &mut sys.ws);
                    sys.stats.newton_iterations += 1;
                    let dn = rms(&delta, &scale);
                    if !dn.is_finite() {
                        break;
                    }
                    for c in 0..n {
                        ycur[c] += delta[c];
                    }
                    if dn < NEWTON_TOL * 0.1 {
                        converged = true;
                        break;
                    }
                    if let Some(old) = norm_old {
                        let rate = dn / old;
                        if rate < 1.0 && rate / (1.0 - rate) * dn < NEWTON_TOL {
                            converged = true;
                            break;
                        }
                        if rate >= 1.0 {
                            diverging += 1;
                            if diverging >= 2 {
                                break;
                            }
                        }
                        refresh = rate > 0.1;
                    }
                    norm_old = Some(dn);
                }
                if !converged {
                    ok = false;
                    sys.stats.newton_failures += 1;
                    break;
                }
                // K_i from the converged stage (exact for the implicit relation; avoids an extra f).
                for c in 0..n {
                    k_st[i][c] = (ycur[c] - base[c]) / (h * GAMMA);
                }
            }
            if !ok {
                sys.stats.rejected_steps += 1;
                h *= 0.25;
                continue;
            }
            // Error estimate h Σ (b − b̂) K, filtered through (I − hγ J)^{-1} (stiff components).
            let mut err: Vec<f64> = (0..n)
                .map(|c| h * (0..5).map(|i| B_ERR[i] * k_st[i][c]).sum::<f64>())
                .collect();
            if let (Some(jac), Some(fac)) = (&last_jac, &last_fac) {
                for e in err.iter_mut() {
                    *e *= lambda;
                }
                jac.solve(sys.model, lambda, fac, &mut err, &mut sys.ws);
            }
            let y_new = ycur.clone();
            let sc: Vec<f64> = (0..n)
                .map(|c| self.atol[c] + self.y[c].abs().max(y_new[c].abs()) * self.rtol)
                .collect();
            let e = rms(&err, &sc);
            if self.fixed_step.is_none() && (!e.is_finite() || e > 1.0) {
                sys.stats.rejected_steps += 1;
                let fac = if e.is_finite() {
                    (SAFETY * e.powf(-0.25)).max(MIN_FACTOR)
                } else {
                    MIN_FACTOR
                };
                h *= fac;
                continue;
            }
            // Accept. PI-flavoured controller (Gustafsson) damps step-size oscillation.
            let mut fac = SAFETY * e.max(1e-10).powf(-0.25);
            if let Some(eo) = self.err_old {
                fac *= (eo.max(1e-10) / e.max(1e-10)).powf(0.08).min(2.0);
            }
            let fac = fac.clamp(MIN_FACTOR, MAX_FACTOR);
            let f_new = k_st[4].clone();
            sys.stats.steps += 1;
            let y_old = std::mem::replace(&mut self.y, y_new.clone());
            let f_old = std::mem::replace(&mut self.f, f_new.clone());
            self.dense = Some(Hermite {
                t_old: t,
                h,
                y0: y_old,
                f0: f_old,
                y1: y_new,
                f1: f_new,
            });
            self.t = t_new;
            self.err_old = Some(e);
            self.h = self.fixed_step.unwrap_or((h * fac).min(self.max_step));
            return Ok(());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;
    use crate::params::{Chain, ContactLaw, MassModel, Torque};
    use crate::radau::SolverStats;

    /// Tip position after `t_end` with a constant step `h` (no error control).
    fn tip_fixed(h: f64, t_end: f64) -> [f64; 2] {
        let chain = Chain::uniform(4, 0.16, 0.012, MassModel::Rod, 2e-3, 0.01).unwrap();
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
        let y0 = vec![0.0, 0.3, 0.6, 0.9, 2.0, 1.0, 0.0, -1.0];
        let n = y0.len();
        let mut st = Sdirk::new(&mut sys, 0.0, y0, 1e-12, vec![1e-14; n], f64::INFINITY, h)
            .with_fixed_step(h);
        while st.t < t_end - 1e-12 {
            st.step(&mut sys, t_end).unwrap();
        }
        let mut ws = model.workspace();
        model.kinematics(&st.y[..4], &mut ws);
        ws.joints[4]
    }

    #[test]
    fn fixed_step_error_falls_with_the_fourth_power_of_h() {
        // Smooth, mildly stiff free chain; the reference uses a 16× smaller step.
        let t_end = 0.1;
        let reference = tip_fixed(1e-4 / 16.0, t_end);
        let errs: Vec<f64> = [4e-4, 2e-4, 1e-4]
            .iter()
            .map(|&h| {
                let p = tip_fixed(h, t_end);
                ((p[0] - reference[0]).powi(2) + (p[1] - reference[1]).powi(2)).sqrt()
            })
            .collect();
        let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        eprintln!("fixed-step errors {errs:?}, observed orders {orders:?}");
        for p in orders {
            assert!(p > 3.5 && p < 4.6, "observed order {p} (errors {errs:?})");
        }
    }
}
