//! The two planning problems as [`Problem`]s for the GA.
//!
//! - [`TorqueAngleProblem`] (paper §4.1): variables `[torque (N·m), start angle (rad)]` for a
//!   constant base torque and a straight chain at rest; obstacles fixed.
//! - [`ObstacleProblem`] (paper §4.3): variables `[x_0, y_0, r_0, x_1, y_1, r_1, ...]` (m), one
//!   triple per `[[obstacle]]` of the scenario; torque profile and start pose fixed (the
//!   scenario's).
//!
//! Constraints are feasibility constraints (Deb's rules in the GA, no penalty weights):
//! - `|τ| ≥ plan.min_abs_torque` — also *repaired*: a torque inside the forbidden band
//!   `(−m, m)` is mirrored about the nearer band edge, `τ ↦ sign(τ)(2m − |τ|)` (zero maps to
//!   `+2m`); if that leaves the bounds it is mirrored to the other sign, and failing that moved
//!   to the nearest feasible torque. Mirroring keeps the children's spread (a clamp would pile
//!   them onto ±m) and every repaired torque is feasible, so no simulation is wasted on the band.
//! - the start pose must not intersect an obstacle: the violation is the summed penetration
//!   `Σ max(0, r + thickness − dist(link, centre))` (m) over links and obstacles. Such points are
//!   never simulated.
//!
//! A simulation that fails (step budget, divergence, chattering, ...) scores as a failed
//! evaluation (`None`): infeasible, counted by the GA, and tallied here by kind.

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;

use crate::batch::{prepare, Control, Variant};
use crate::error::TrunkError;
use crate::ga::Problem;
use crate::geometry::{joint_positions, segment_closest};
use crate::params::Obstacle;
use crate::scenario::Scenario;
use crate::simulate::simulate_with;

use super::cost::{ClosestApproach, Objective};

/// Summed penetration of the chain pose `angles` into `obstacles` (0 when free), m.
pub fn start_penetration(
    lengths: &[f64],
    angles: &[f64],
    thickness: f64,
    obstacles: &[Obstacle],
) -> f64 {
    if obstacles.is_empty() {
        return 0.0;
    }
    let joints = joint_positions(lengths, angles);
    let mut total = 0.0;
    for seg in joints.windows(2) {
        for o in obstacles {
            let d = segment_closest(seg[0], seg[1], [o.x, o.y]).dist;
            total += (o.radius + thickness - d).max(0.0);
        }
    }
    total
}

/// Short name of a failure kind (keys of the failure tally).
pub fn failure_kind(e: &TrunkError) -> &'static str {
    match e {
        TrunkError::InvalidInput { .. } => "invalid_input",
        TrunkError::Parse { .. } => "parse",
        TrunkError::Io { .. } => "io",
        TrunkError::StepBudget { .. } => "step_budget",
        TrunkError::StepSizeUnderflow { .. } => "step_size_underflow",
        TrunkError::Diverged { .. } => "diverged",
        TrunkError::Chattering { .. } | TrunkError::ContactChattering { .. } => "chattering",
        TrunkError::Interrupted => "interrupted",
    }
}

/// Failed simulations by kind. Totals do not depend on scheduling (each point's outcome is
/// deterministic), so the tally is reproducible.
#[derive(Debug, Default)]
pub struct FailureTally(Mutex<BTreeMap<String, usize>>);

impl FailureTally {
    fn add(&self, kind: &str) {
        let mut m = self.0.lock().unwrap_or_else(|p| p.into_inner());
        *m.entry(kind.to_string()).or_default() += 1;
    }

    /// A copy of the tally.
    pub fn snapshot(&self) -> BTreeMap<String, usize> {
        self.0.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }
}

