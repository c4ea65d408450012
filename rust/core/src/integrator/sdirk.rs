//! Diagonally implicit Runge–Kutta steppers driven by a tableau: the default ESDIRK4 (Kennedy &
//! Carpenter, stage order 2) and Hairer & Wanner's SDIRK4 (stage order 1). Why diagonally
//! implicit and not Radau IIA (radau.rs, kept for comparison): the paper's contact damper
//! c = 5e4 N·s/m on gram-scale links gives relaxation rates c/m ≈ 1e7 1/s along the contact normal,
//! which turns with the links. Radau's simplified Newton shares one Jacobian across three coupled
//! stages and contracts only for h ≲ 1e-5 s in contact. A DIRK solves its stages one at a time
//! with one real O(N) factorisation each (about one right-hand side, by the articulated-body
//! recursion); the matrix is kept over iterates, stages and steps and re-taken where the
//! contraction is slow.
//! Dense output is the cubic Hermite interpolant through (y, f) at both ends of the step.

use super::step_control::StepControl;
use super::system::{record_dominant, rms, start_rhs_and_step, ErrorWeights, StepFailure, System};
use crate::dynamics::aba::AbaFactor;
use crate::integrator::newton::{Jacobian, Scratch};
use crate::integrator::stepper::impl_stepper;

/// A diagonally implicit Runge–Kutta tableau with diagonal γ, stiffly accurate (b = last row of
/// A), optionally with an explicit first stage (ESDIRK: K₁ = f(t, y), free by FSAL).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tableau {
    pub stages: usize,
    pub explicit_first: bool,
    pub gamma: f64,
    pub c: [f64; 6],
    /// Strictly lower part of A (the diagonal is γ, except a zero first entry for ESDIRK).
    pub a: [[f64; 6]; 6],
    /// b − b̂ for the embedded error estimate.
    pub b_err: [f64; 6],
    /// Order of the embedded method + 1 (the exponent of the step controller is −1/this).
    pub est_order: f64,
}

impl Tableau {
    /// Stage predictor of stage `i` (≥ 2): the two earlier stages nearest to it in c and the
    /// weight `w` of the linear interpolation in time, `K_i ≈ K_a + w (K_b − K_a)`; `None` for
    /// the first stages (which start from the previous stage's derivative). Measured against
    /// that plain predictor: free chain rtol 1e-3, 937 → 667 right-hand sides; Fig. 1 (penalty
    /// law) 5,955 → 4,601; rigid model at rtol 1e-6, 6,423 → 6,041.
    pub fn predictor(&self, i: usize) -> Option<(usize, usize, f64)> {
        if i < 2 {
            return None;
        }
        let ci = self.c[i];
        let (mut a, mut b) = (0usize, 1usize);
        let dist = |j: usize| (self.c[j] - ci).abs();
        if dist(b) < dist(a) {
            std::mem::swap(&mut a, &mut b);
        }
        for j in 2..i {
            if dist(j) < dist(a) {
                b = a;
                a = j;
            } else if dist(j) < dist(b) {
                b = j;
            }
        }
        let (ca, cb) = (self.c[a], self.c[b]);
        ((ca - cb).abs() > 1e-3).then(|| (a, b, (ci - ca) / (cb - ca)))
    }
}

/// Hairer & Wanner's L-stable SDIRK of order 4 (Solving ODEs II, §IV.6, Table 6.5, γ = 1/4), with
/// an embedded order-3 method. Stage order 1.
pub const SDIRK4: Tableau = Tableau {
    stages: 5,
    explicit_first: false,
    gamma: 0.25,
    c: [0.25, 0.75, 11.0 / 20.0, 0.5, 1.0, 0.0],
    a: [
        [0.0; 6],
        [0.5, 0.0, 0.0, 0.0, 0.0, 0.0],
        [17.0 / 50.0, -1.0 / 25.0, 0.0, 0.0, 0.0, 0.0],
        [371.0 / 1360.0, -137.0 / 2720.0, 15.0 / 544.0, 0.0, 0.0, 0.0],
        [
            25.0 / 24.0,
            -49.0 / 48.0,
            125.0 / 16.0,
            -85.0 / 12.0,
            0.0,
            0.0,
        ],
        [0.0; 6],
    ],
    b_err: [
        25.0 / 24.0 - 59.0 / 48.0,
        -49.0 / 48.0 + 17.0 / 96.0,
        125.0 / 16.0 - 225.0 / 32.0,
        -85.0 / 12.0 + 85.0 / 12.0,
        0.25,
        0.0,
    ],
    est_order: 4.0,
};

