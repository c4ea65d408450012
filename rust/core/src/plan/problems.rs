//! The two planning problems as [`Problem`]s for the GA: one [`PlanningProblem`], generic over
//! its [`Variables`].
//!
//! - [`TorqueAngle`] (paper §4.1, [`TorqueAngleProblem`]): variables `[torque (N·m), start angle
//!   (rad)]` for a constant base torque and a straight chain at rest, then a triple per movable
//!   obstacle (below).
//! - [`Obstacles`] (paper §4.3, [`ObstacleProblem`]): variables `[x_0, y_0, r_0, x_1, y_1, r_1,
//!   ...]` (m), one triple per movable `[[obstacle]]` ([`Roles`]); torque profile and start pose
//!   fixed (the scenario's).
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
use crate::error::{Result as CoreResult, TrunkError};
use crate::ga::Problem;
use crate::integrator::simulate::simulate_cancellable;
use crate::params::Obstacle;
use crate::scenario::{PlanSettings, Scenario};

use super::cost::{ClosestApproach, Objective};
use super::result::PlanKind;
use super::roles::Roles;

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
    score_gated(scenario, variant, objective, control, None).map(|s| s.0)
}

/// [`score_variant`] that also measures the gate violation of `roles` (m·s, 0 without
/// `roles` or gates). The gate is measured on the whole simulated path, which is cut at the
/// window end when the target has a window.
pub fn score_gated(
    scenario: &Scenario,
    variant: &Variant,
    objective: &Objective,
    control: &Control,
    roles: Option<&Roles>,
) -> Result<(ClosestApproach, f64), &'static str> {
    let run = || -> Result<(ClosestApproach, f64), &'static str> {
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
        let cancelled = || control.is_cancelled();
        let traj = simulate_cancellable(&model, &start, &scenario.sim, &mut observer, &cancelled)
            .map_err(|e| failure_kind(&e.with_friction(scenario.contact.friction)))?;
        control.tick();
        if control.is_cancelled() {
            // Possibly cut short: not a valid score.
            return Err("interrupted");
        }
        let gate = roles.map_or(0.0, |r| r.gate_violation(&traj));
        objective
            .closest_approach(&traj)
            .map(|c| (c, gate))
            .ok_or("no_samples")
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

/// Evaluates a batch of feasible points elsewhere (e.g. on a Dask cluster), in order: each
/// point's cost and gate violation (m, m·s), or its failure kind. It must return what the local
/// evaluation returns, so that a plan does not depend on where it was computed.
pub type BatchEvaluator<'a> = dyn Fn(&[&[f64]]) -> Vec<Result<(f64, f64), String>> + Sync + 'a;

/// What a planning problem shares: its verification scenario (the good-enough stop's) and an
/// optional evaluator that replaces the local simulations.
#[derive(Clone, Copy, Default)]
pub struct Evaluation<'a> {
    /// The scenario the best point is verified with (its own model and tolerances); `None`:
    /// the problem's own scenario.
    pub verify: Option<&'a Scenario>,
    /// Evaluates batches instead of the local rayon pool.
    pub external: Option<&'a BatchEvaluator<'a>>,
}

impl std::fmt::Debug for Evaluation<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Evaluation")
            .field("verify", &self.verify.is_some())
            .field("external", &self.external.is_some())
            .finish()
    }
}

/// A batch through the external evaluator, failures tallied as the local evaluation tallies
/// them.
fn evaluate_external(
    external: &BatchEvaluator<'_>,
    failures: &FailureTally,
    xs: &[&[f64]],
) -> Vec<Option<(f64, f64)>> {
    external(xs)
        .into_iter()
        .map(|r| match r {
            Ok(s) => Some(s),
            Err(kind) => {
                if kind != "interrupted" {
                    failures.add(&kind);
                }
                None
            }
        })
        .collect()
}

/// The verified cost of a scored point: its cost when it simulated and touched no gate.
fn verified(scored: Result<(ClosestApproach, f64), &'static str>) -> Option<f64> {
    match scored {
        Ok((c, 0.0)) => Some(c.cost),
        _ => None,
    }
}

/// Evaluate through [`score_gated`], tallying failures.
fn evaluate_point(
    failures: &FailureTally,
    scored: Result<(ClosestApproach, f64), &'static str>,
) -> Option<(f64, f64)> {
    match scored {
        Ok((c, gate)) => Some((c.cost, gate)),
        Err(kind) => {
            if kind != "interrupted" {
                failures.add(kind);
            }
            None
        }
    }
}

/// The GA's default batch: every point on rayon's pool, in order.
fn local_batch<P: Problem>(problem: &P, xs: &[&[f64]]) -> Vec<Option<(f64, f64)>> {
    use rayon::prelude::*;
    xs.par_iter()
        .map(|x| problem.evaluate_with_violation(x))
        .collect()
}