/// Simulate `variant` of `scenario` and score it; `Err(kind)` on failure. Stops the simulation
/// at the window end, or with `Err("interrupted")` as soon as `control` is cancelled. Never
/// panics (a panic in the simulator is caught and reported as `"panic"`).
pub fn score_variant(
    scenario: &Scenario,
    variant: &Variant,
    objective: &Objective,
    control: &Control,
) -> Result<ClosestApproach, &'static str> {
    let run = || -> Result<ClosestApproach, &'static str> {
        if control.is_cancelled() {
            return Err("interrupted");
        }
        let (model, start) = prepare(scenario, variant).map_err(|e| failure_kind(&e))?;
        let stop = objective.stop_after();
        let mut observer = |t: f64, _tip: [f64; 2]| {
            !control.is_cancelled()
                && match stop {
                    Some(t1) => t < t1,
                    None => true,
                }
        };
        let traj = simulate_with(&model, &start, &scenario.sim, &mut observer)
            .map_err(|e| failure_kind(&e.with_friction(scenario.contact.friction)))?;
        control.tick();
        if control.is_cancelled() {
            // Possibly cut short: not a valid score.
            return Err("interrupted");
        }
        objective.closest_approach(&traj).ok_or("no_samples")
    };
    catch_unwind(AssertUnwindSafe(run)).unwrap_or(Err("panic"))
}

/// Mirror a torque out of the band `(−m, m)` into `[lo, hi]` (see the module docs).
pub fn repair_torque(tau: f64, m: f64, lo: f64, hi: f64) -> f64 {
    let ok = |t: f64| t.abs() >= m && t >= lo && t <= hi;
    if ok(tau) || m <= 0.0 {
        return tau;
    }
    let sign = if tau < 0.0 { -1.0 } else { 1.0 };
    let mirrored = sign * (2.0 * m - tau.abs());
    if ok(mirrored) {
        return mirrored;
    }
    if ok(-mirrored) {
        return -mirrored;
    }
    // Nearest point of [lo, hi] \ (−m, m): the ends of its (at most two) intervals.
    let mut candidates = Vec::with_capacity(4);
    if hi >= m {
        candidates.extend([lo.max(m), hi]);
    }
    if lo <= -m {
        candidates.extend([lo, hi.min(-m)]);
    }
    candidates
        .into_iter()
        .min_by(|a, b| (a - tau).abs().total_cmp(&(b - tau).abs()))
        .unwrap_or(tau)
}

/// Paper §4.1: constant torque and straight start angle, obstacles fixed.
#[derive(Debug)]
pub struct TorqueAngleProblem<'a> {
    pub scenario: &'a Scenario,
    pub objective: Objective,
    pub torque_bounds: [f64; 2],
    pub angle_bounds: [f64; 2],
    pub min_abs_torque: f64,
    pub failures: FailureTally,
    /// Cancellation and progress (simulations finished).
    pub control: Control,
}

impl<'a> TorqueAngleProblem<'a> {
    /// The problem for `scenario` with bounds and constraint from its `[plan]` table.
    pub fn new(scenario: &'a Scenario, objective: Objective) -> Self {
        let p = &scenario.plan;
        TorqueAngleProblem {
            scenario,
            objective,
            torque_bounds: p.torque_bounds,
            angle_bounds: p.angle_bounds,
            min_abs_torque: p.min_abs_torque,
            failures: FailureTally::default(),
            control: Control::default(),
        }
    }

    /// Variable names, in order.
    pub fn names() -> Vec<String> {
        vec!["torque".into(), "angle".into()]
    }

    /// The simulation variant of a point.
    pub fn variant(x: &[f64]) -> Variant {
        Variant {
            torque: Some(x[0]),
            angle: Some(x[1]),
            obstacles: None,
        }
    }

    /// Score a point (simulates it), `Err(kind)` when the simulation fails.
    pub fn score(&self, x: &[f64]) -> Result<ClosestApproach, &'static str> {
        score_variant(
            self.scenario,
            &Self::variant(x),
            &self.objective,
            &self.control,
        )
    }

    fn start_violation(&self, angle: f64) -> f64 {
        let ch = &self.scenario.chain;
        let angles = vec![angle; ch.n()];
        start_penetration(&ch.lengths, &angles, ch.thickness, &self.scenario.obstacles)
    }
}

