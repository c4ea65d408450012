//! What every stepper shares: the ODE with a frozen contact set (`System`), the weighted error
//! norm, and the step failure type. The counters it fills are `crate::stats::SolverStats`.

use crate::dynamics::contact::Active;
use crate::dynamics::model::{Model, Workspace};
use crate::stats::SolverStats;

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
        let rows = scale.iter_mut().zip(&self.atol);
        for ((s, &a), (u, v)) in rows.zip(y0.iter().zip(y1)) {
            *s = a + self.rtol * u.abs().max(v.abs());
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
    let n = n.min(v.len());
    let m = (2 * n).min(v.len());
    for (blk, range) in [0..n, n..m, m..v.len()].into_iter().enumerate() {
        for (a, b) in v[range.clone()].iter().zip(&scale[range]) {
            blocks[blk] += (a / b) * (a / b);
        }
    }
    record_dominant_of(blocks, stats);
}

/// Count which block dominates, from the blocks' sums of squares (angles, rates, slips).
pub fn record_dominant_of(blocks: [f64; 3], stats: &mut SolverStats) {
    if blocks[0] >= blocks[1] && blocks[0] >= blocks[2] {
        stats.error_dominated_by_angles += 1;
    } else if blocks[1] >= blocks[2] {
        stats.error_dominated_by_rates += 1;
    } else {
        stats.error_dominated_by_slip += 1;
    }
}

/// A stepper's start at (t0, y0): f(t0, y0) and the first step size, s (`h0` when positive, else
/// the starting-step heuristic `initial_step`).
pub fn start_rhs_and_step(
    sys: &mut System,
    t0: f64,
    y0: &[f64],
    rtol: f64,
    atol: &[f64],
    max_step: f64,
    h0: f64,
) -> (Vec<f64>, f64) {
    let mut f = vec![0.0; y0.len()];
    sys.rhs(t0, y0, &mut f);
    let h = if h0 > 0.0 {
        h0
    } else {
        initial_step(sys, t0, y0, &f, rtol, atol, max_step)
    };
    (f, h)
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