/// Kennedy & Carpenter's ESDIRK4(3)6L[2]SA (NASA/TM-2016-219173, Table 16): L-stable, stiffly
/// accurate, order 4 with an embedded order-3 method, explicit first stage and STAGE ORDER 2,
/// which is what keeps its accuracy and error estimate on stiff problems where the stage-order-1
/// SDIRK4 reduces to order 2. The irrational coefficients are built by `esdirk4()`.
pub fn esdirk4() -> Tableau {
    let r2 = std::f64::consts::SQRT_2;
    let g = 0.25;
    let c = [0.0, 0.5, (2.0 - r2) / 4.0, 5.0 / 8.0, 26.0 / 25.0, 1.0];
    let a32 = (1.0 - r2) / 8.0;
    let a31 = c[2] - a32 - g;
    let a43 = 7.0 * (1.0 + r2) / 32.0;
    let a42 = (5.0 - 7.0 * r2) / 64.0;
    let a41 = c[3] - a42 - a43 - g;
    let a54 = 166.0 * (-97.0 + 376.0 * r2) / 109_375.0;
    let a53 = (506_605.0 + 132_109.0 * r2) / 437_500.0;
    let a52 = (-13_796.0 - 54_539.0 * r2) / 125_000.0;
    let a51 = c[4] - a52 - a53 - a54 - g;
    let b5 = -15_625.0 * (97.0 + 376.0 * r2) / 90_749_876.0;
    let b4 = -16.0 * (-22_922.0 + 3_525.0 * r2) / 571_953.0;
    let b3 = 47.0 * (-267.0 + 1_783.0 * r2) / 273_343.0;
    let b2 = (1_181.0 - 987.0 * r2) / 13_782.0;
    let b1 = 1.0 - b2 - b3 - b4 - b5 - g;
    let bh2 = -480_923_228_411.0 / 4_982_971_448_372.0;
    let bh3 = 6_709_447_293_961.0 / 12_833_189_095_359.0;
    let bh4 = 3_513_175_791_894.0 / 6_748_737_351_361.0;
    let bh5 = -498_863_281_070.0 / 6_042_575_550_617.0;
    let bh6 = 2_077_005_547_802.0 / 8_945_017_530_137.0;
    let bh1 = 1.0 - bh2 - bh3 - bh4 - bh5 - bh6;
    Tableau {
        stages: 6,
        explicit_first: true,
        gamma: g,
        c,
        a: [
            [0.0; 6],
            [g, 0.0, 0.0, 0.0, 0.0, 0.0],
            [a31, a32, 0.0, 0.0, 0.0, 0.0],
            [a41, a42, a43, 0.0, 0.0, 0.0],
            [a51, a52, a53, a54, 0.0, 0.0],
            [b1, b2, b3, b4, b5, 0.0],
        ],
        b_err: [b1 - bh1, b2 - bh2, b3 - bh3, b4 - bh4, b5 - bh5, g - bh6],
        est_order: 4.0,
    }
}

const MAX_NEWTON: usize = 10;
/// Newton stops when its estimated remaining error is below this fraction of the tolerance.
/// A stage error δ enters the step's error estimate as about Σ|b − b̂| δ / γ (≈ 1.1 δ for
/// ESDIRK4, ≈ 8 δ for SDIRK4), so 1 % keeps it well under the tolerance. Measured against 1e-3
/// (docs/integrator.md, "Error control"): 10-15 % fewer right-hand sides on 184 random Fig. 4
/// motions with the same steps; error spreads unchanged at rtol ≤ 1e-5 and mixed at looser
/// ones; Fig. 1 at rtol 1e-3 0.021 mm from the reference instead of 0.037 mm. Accepting a stage
/// after one iteration by a carried contraction rate was measured and dropped (same document).
const NEWTON_TOL: f64 = 1e-2;
const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 5.0;
/// After a Newton failure at step h, later steps are capped at this fraction of h...
const NEWTON_CAP_AFTER_FAILURE: f64 = 0.5;
/// ...and the cap grows back by this factor per accepted step. Measured on Fig. 1 (rtol 1e-5):
/// growth 1.2 gave 152 Newton rejections and 9.5k right-hand sides, 1.05 gave 19 and 7.7k; the
/// cap is reset at every restart (a new stepper per segment).
const NEWTON_CAP_GROWTH: f64 = 1.05;
/// A Newton contraction rate above this refreshes the Jacobian at the current iterate (free
/// chain and rigid contacts: once per stage).
const SLOW_RATE: f64 = 0.3;
/// In penalty contact a contraction rate above this re-takes the Jacobian at the next iterate
/// (as often as the rate stays slow). Measured on Fig. 1 against a Jacobian at every iterate
/// (docs/integrator.md, "Simplified Newton in penalty contact"): rtol 1e-4 45.6 M → 26.8 M
/// instructions; 0.03 cost more at the defaults, 0.3 (once per stage) more iterations.
const SLOW_RATE_CONTACT: f64 = 0.1;