/// Bounds of `count` obstacle triples `[x, y, r]`.
fn triple_bounds(plan: &PlanSettings, count: usize) -> (Vec<f64>, Vec<f64>) {
    let [[x0, x1], [y0, y1]] = plan.position_bounds;
    let [r0, r1] = plan.radius_bounds;
    let lower = (0..count).flat_map(|_| [x0, y0, r0]).collect();
    let upper = (0..count).flat_map(|_| [x1, y1, r1]).collect();
    (lower, upper)
}

/// What tells the two planning problems apart: the variables ahead of the movable obstacles'
/// triples, which obstacles are movable, and the constraints of those variables.
pub trait Variables: std::fmt::Debug + Send + Sync + 'static {
    /// Which problem this is.
    const KIND: PlanKind;
    /// The number of variables ahead of the obstacle triples.
    const LEADING: usize;
    /// Whether every obstacle that is not a gate is movable when none is marked `movable`.
    const ALL_IF_NONE: bool;
    /// Names of the leading variables.
    fn leading_names() -> Vec<String>;
    /// Bounds of the leading variables.
    fn leading_bounds(plan: &PlanSettings) -> (Vec<f64>, Vec<f64>);
    /// The constant torque (N·m) and straight start angle (rad) a point sets (`None`: the
    /// scenario's).
    fn torque_angle(x: &[f64]) -> (Option<f64>, Option<f64>);
    /// The start pose of a point.
    fn start_angles(scenario: &Scenario, x: &[f64]) -> Vec<f64>;
    /// Violation of the leading variables' own constraints (m or N·m; 0 when none).
    fn own_violation(_plan: &PlanSettings, _x: &[f64]) -> f64 {
        0.0
    }
    /// Repair the leading variables (see the module docs).
    fn repair(_plan: &PlanSettings, _x: &mut [f64]) {}
    /// An error when the scenario has nothing for this problem to plan.
    fn check(_roles: &Roles) -> CoreResult<()> {
        Ok(())
    }
}

/// Paper §4.1: constant torque and straight start angle; with obstacles marked `movable`, their
/// positions and radii too (variables `[torque, angle, x_i, y_i, r_i, ...]`). Bounds
/// `plan.torque_bounds`, `plan.angle_bounds`; constraint `|τ| ≥ plan.min_abs_torque`
/// (repaired).
#[derive(Debug, Default, Clone, Copy)]
pub struct TorqueAngle;

impl Variables for TorqueAngle {
    const KIND: PlanKind = PlanKind::TorqueAngle;
    const LEADING: usize = 2;
    const ALL_IF_NONE: bool = false;

    fn leading_names() -> Vec<String> {
        vec!["torque".into(), "angle".into()]
    }

    fn leading_bounds(plan: &PlanSettings) -> (Vec<f64>, Vec<f64>) {
        let (t, a) = (plan.torque_bounds, plan.angle_bounds);
        (vec![t[0], a[0]], vec![t[1], a[1]])
    }

    fn torque_angle(x: &[f64]) -> (Option<f64>, Option<f64>) {
        (Some(x[0]), Some(x[1]))
    }

    fn start_angles(scenario: &Scenario, x: &[f64]) -> Vec<f64> {
        vec![x[1]; scenario.chain.n()]
    }

    fn own_violation(plan: &PlanSettings, x: &[f64]) -> f64 {
        (plan.min_abs_torque - x[0].abs()).max(0.0)
    }

    fn repair(plan: &PlanSettings, x: &mut [f64]) {
        let [lo, hi] = plan.torque_bounds;
        x[0] = repair_torque(x[0], plan.min_abs_torque, lo, hi);
    }
}

/// Paper §4.3: positions and radii of the scenario's movable obstacles (all that are not gates
/// when none is marked); torque and start fixed. Bounds `plan.position_bounds`,
/// `plan.radius_bounds`.
#[derive(Debug, Default, Clone, Copy)]
pub struct Obstacles;

impl Variables for Obstacles {
    const KIND: PlanKind = PlanKind::Obstacles;
    const LEADING: usize = 0;
    const ALL_IF_NONE: bool = true;

    fn leading_names() -> Vec<String> {
        Vec::new()
    }

    fn leading_bounds(_plan: &PlanSettings) -> (Vec<f64>, Vec<f64>) {
        (Vec::new(), Vec::new())
    }

    fn torque_angle(_x: &[f64]) -> (Option<f64>, Option<f64>) {
        (None, None)
    }

    fn start_angles(scenario: &Scenario, _x: &[f64]) -> Vec<f64> {
        scenario.start.angles.clone()
    }

    fn check(roles: &Roles) -> CoreResult<()> {
        roles.require_movable()
    }
}

