//! What every stepper shares: the ODE with a frozen contact set (`System`), the counters reported
//! with each trajectory (`SolverStats`), the weighted error norm, and the step failure type.

use crate::dynamics::contact::Active;
use crate::dynamics::model::{Model, Workspace};
use serde::Serialize;

/// Counters reported with every trajectory. The `_free` / `_contact` pairs split accepted steps,
/// simulated time and Newton iterations by phase (no active contact / at least one).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SolverStats {
    pub steps: usize,
    pub rejected_steps: usize,
    /// Rejections because the local error estimate exceeded the tolerance.
    pub rejected_error: usize,
    /// Rejections because Newton did not converge.
    pub rejected_newton: usize,
    pub rhs_evaluations: usize,
    pub jacobian_evaluations: usize,
    pub factorizations: usize,
    pub newton_iterations: usize,
    pub newton_failures: usize,
    pub steps_free: usize,
    pub steps_contact: usize,
    /// Simulated time covered by free / contact steps, s (mean step = time / steps).
    pub time_free_s: f64,
    pub time_contact_s: f64,
    pub newton_iterations_free: usize,
    pub newton_iterations_contact: usize,
    /// Located events by kind.
    pub onsets: usize,
    pub releases: usize,
    pub regime_switches: usize,
    /// Contacts switched to the live (unfrozen) law because their regime flipped too often.
    pub live_contacts: usize,
    /// Integrator restarts (one per located event time) and the smallest and summed first step
    /// size after a restart, s.
    pub restarts: usize,
    pub restart_first_step_min_s: f64,
    pub restart_first_step_sum_s: f64,
    /// Steps bounded by conservative advancement (integrator/sweep_bound.rs): the controller
    /// would have stepped further than a link may move near an obstacle.
    pub sweep_limited: usize,
    /// Which block of the state dominated the error norm of each error test (accepted or not).
    pub error_dominated_by_angles: usize,
    pub error_dominated_by_rates: usize,
    pub error_dominated_by_slip: usize,
    /// Contact time split by the friction regime, s: every active contact sticking
    /// (`time_stuck_s`) or at least one slipping (`time_slip_s`); they add up to the simulated
    /// time with a contact active. The paper's contact sticks (docs/defaults.md "Friction").
    pub time_stuck_s: f64,
    pub time_slip_s: f64,
    /// Grazing passes (integrator/graze.rs): a link passed an obstacle closer than the error
    /// control resolves, or touched it for less than 0.1 ms; the result is sensitive to the
    /// tolerance there. The closest one's time (s), clearance (m, 0 for a touch) and touch
    /// duration (s, 0 for a miss); all three are 0 when `grazes` is 0.
    pub grazes: usize,
    pub graze_t_s: f64,
    pub graze_clearance_m: f64,
    pub graze_touch_s: f64,
}

impl SolverStats {
    /// Record an accepted step of size `h` taken with `contacts` active contacts.
    pub fn accepted(&mut self, h: f64, contacts: usize) {
        self.steps += 1;
        if contacts == 0 {
            self.steps_free += 1;
            self.time_free_s += h;
        } else {
            self.steps_contact += 1;
            self.time_contact_s += h;
        }
    }
    /// Record `dt` seconds of contact, with every contact sticking (`stuck`) or not.
    pub fn contact_time(&mut self, dt: f64, stuck: bool) {
        if stuck {
            self.time_stuck_s += dt;
        } else {
            self.time_slip_s += dt;
        }
    }
    /// Record `it` Newton iterations in the current phase.
    pub fn newton(&mut self, it: usize, contacts: usize) {
        self.newton_iterations += it;
        if contacts == 0 {
            self.newton_iterations_free += it;
        } else {
            self.newton_iterations_contact += it;
        }
    }
    /// Record a rejected step; `newton` tells the cause.
    pub fn rejected(&mut self, newton: bool) {
        self.rejected_steps += 1;
        if newton {
            self.rejected_newton += 1;
        } else {
            self.rejected_error += 1;
        }
    }
    /// Record the first step size tried after a restart.
    pub fn restart(&mut self, h: f64) {
        if self.restarts == 0 || h < self.restart_first_step_min_s {
            self.restart_first_step_min_s = h;
        }
        self.restarts += 1;
        self.restart_first_step_sum_s += h;
    }
}