impl Problem for TorqueAngleProblem<'_> {
    fn dim(&self) -> usize {
        2
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (
            vec![self.torque_bounds[0], self.angle_bounds[0]],
            vec![self.torque_bounds[1], self.angle_bounds[1]],
        )
    }

    fn evaluate(&self, x: &[f64]) -> Option<f64> {
        match self.score(x) {
            Ok(c) => Some(c.cost),
            Err(kind) => {
                if kind != "interrupted" {
                    self.failures.add(kind);
                }
                None
            }
        }
    }

    fn constraint_violation(&self, x: &[f64]) -> f64 {
        (self.min_abs_torque - x[0].abs()).max(0.0) + self.start_violation(x[1])
    }

    fn repair(&self, x: &mut [f64]) {
        let [lo, hi] = self.torque_bounds;
        x[0] = repair_torque(x[0], self.min_abs_torque, lo, hi);
    }

    fn cancelled(&self) -> bool {
        self.control.is_cancelled()
    }
}

/// Paper §4.3: positions and radii of the scenario's obstacles; torque and start fixed.
#[derive(Debug)]
pub struct ObstacleProblem<'a> {
    pub scenario: &'a Scenario,
    pub objective: Objective,
    /// Number of obstacles K (the scenario's `[[obstacle]]` count).
    pub count: usize,
    pub position_bounds: [[f64; 2]; 2],
    pub radius_bounds: [f64; 2],
    pub failures: FailureTally,
    /// Cancellation and progress (simulations finished).
    pub control: Control,
}

impl<'a> ObstacleProblem<'a> {
    /// The problem for `scenario` with bounds from its `[plan]` table.
    pub fn new(scenario: &'a Scenario, objective: Objective) -> Self {
        let p = &scenario.plan;
        ObstacleProblem {
            scenario,
            objective,
            count: scenario.obstacles.len(),
            position_bounds: p.position_bounds,
            radius_bounds: p.radius_bounds,
            failures: FailureTally::default(),
            control: Control::default(),
        }
    }

    /// Variable names, in order: `obstacle[i].x`, `obstacle[i].y`, `obstacle[i].radius`.
    pub fn names(count: usize) -> Vec<String> {
        (0..count)
            .flat_map(|i| {
                ["x", "y", "radius"]
                    .into_iter()
                    .map(move |k| format!("obstacle[{i}].{k}"))
            })
            .collect()
    }

    /// The obstacle layout of a point.
    pub fn layout(x: &[f64]) -> Vec<Obstacle> {
        x.chunks_exact(3)
            .map(|c| Obstacle {
                x: c[0],
                y: c[1],
                radius: c[2],
            })
            .collect()
    }

    /// Score a point (simulates it), `Err(kind)` when the simulation fails.
    pub fn score(&self, x: &[f64]) -> Result<ClosestApproach, &'static str> {
        let variant = Variant {
            torque: None,
            angle: None,
            obstacles: Some(Self::layout(x)),
        };
        score_variant(self.scenario, &variant, &self.objective, &self.control)
    }
}

impl Problem for ObstacleProblem<'_> {
    fn dim(&self) -> usize {
        3 * self.count
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let [[x0, x1], [y0, y1]] = self.position_bounds;
        let [r0, r1] = self.radius_bounds;
        let lower = (0..self.count).flat_map(|_| [x0, y0, r0]).collect();
        let upper = (0..self.count).flat_map(|_| [x1, y1, r1]).collect();
        (lower, upper)
    }

    fn evaluate(&self, x: &[f64]) -> Option<f64> {
        match self.score(x) {
            Ok(c) => Some(c.cost),
            Err(kind) => {
                if kind != "interrupted" {
                    self.failures.add(kind);
                }
                None
            }
        }
    }

    fn constraint_violation(&self, x: &[f64]) -> f64 {
        let ch = &self.scenario.chain;
        start_penetration(
            &ch.lengths,
            &self.scenario.start.angles,
            ch.thickness,
            &Self::layout(x),
        )
    }

    fn cancelled(&self) -> bool {
        self.control.is_cancelled()
    }
}