/// Cubic Hermite dense output over the last step.
#[derive(Debug, Clone, Default)]
pub struct Hermite {
    pub t_old: f64,
    pub h: f64,
    y0: Vec<f64>,
    f0: Vec<f64>,
    y1: Vec<f64>,
    f1: Vec<f64>,
}

impl Hermite {
    /// Interpolate the whole state at `t` into `out`.
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        let s = (t - self.t_old) / self.h;
        let h = self.h;
        for (k, o) in out.iter_mut().enumerate() {
            let (y0, y1, f0, f1) = (self.y0[k], self.y1[k], self.f0[k], self.f1[k]);
            *o = (1.0 - s) * y0
                + s * y1
                + s * (s - 1.0) * ((1.0 - 2.0 * s) * (y1 - y0) + (s - 1.0) * h * f0 + s * h * f1);
        }
    }
}

/// Where a Jacobian snapshot is taken.
#[derive(Debug, Clone, Copy)]
enum Snapshot {
    /// At the step start, where y and f are known.
    StepStart,
    /// At the current Newton iterate.
    Iterate,
    /// At the current iterate, right after its right-hand side: the workspace still holds its
    /// kinematics, so the sines and cosines are not taken again.
    IterateAfterRhs,
}

/// The integrator state. Every buffer lives here, so a step allocates nothing.
pub struct Sdirk {
    pub t: f64,
    pub y: Vec<f64>,
    f: Vec<f64>,
    h: f64,
    pub dense: Option<Hermite>,
    weights: ErrorWeights,
    max_step: f64,
    control: StepControl,
    /// Constant step without error control (for convergence-order checks).
    fixed_step: Option<f64>,
    /// Largest step Newton is trusted with after it last failed; grows back while it succeeds.
    newton_cap: f64,
    jac: Jacobian,
    fac: AbaFactor<f64>,
    scratch: Scratch<f64>,
    tab: Tableau,
    k_st: [Vec<f64>; 6],
    base: Vec<f64>,
    ycur: Vec<f64>,
    fcur: Vec<f64>,
    delta: Vec<f64>,
    scale: Vec<f64>,
    err: Vec<f64>,
    /// Time derivative of f at the step start, from the last accepted step's final two stages
    /// (empty before the first accepted step): the first implicit stage's predictor.
    fdot: Vec<f64>,
}