/// Why a step could not be taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepFailure {
    /// The step size fell below what the time's floating-point resolution allows.
    TooSmall { h: f64 },
}

/// The ODE seen by the integrator: the model with a fixed active contact set.
pub struct System<'a> {
    pub model: &'a Model,
    pub active: Vec<Active>,
    pub ws: Workspace,
    pub stats: SolverStats,
}

impl System<'_> {
    /// `ẏ = f(t, y)` with the frozen active set.
    pub fn rhs(&mut self, t: f64, y: &[f64], out: &mut [f64]) {
        self.stats.rhs_evaluations += 1;
        self.model.rhs(t, y, &self.active, out, &mut self.ws);
    }
}

/// Error weights `atol_k + rtol |y_k|` of the state `[θ (N), ω (N), ξ (m)]`. Rates keep the
/// angles' tolerance. Weighting the rate error by the step (`h e_ω`, RADAU5's treatment of
/// higher-index components) halved the free-phase steps but was measured to let a Fig. 1
/// contact release spuriously and move the tip by 2.5 mm, so it is not used.
#[derive(Debug, Clone)]
pub struct ErrorWeights {
    pub n: usize,
    pub rtol: f64,
    pub atol: Vec<f64>,
}

impl ErrorWeights {
    /// Fill `scale` with the weights for a step between states `y0` and `y1`.
    pub fn fill(&self, y0: &[f64], y1: &[f64], scale: &mut [f64]) {
        for (k, s) in scale.iter_mut().enumerate() {
            *s = self.atol[k] + self.rtol * y0[k].abs().max(y1[k].abs());
        }
    }
}

/// Root-mean-square of `v / scale`.
#[inline]
pub fn rms(v: &[f64], scale: &[f64]) -> f64 {
    let s: f64 = v.iter().zip(scale).map(|(a, b)| (a / b) * (a / b)).sum();
    (s / v.len().max(1) as f64).sqrt()
}

/// Count which block dominates `Σ (v / scale)²`.
pub fn record_dominant(v: &[f64], scale: &[f64], n: usize, stats: &mut SolverStats) {
    let mut blocks = [0.0f64; 3];
    for (k, (a, b)) in v.iter().zip(scale).enumerate() {
        let blk = if k < n {
            0
        } else if k < 2 * n {
            1
        } else {
            2
        };
        blocks[blk] += (a / b) * (a / b);
    }
    if blocks[0] >= blocks[1] && blocks[0] >= blocks[2] {
        stats.error_dominated_by_angles += 1;
    } else if blocks[1] >= blocks[2] {
        stats.error_dominated_by_rates += 1;
    } else {
        stats.error_dominated_by_slip += 1;
    }
}

/// Hairer–Nørsett–Wanner initial step heuristic (as SciPy's `select_initial_step`, order 3).
pub fn initial_step(
    sys: &mut System,
    t0: f64,
    y0: &[f64],
    f0: &[f64],
    rtol: f64,
    atol: &[f64],
    max_step: f64,
) -> f64 {
    let n = y0.len();
    let scale: Vec<f64> = (0..n).map(|k| atol[k] + y0[k].abs() * rtol).collect();
    let d0 = rms(y0, &scale);
    let d1 = rms(f0, &scale);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    let y1: Vec<f64> = (0..n).map(|k| y0[k] + h0 * f0[k]).collect();
    let mut f1 = vec![0.0; n];
    sys.rhs(t0 + h0, &y1, &mut f1);
    let df: Vec<f64> = (0..n).map(|k| f1[k] - f0[k]).collect();
    let d2 = rms(&df, &scale) / h0;
    let h1 = if d1 <= 1e-15 && d2 <= 1e-15 {
        (1e-6f64).max(h0 * 1e-3)
    } else {
        (0.01 / d1.max(d2)).powf(1.0 / 4.0)
    };
    (100.0 * h0).min(h1).min(max_step)
}