/// A planning problem of the GA: the scenario, the objective and the obstacles' roles, with
/// the variables of `V`.
#[derive(Debug)]
pub struct PlanningProblem<'a, V: Variables> {
    pub scenario: &'a Scenario,
    pub objective: Objective,
    /// Movable obstacles and gates.
    pub roles: Roles,
    pub failures: FailureTally,
    /// Cancellation and progress (simulations finished).
    pub control: Control,
    /// Verification scenario and external evaluator.
    pub evaluation: Evaluation<'a>,
    variables: std::marker::PhantomData<V>,
}

/// The problem of paper §4.1.
pub type TorqueAngleProblem<'a> = PlanningProblem<'a, TorqueAngle>;
/// The problem of paper §4.3.
pub type ObstacleProblem<'a> = PlanningProblem<'a, Obstacles>;

impl TorqueAngleProblem<'_> {
    /// The simulation variant of a point `[torque, angle]` (obstacles as in the file).
    pub fn variant(x: &[f64]) -> Variant {
        Variant {
            torque: Some(x[0]),
            angle: Some(x[1]),
            obstacles: None,
        }
    }
}

impl<'a, V: Variables> PlanningProblem<'a, V> {
    /// The problem for `scenario` with bounds and constraints from its `[plan]` table.
    pub fn new(scenario: &'a Scenario, objective: Objective) -> Self {
        PlanningProblem {
            scenario,
            objective,
            roles: Roles::of(scenario, V::ALL_IF_NONE),
            failures: FailureTally::default(),
            control: Control::default(),
            evaluation: Evaluation::default(),
            variables: std::marker::PhantomData,
        }
    }

    /// Variable names, in order: the leading ones, then `obstacle[i].x`, `.y`, `.radius`.
    pub fn names(&self) -> Vec<String> {
        let mut v = V::leading_names();
        v.extend(self.roles.names());
        v
    }

    /// The obstacle triples of a point.
    pub fn triples<'x>(&self, x: &'x [f64]) -> &'x [f64] {
        x.get(V::LEADING..).unwrap_or(&[])
    }

    /// The full obstacle layout of a point (file order).
    pub fn layout(&self, x: &[f64]) -> Vec<Obstacle> {
        self.roles.layout(self.triples(x))
    }

    /// The simulation variant of a point (movable obstacles placed, if any).
    pub fn variant_of(&self, x: &[f64]) -> Variant {
        let (torque, angle) = V::torque_angle(x);
        Variant {
            torque,
            angle,
            obstacles: (!self.roles.movable.is_empty()).then(|| self.layout(x)),
        }
    }

    /// Score a point (simulates it), `Err(kind)` when the simulation fails.
    pub fn score(&self, x: &[f64]) -> Result<ClosestApproach, &'static str> {
        self.score_gated(x).map(|s| s.0)
    }

    /// Score a point and measure its gate violation (m·s).
    pub fn score_gated(&self, x: &[f64]) -> Result<(ClosestApproach, f64), &'static str> {
        self.score_in(self.scenario, x, &self.control)
    }

    /// [`Self::score_gated`] in `scenario` (this problem's, or its verification scenario).
    pub fn score_in(
        &self,
        scenario: &Scenario,
        x: &[f64],
        control: &Control,
    ) -> Result<(ClosestApproach, f64), &'static str> {
        score_gated(
            scenario,
            &self.variant_of(x),
            &self.objective,
            control,
            Some(&self.roles),
        )
    }
}

impl<V: Variables> Problem for PlanningProblem<'_, V> {
    fn dim(&self) -> usize {
        V::LEADING + 3 * self.roles.movable.len()
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let plan = &self.scenario.plan;
        let (mut lower, mut upper) = V::leading_bounds(plan);
        let (lo, hi) = triple_bounds(plan, self.roles.movable.len());
        lower.extend(lo);
        upper.extend(hi);
        (lower, upper)
    }

    fn evaluate(&self, x: &[f64]) -> Option<f64> {
        self.evaluate_with_violation(x).map(|s| s.0)
    }

    fn evaluate_with_violation(&self, x: &[f64]) -> Option<(f64, f64)> {
        evaluate_point(&self.failures, self.score_gated(x))
    }

    fn evaluate_batch(&self, xs: &[&[f64]]) -> Vec<Option<(f64, f64)>> {
        match self.evaluation.external {
            Some(ext) => evaluate_external(ext, &self.failures, xs),
            None => local_batch(self, xs),
        }
    }

    fn verified_cost(&self, x: &[f64]) -> Option<f64> {
        let sc = self.evaluation.verify.unwrap_or(self.scenario);
        verified(self.score_in(sc, x, &Control::default()))
    }

    fn constraint_violation(&self, x: &[f64]) -> f64 {
        let angles = V::start_angles(self.scenario, x);
        V::own_violation(&self.scenario.plan, x)
            + self.roles.layout_violation(&self.layout(x), &angles)
    }

    fn repair(&self, x: &mut [f64]) {
        V::repair(&self.scenario.plan, x);
    }

    fn cancelled(&self) -> bool {
        self.control.is_cancelled()
    }
}