impl Sdirk {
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
    ) -> Sdirk {
        let d = y0.len();
        let (f, h) = start_rhs_and_step(sys, t0, &y0, rtol, &atol, max_step, h0);
        let z = || vec![0.0; d];
        Sdirk {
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
            control: StepControl::new(MIN_FACTOR, MAX_FACTOR),
            fixed_step: None,
            newton_cap: f64::INFINITY,
            jac: Jacobian::default(),
            fac: AbaFactor::new(),
            scratch: Scratch::default(),
            tab: SDIRK4,
            k_st: [z(), z(), z(), z(), z(), z()],
            base: z(),
            ycur: z(),
            fcur: z(),
            delta: z(),
            scale: z(),
            err: z(),
            fdot: Vec::new(),
        }
    }

    /// Use another tableau (the default is [`SDIRK4`]).
    pub fn with_tableau(mut self, tab: Tableau) -> Self {
        self.tab = tab;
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

    /// Take a Jacobian snapshot and factor `λ I − J`.
    fn refresh(&mut self, sys: &mut System, at: Snapshot, lambda: f64) {
        match at {
            Snapshot::StepStart => {
                self.jac
                    .update(sys.model, &self.y, &self.f, &sys.active, &mut sys.ws)
            }
            Snapshot::Iterate => {
                self.jac
                    .update(sys.model, &self.ycur, &self.fcur, &sys.active, &mut sys.ws)
            }
            Snapshot::IterateAfterRhs => self.jac.update_after_rhs(
                sys.model,
                &self.ycur,
                &self.fcur,
                &sys.active,
                &mut sys.ws,
            ),
        }
        self.jac
            .factor_into(sys.model, lambda, &mut self.fac, &mut self.scratch);
        sys.stats.jacobian_evaluations += 1;
        sys.stats.factorizations += 1;
    }

    /// Newton iteration of stage `i` (its `base` already set). Returns the iteration count and
    /// whether it converged; on success `ycur` holds the stage value.
    fn solve_stage(&mut self, sys: &mut System, i: usize, t: f64, h: f64) -> (usize, bool) {
        let n = sys.model.n;
        let d = self.y.len();
        let lambda = 1.0 / (h * self.tab.gamma);
        let hg = h * self.tab.gamma;
        // Predictor: the previous stage derivative (or f at the step start) for the rates and
        // slips; the angle rows θ = base_θ + hγ ω are linear and satisfied exactly, so that the
        // residual's θ part is zero and the solve needs no finite-difference θ-derivative.
        {
            let kprev: &[f64] = if i == 0 { &self.f } else { &self.k_st[i - 1] };
            debug_assert!(i > 0 || !self.tab.explicit_first);
            let pair = self.tab.predictor(i);
            // The first implicit stage extrapolates f along its time derivative from the last
            // step. Measured on 150 random Fig. 4 motions: penalty law 8-12 % fewer right-hand
            // sides at rtol 1e-2 … 1e-6; with rigid contacts 1-2 % more (their rates bend at
            // the constraint), so not there.
            let extrapolate = self.tab.explicit_first
                && !self.fdot.is_empty()
                && (!sys.model.law.rigid() || sys.active.is_empty());
            let (ycur, base) = (&mut self.ycur[..d], &self.base[..d]);
            match pair {
                Some((a, b, w)) => {
                    let (ka, kb) = (&self.k_st[a][..d], &self.k_st[b][..d]);
                    for c in n..d {
                        ycur[c] = base[c] + hg * (ka[c] + w * (kb[c] - ka[c]));
                    }
                }
                None if i == 1 && extrapolate => {
                    let (kp, fdot) = (&kprev[..d], &self.fdot[..d]);
                    for c in n..d {
                        ycur[c] = base[c] + hg * (kp[c] + self.tab.c[1] * h * fdot[c]);
                    }
                }
                None => {
                    let kp = &kprev[..d];
                    for c in n..d {
                        ycur[c] = base[c] + hg * kp[c];
                    }
                }
            }
            angles_from_rates(ycur, base, n, hg);
        }
        let ti = t + self.tab.c[i] * h;
        let mut norm_old: Option<f64> = None;
        let mut diverging = 0;
        let mut refreshed = false;
        let penalty_contact = !sys.active.is_empty() && !sys.model.law.rigid();
        let mut refresh_next = false;
        for it in 1..=MAX_NEWTON {
            sys.rhs(ti, &self.ycur, &mut self.fcur);
            if self.fcur.iter().any(|v| !v.is_finite()) {
                return (it, false);
            }
            // In penalty contact the stiff direction (the contact normal) turns with the
            // iterate: a slow contraction re-takes the Jacobian here, right after the iterate's
            // right-hand side (its kinematics are reused and the snapshot's f is this iterate's).
            if refresh_next {
                self.refresh(sys, Snapshot::IterateAfterRhs, lambda);
                refresh_next = false;
            }
            // Residual G = Y − base − hγ f(Y); Newton: (λ − J) Δ = −λ G (θ part exactly 0).
            {
                let (delta, ycur) = (&mut self.delta[..d], &self.ycur[..d]);
                let (base, fcur) = (&self.base[..d], &self.fcur[..d]);
                delta[..n].fill(0.0);
                for c in n..d {
                    delta[c] = -lambda * (ycur[c] - base[c] - hg * fcur[c]);
                }
            }
            self.jac.solve_with(
                sys.model,
                lambda,
                &self.fac,
                &mut self.delta,
                &mut sys.ws,
                &mut self.scratch,
            );
            let dn = rms(&self.delta, &self.scale);
            if !dn.is_finite() {
                return (it, false);
            }
            {
                let (ycur, delta) = (&mut self.ycur[..d], &self.delta[..d]);
                for c in n..d {
                    ycur[c] += delta[c];
                }
                angles_from_rates(ycur, &self.base[..d], n, hg);
            }
            if dn < NEWTON_TOL * 0.1 {
                return (it, true);
            }
            if let Some(old) = norm_old {
                let rate = dn / old;
                if rate < 1.0 && rate / (1.0 - rate) * dn < NEWTON_TOL {
                    return (it, true);
                }
                if rate >= 1.0 {
                    diverging += 1;
                    if diverging >= 2 {
                        return (it, false);
                    }
                }
                if penalty_contact {
                    // Simplified Newton in contact: the matrix is kept over iterates, stages
                    // and steps until the contraction is slow (docs/integrator.md, "Simplified
                    // Newton in penalty contact").
                    refresh_next = rate > SLOW_RATE_CONTACT;
                } else if rate > SLOW_RATE && !refreshed {
                    // Slow contraction: a Jacobian at the current iterate (once per stage).
                    self.refresh(sys, Snapshot::Iterate, lambda);
                    refreshed = true;
                }
            }
            norm_old = Some(dn);
        }
        (MAX_NEWTON, false)
    }

    /// One accepted step towards `t_bound` (never past it).
    pub fn step(&mut self, sys: &mut System, t_bound: f64) -> Result<(), StepFailure> {
        let t = self.t;
        let min_step = StepControl::min_step(t);
        let mut h = self.h.min(self.max_step);
        // After an error rejection the accepted step may not grow (Hairer & Wanner's rule): the
        // rejection showed the error model is optimistic here. Measured on 184 random Fig. 4
        // motions, rigid model at rtol 1e-4: error rejections 5,640 → 4,479, 3 % fewer
        // instructions.
        let mut rejected_here = false;
        loop {
            if h < min_step {
                return Err(StepFailure::TooSmall { h });
            }
            let (t_new, h_try, _) = StepControl::clip(t, h, t_bound);
            h = h_try;
            let lambda = 1.0 / (h * self.tab.gamma);
            // One Jacobian and factorisation per attempt, at the step start (y and f known).
            self.refresh(sys, Snapshot::StepStart, lambda);
            self.weights.fill(&self.y, &self.y, &mut self.scale);
            if !self.solve_stages(sys, t, h) {
                sys.stats.rejected(true);
                // Without the cap the error controller, which sees a smooth solution, proposes
                // the failed size again at the next step and every step pays for one failure.
                self.newton_cap = NEWTON_CAP_AFTER_FAILURE * h;
                h *= 0.25;
                continue;
            }
            let e = self.error_norm(sys, lambda, h);
            let order = self.tab.est_order;
            if self.fixed_step.is_none() && (!e.is_finite() || e > 1.0) {
                sys.stats.rejected(false);
                h *= self
                    .control
                    .rejected(e, SAFETY, StepControl::elementary(e, order));
                rejected_here = true;
                continue;
            }
            // Accept. PI-flavoured controller (Gustafsson) damps step-size oscillation.
            let fac = self.control.accepted_pi(e, order, SAFETY, rejected_here);
            self.accept(sys, t, t_new, h);
            self.newton_cap *= NEWTON_CAP_GROWTH;
            let h_next = (h * fac).min(self.max_step).min(self.newton_cap);
            self.h = self.fixed_step.unwrap_or(h_next);
            return Ok(());
        }
    }

    /// Solve the stages of a step of size `h` from `t` one after another (the explicit first
    /// one by FSAL); false when a stage's Newton iteration fails.
    fn solve_stages(&mut self, sys: &mut System, t: f64, h: f64) -> bool {
        let tab = self.tab;
        let contacts = sys.active.len();
        for i in 0..tab.stages {
            if i == 0 && tab.explicit_first {
                // K₁ = f(t, y): the last stage derivative of the previous step (FSAL).
                self.k_st[0].copy_from_slice(&self.f);
                continue;
            }
            // base = y + h Σ_{j<i} a_ij K_j ; stage Y = base + h γ K_i.
            // One pass per earlier stage (contiguous, vectorisable); per component the sums
            // run in the same order as a component-wise loop, so the bits are the same.
            self.base.copy_from_slice(&self.y);
            for j in 0..i {
                let w = h * tab.a[i][j];
                for (b, k) in self.base.iter_mut().zip(&self.k_st[j]) {
                    *b += w * k;
                }
            }
            let (it, converged) = self.solve_stage(sys, i, t, h);
            sys.stats.newton(it, contacts);
            if !converged {
                sys.stats.newton_failures += 1;
                return false;
            }
            // K_i from the converged stage (exact for the implicit relation; avoids an extra f).
            let hg = h * tab.gamma;
            for ((k, y), b) in self.k_st[i].iter_mut().zip(&self.ycur).zip(&self.base) {
                *k = (y - b) / hg;
            }
        }
        true
    }

    /// The weighted norm of the error estimate h Σ (b − b̂) K, filtered through
    /// (I − hγ J)^{-1} (the stiff components), of the stages just solved.
    fn error_norm(&mut self, sys: &mut System, lambda: f64, h: f64) -> f64 {
        self.err.fill(0.0);
        for i in 0..self.tab.stages {
            let b = self.tab.b_err[i];
            for (e, k) in self.err.iter_mut().zip(&self.k_st[i]) {
                *e += b * k;
            }
        }
        let lh = lambda * h;
        for e in self.err.iter_mut() {
            *e *= lh;
        }
        self.jac.solve_with(
            sys.model,
            lambda,
            &self.fac,
            &mut self.err,
            &mut sys.ws,
            &mut self.scratch,
        );
        self.weights.fill(&self.y, &self.ycur, &mut self.scale);
        let e = rms(&self.err, &self.scale);
        record_dominant(&self.err, &self.scale, sys.model.n, &mut sys.stats);
        e
    }

    /// Move to the accepted step's end `t_new` (size `h` from `t`): the dense output, the time
    /// derivative of f for the next step's predictor, the state and its f.
    fn accept(&mut self, sys: &mut System, t: f64, t_new: f64, h: f64) {
        let tab = self.tab;
        let d = self.y.len();
        sys.stats.accepted(h, sys.active.len());
        let dense = self.dense.get_or_insert_with(Hermite::default);
        dense.t_old = t;
        dense.h = h;
        copy_into(&mut dense.y0, &self.y);
        copy_into(&mut dense.f0, &self.f);
        copy_into(&mut dense.y1, &self.ycur);
        let last = tab.stages - 1;
        copy_into(&mut dense.f1, &self.k_st[last]);
        if tab.explicit_first {
            let dc = (tab.c[last] - tab.c[last - 1]) * h;
            self.fdot.resize(d, 0.0);
            for c in 0..d {
                self.fdot[c] = (self.k_st[last][c] - self.k_st[last - 1][c]) / dc;
            }
        }
        self.y.copy_from_slice(&self.ycur);
        self.f.copy_from_slice(&self.k_st[last]);
        self.t = t_new;
    }
}

/// The linear angle rows of a stage, `θ = base_θ + hγ ω`, from the stage's rates.
#[inline]
fn angles_from_rates(y: &mut [f64], base: &[f64], n: usize, hg: f64) {
    let (theta, rest) = y.split_at_mut(n);
    for ((t, b), w) in theta.iter_mut().zip(&base[..n]).zip(&rest[..n]) {
        *t = b + hg * w;
    }
}

#[inline]
fn copy_into(dst: &mut Vec<f64>, src: &[f64]) {
    dst.clear();
    dst.extend_from_slice(src);
}

impl_stepper!(Sdirk, Hermite);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::test_chain::{chain_model, system, y0};

    /// Order conditions up to order `p` for b (= last row of A) and `p_hat` for b̂, and the stage
    /// order `q`: Σ_j a_ij c_j^(k−1) = c_i^k / k for k ≤ q.
    fn check_tableau(tab: &Tableau, p: usize, p_hat: usize, q: usize) {
        let s = tab.stages;
        let a = |i: usize, j: usize| -> f64 {
            if i == j {
                if i == 0 && tab.explicit_first {
                    0.0
                } else {
                    tab.gamma
                }
            } else if j < i {
                tab.a[i][j]
            } else {
                0.0
            }
        };
        let c = &tab.c;
        let b: Vec<f64> = (0..s).map(|j| a(s - 1, j)).collect();
        let bh: Vec<f64> = (0..s).map(|j| b[j] - tab.b_err[j]).collect();
        for i in 0..s {
            let row: f64 = (0..s).map(|j| a(i, j)).sum();
            assert!(
                (row - c[i]).abs() < 1e-12,
                "row sum {i}: {row} vs c {}",
                c[i]
            );
        }
        let ac: Vec<f64> = (0..s)
            .map(|i| (0..s).map(|j| a(i, j) * c[j]).sum())
            .collect();
        let ac2: Vec<f64> = (0..s)
            .map(|i| (0..s).map(|j| a(i, j) * c[j] * c[j]).sum())
            .collect();
        let aac: Vec<f64> = (0..s)
            .map(|i| (0..s).map(|j| a(i, j) * ac[j]).sum())
            .collect();
        let dot =
            |w: &[f64], v: &dyn Fn(usize) -> f64| -> f64 { (0..s).map(|i| w[i] * v(i)).sum() };
        // (order, value, exact) for the trees up to order 4.
        let conds = |w: &[f64]| -> Vec<(usize, f64, f64)> {
            vec![
                (1, dot(w, &|_| 1.0), 1.0),
                (2, dot(w, &|i| c[i]), 0.5),
                (3, dot(w, &|i| c[i] * c[i]), 1.0 / 3.0),
                (3, dot(w, &|i| ac[i]), 1.0 / 6.0),
                (4, dot(w, &|i| c[i].powi(3)), 0.25),
                (4, dot(w, &|i| c[i] * ac[i]), 0.125),
                (4, dot(w, &|i| ac2[i]), 1.0 / 12.0),
                (4, dot(w, &|i| aac[i]), 1.0 / 24.0),
            ]
        };
        for (order, got, want) in conds(&b) {
            if order <= p {
                assert!(
                    (got - want).abs() < 1e-10,
                    "b, order {order}: {got} vs {want}"
                );
            }
        }
        for (order, got, want) in conds(&bh) {
            if order <= p_hat {
                assert!(
                    (got - want).abs() < 1e-10,
                    "b-hat, order {order}: {got} vs {want}"
                );
            }
        }
        for i in 1..s {
            for k in 2..=q {
                let got: f64 = (0..s).map(|j| a(i, j) * c[j].powi(k as i32 - 1)).sum();
                let want = c[i].powi(k as i32) / k as f64;
                assert!(
                    (got - want).abs() < 1e-10,
                    "stage order {k} at stage {i}: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn tableaus_satisfy_their_order_conditions() {
        check_tableau(&SDIRK4, 4, 3, 1);
        check_tableau(&esdirk4(), 4, 3, 2);
    }

    #[test]
    fn esdirk4_fixed_step_error_falls_with_the_fourth_power_of_h() {
        assert_fourth_order("ESDIRK4", esdirk4());
    }

    /// The tip's error after 0.1 s at constant steps 4e-4, 2e-4 and 1e-4 s against a 16× smaller
    /// step falls with the fourth power of h (a smooth, mildly stiff free chain).
    fn assert_fourth_order(name: &str, tab: Tableau) {
        let t_end = 0.1;
        let reference = tip_fixed_with(1e-4 / 16.0, t_end, tab);
        let errs: Vec<f64> = [4e-4, 2e-4, 1e-4]
            .iter()
            .map(|&h| {
                let p = tip_fixed_with(h, t_end, tab);
                ((p[0] - reference[0]).powi(2) + (p[1] - reference[1]).powi(2)).sqrt()
            })
            .collect();
        let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        eprintln!("{name} fixed-step errors {errs:?}, observed orders {orders:?}");
        for p in orders {
            assert!(
                p > 3.5 && p < 4.6,
                "{name}: observed order {p} (errors {errs:?})"
            );
        }
    }

    /// Tip position after `t_end` with a constant step `h` (no error control).
    fn tip_fixed_with(h: f64, t_end: f64, tab: Tableau) -> [f64; 2] {
        let model = chain_model();
        let mut sys = system(&model);
        let y0 = y0();
        let n = y0.len();
        let mut st = Sdirk::new(&mut sys, 0.0, y0, 1e-12, vec![1e-14; n], f64::INFINITY, h)
            .with_tableau(tab)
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
        assert_fourth_order("SDIRK4", SDIRK4);
    }
}
