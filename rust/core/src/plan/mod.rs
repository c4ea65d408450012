//! The planner (paper §4.1 and §4.3): the GA of [`crate::ga`] applied to the simulator.
//!
//! - [`plan`] solves the problem [`PlanOptions::kind`] names, one [`problems::PlanningProblem`]
//!   generic over its [`problems::Variables`]:
//!   - [`PlanKind::TorqueAngle`] (the default): find the constant base torque and the straight
//!     start angle that bring the tip closest to the scenario's `[target]`; obstacles marked
//!     `movable = true` are placed jointly with them.
//!   - [`PlanKind::Obstacles`]: find positions and radii of the scenario's movable obstacles
//!     (`movable = true`; when none is marked, every obstacle that is not a gate) for the
//!     scenario's fixed torque and start.
//!
//!   Gates (`avoid = true`) are constraints of both ([`scene`]). [`Hooks`] carry a run's
//!   observer, cancellation and external evaluator.
//! - [`cost_map`]: the (angle, torque) landscape of Fig. 4a in one parallel batch.
//!
//! The cost is in [`cost`] (Eq. 7 on the continuous path, window, direction terms), the problems
//! and their constraints in [`problems`], the result in [`result`] (and its summary text,
//! [`PlanResult::summary`]).
//!
//! # Settings
//! `[plan]` maps onto [`GaSettings`]: `population`, `generations` → `max_generations`,
//! `stall_generations`, `stall_tolerance`, `elite_count`, `crossover_fraction`, `seed`; the
//! operator parameters keep the GA's defaults. [`PlanOptions`] overrides some of them per run;
//! the overridden settings are validated with the scenario's rules (errors name `plan.*`).
//!
//! # Screening and verification
//! `plan.rtol` / `plan.atol` (or [`PlanOptions::rtol`] / [`PlanOptions::atol`]) set the
//! integrator tolerances of the GA's simulations, which only have to rank candidates; absent,
//! they are `[sim]`'s. The best point is then re-simulated once at the scenario's own `[sim]`
//! settings: the result's `cost`, `closest` and feasibility come from that verification, and
//! the GA's own cost of the point (at the screening tolerances) is `screen_cost`. Without
//! screening tolerances the two runs are identical and so are the two costs. [`cost_map`] is
//! not a search but a reported landscape, so it always simulates at `[sim]`'s tolerances.
//!
//! `plan.contact_model` (or [`PlanOptions::contact_model`]) is the screening contact model in
//! the same sense: the GA's simulations use it, the verification uses `[contact]`'s model, so
//! the fast rigid limit can rank candidates while the reported distance is the penalty law's
//! (the paper's model). Absent, it is `contact.model`.
//!
//! # Threads
//! Simulations of a generation run on rayon's current pool; wrap the call in
//! [`in_pool`] (or your own `ThreadPool::install`) to choose the thread count. The result is
//! bit-identical for any thread count.

pub mod cost;
pub mod cost_map;
pub mod external;
pub mod problems;
pub mod result;
pub mod roles;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_goal;
#[cfg(test)]
mod tests_movable;
#[cfg(test)]
mod tests_screen;

use std::ops::ControlFlow;

pub use crate::batch::Control;
use crate::error::{Result, TrunkError};
use crate::ga::{minimize, GaResult, GaSettings, GenerationReport, Problem};
use crate::params::ContactModel;
use crate::scenario::limits::{check_cap, DEFAULT_MAX_EVALUATIONS, DEFAULT_MAX_GRID_POINTS};
use crate::scenario::{PlanSettings, Scenario, Target};

pub use cost::{ClosestApproach, Objective, DEFAULT_DIRECTION_WEIGHT};
pub use cost_map::CostMap;
pub use external::{CostFunction, PointScore};
pub use problems::{
    BatchEvaluator, Evaluation, ObstacleProblem, Obstacles, PlanningProblem, TorqueAngle,
    TorqueAngleProblem, Variables,
};
pub use result::{PlanKind, PlanResult, Variable};
pub use roles::{PlacedObstacle, Roles};

/// Per-run overrides of the scenario's `[plan]` settings (and a few planner-only options).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlanOptions {
    /// Which problem to solve (default: torque and angle).
    pub kind: PlanKind,
    pub seed: Option<u64>,
    pub generations: Option<usize>,
    pub population: Option<usize>,
    pub stall_generations: Option<usize>,
    /// Weight of each direction term, m (default [`DEFAULT_DIRECTION_WEIGHT`]).
    pub direction_weight: Option<f64>,
    /// Stop as soon as the cost is ≤ this, m.
    pub target_cost: Option<f64>,
    /// Cap on population × (generations + 1) simulations (default
    /// [`DEFAULT_MAX_EVALUATIONS`]); checked before the run starts.
    pub max_evaluations: Option<usize>,
    /// Override `plan.rtol`: the screening relative tolerance of the GA's simulations.
    pub rtol: Option<f64>,
    /// Override `plan.atol`: the screening absolute tolerance of the GA's simulations.
    pub atol: Option<f64>,
    /// Override `plan.contact_model`: the contact model of the GA's simulations.
    pub contact_model: Option<ContactModel>,
    /// Override `plan.screen`: default screening on (`true`) or off.
    pub screen: Option<bool>,
    /// Override `plan.goal`, m: the good-enough stop (0: off).
    pub goal: Option<f64>,
    /// Override `plan.refine`: whether the good-enough stop refines the best point locally near
    /// the goal (default: with a goal and a target without direction terms; docs/planner.md).
    pub refine: Option<bool>,
}

/// The observer type of the planning functions: called once per generation on the calling
/// thread; `ControlFlow::Break(())` stops the run with the best so far.
pub type Observer<'a> = dyn FnMut(&GenerationReport) -> ControlFlow<()> + 'a;

/// The scenario's `[plan]` with the overrides applied and validated.
pub fn effective_settings(plan: &PlanSettings, options: &PlanOptions) -> Result<PlanSettings> {
    let mut p = plan.clone();
    if let Some(s) = options.seed {
        p.seed = s;
    }
    if let Some(g) = options.generations {
        p.generations = g;
    }
    if let Some(n) = options.population {
        p.population = n;
        // An explicit elite count that no longer fits is an error of the caller's making; the
        // default (None) follows the new population.
    }
    if let Some(s) = options.stall_generations {
        p.stall_generations = s;
    }
    if options.rtol.is_some() {
        p.rtol = options.rtol;
    }
    if options.atol.is_some() {
        p.atol = options.atol;
    }
    if options.contact_model.is_some() {
        p.contact_model = options.contact_model;
    }
    if let Some(on) = options.screen {
        p.screen = on;
    }
    if let Some(g) = options.goal {
        p.goal = g;
    }
    if options.refine.is_some() {
        p.refine = options.refine;
    }
    p.validate()?;
    let cap = options.max_evaluations.unwrap_or(DEFAULT_MAX_EVALUATIONS);
    let budget = p
        .generations
        .checked_add(1)
        .and_then(|g| g.checked_mul(p.population));
    check_cap(
        "plan.population × (plan.generations + 1)",
        budget,
        cap,
        "--max-evaluations (max_evaluations=)",
    )?;
    Ok(p)
}

/// Upper bound on the simulations of a run with these settings: population × (generations + 1).
pub fn evaluation_budget(plan: &PlanSettings) -> usize {
    plan.population
        .saturating_mul(plan.generations.saturating_add(1))
}

/// [`GaSettings`] for `[plan]` settings. `directions`: whether the cost has direction terms;
/// the refinement aims at a zero of the cost, so by default it runs only on a pure distance.
pub fn ga_settings(plan: &PlanSettings, options: &PlanOptions, directions: bool) -> GaSettings {
    let goal = Some(plan.goal).filter(|&g| g > 0.0);
    GaSettings {
        population: plan.population,
        max_generations: plan.generations,
        stall_generations: plan.stall_generations,
        stall_tolerance: plan.stall_tolerance,
        elite_count: plan.elite_count,
        crossover_fraction: plan.crossover_fraction,
        seed: plan.seed,
        target_cost: options.target_cost,
        goal,
        refine: goal.is_some() && plan.refine.unwrap_or(!directions),
        ..GaSettings::default()
    }
}

/// The scenario's target, or an error naming `target`.
pub fn require_target(scenario: &Scenario) -> Result<Target> {
    scenario.target.ok_or_else(|| {
        TrunkError::invalid(
            "target",
            "missing",
            "planning needs a [target] table with x and y",
        )
    })
}

fn objective(scenario: &Scenario, options: &PlanOptions) -> Result<Objective> {
    let target = require_target(scenario)?;
    let mut obj = Objective::new(target, &scenario.chain.lengths);
    // The run's option wins over the scenario's `target.direction_weight`.
    if let Some(w) = options.direction_weight.or(target.direction_weight) {
        if !(w.is_finite() && w >= 0.0) {
            return Err(TrunkError::invalid(
                "direction_weight",
                w,
                "must be finite and >= 0",
            ));
        }
        obj.direction_weight = w;
    }
    Ok(obj)
}

/// Run `f` on a fresh rayon pool of `threads` threads (`None`: the current pool).
pub fn in_pool<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T> {
    crate::scenario::limits::check_threads("threads", threads)?;
    match threads {
        None => Ok(f()),
        Some(0) => Err(TrunkError::invalid("threads", 0, "must be >= 1")),
        Some(k) => rayon::ThreadPoolBuilder::new()
            .num_threads(k)
            .build()
            .map(|pool| pool.install(f))
            .map_err(|e| TrunkError::invalid("threads", k, e.to_string())),
    }
}

/// How a run of [`plan`] is watched and stopped, and where its simulations run; the default
/// runs quietly to its end on the current rayon pool.
#[derive(Default)]
pub struct Hooks<'a> {
    observer: Option<Box<Observer<'a>>>,
    control: Control,
    external: Option<&'a BatchEvaluator<'a>>,
}

impl<'a> Hooks<'a> {
    /// Call `observer` once per generation on the calling thread; `ControlFlow::Break(())`
    /// stops the run with the best so far (`stop_reason = observer`).
    pub fn observer(
        mut self,
        observer: impl FnMut(&GenerationReport) -> ControlFlow<()> + 'a,
    ) -> Self {
        self.observer = Some(Box::new(observer));
        self
    }

    /// Stop with the best of the completed generations (`stop_reason = interrupted`) as soon
    /// as `control` is cancelled; `control` also counts the simulations run.
    pub fn control(mut self, control: &Control) -> Self {
        self.control = control.clone();
        self
    }

    /// Compute the GA's simulations with `external` (e.g. on a cluster; it must return what
    /// local evaluation returns, and then so does the plan). The good-enough stop and the
    /// final verification run here.
    pub fn external(mut self, external: Option<&'a BatchEvaluator<'a>>) -> Self {
        self.external = external;
        self
    }
}

/// Plan for `scenario` (paper §4.1 and §4.3): the problem [`PlanOptions::kind`] names, with the
/// scenario's `[plan]` settings and the options' overrides.
///
/// Torque and angle: variables `[torque, angle]` (then a triple per movable obstacle), bounds
/// `plan.torque_bounds`, `plan.angle_bounds`, constraint `|torque| ≥ plan.min_abs_torque`
/// (repaired) and a start pose free of obstacles. Obstacles: the positions and radii of the
/// movable obstacles (the file's values of those are ignored) for the scenario's torque and
/// start; the others stay fixed. Bounds `plan.position_bounds`, `plan.radius_bounds`; a layout
/// that overlaps the start pose, the base or another obstacle is infeasible and never simulated,
/// and so is a path that touches a gate ([`scene`]).
pub fn plan(scenario: &Scenario, options: &PlanOptions, hooks: Hooks<'_>) -> Result<PlanResult> {
    match options.kind {
        PlanKind::TorqueAngle => solve::<TorqueAngle>(scenario, options, hooks),
        PlanKind::Obstacles => solve::<Obstacles>(scenario, options, hooks),
    }
}

/// [`plan`] for the problem with variables `V`: the GA at the screening settings, then the
/// verification of its best point at the scenario's own.
fn solve<V: Variables>(
    scenario: &Scenario,
    options: &PlanOptions,
    mut hooks: Hooks<'_>,
) -> Result<PlanResult> {
    V::check(&Roles::of(scenario, V::ALL_IF_NONE))?;
    let settings = effective_settings(&scenario.plan, options)?;
    let obj = objective(scenario, options)?;
    let (sc, screen) = screening_scenarios(scenario, &settings);
    let mut problem = PlanningProblem::<V>::new(&screen, obj.clone());
    problem.control = hooks.control.clone();
    problem.evaluation = Evaluation {
        verify: Some(&sc),
        external: hooks.external,
    };
    let mut quiet = |_: &GenerationReport| ControlFlow::Continue(());
    let observer: &mut Observer<'_> = match hooks.observer.as_deref_mut() {
        Some(o) => o,
        None => &mut quiet,
    };
    let ga_set = ga_settings(&settings, options, obj.has_directions());
    let ga = minimize(&problem, &ga_set, observer)?;
    let verified = verify(&ga, &screen, |x| {
        problem.score_in(&sc, x, &Control::default())
    });
    Ok(finish(&problem, ga, verified, &obj, settings))
}

/// The result of a run: the GA's best point, its verification and the run's settings.
fn finish<V: Variables>(
    problem: &PlanningProblem<'_, V>,
    ga: GaResult,
    verified: Verification,
    objective: &Objective,
    settings: PlanSettings,
) -> PlanResult {
    let (lower, upper) = problem.bounds();
    let variables = problem
        .names()
        .into_iter()
        .enumerate()
        .map(|(i, name)| Variable {
            name,
            value: ga.best_x[i],
            lower: lower[i],
            upper: upper[i],
        })
        .collect();
    // Feasible when the GA's best point is, and its verification at the scenario's tolerances
    // simulated and touched no gate (always so when the GA did not screen).
    let feasible = ga.best_cost.is_some() && verified.ok();
    let violation = ga.best_violation.max(verified.gate_violation);
    let (torque, angle) = V::torque_angle(&ga.best_x);
    // The layout is reported whenever the planner moved something: every obstacle in file
    // order, flagged `movable` / `avoid`.
    let roles = &problem.roles;
    let obstacles = (!roles.movable.is_empty())
        .then(|| roles.placed(&roles.layout(problem.triples(&ga.best_x))));
    let mut result = PlanResult {
        kind: V::KIND,
        variables,
        torque,
        angle,
        obstacles,
        feasible,
        cost: verified.closest.map(|c| c.cost),
        screen_cost: ga.best_cost,
        screen_rtol: verified.screen_rtol,
        screen_atol: verified.screen_atol,
        screen_contact_model: verified.screen_contact_model,
        verify_failure: verified.failure.map(str::to_string),
        violation,
        closest: verified.closest,
        target: objective.target,
        direction_weight: objective.direction_weight,
        generations: ga.generations,
        evaluations: ga.evaluations,
        failed_evaluations: ga.failed_evaluations,
        verifications: ga.verifications,
        refinements: ga.refinements,
        failures: problem.failures.snapshot(),
        stop_reason: ga.stop_reason,
        stop_detail: String::new(),
        seed: ga.seed,
        settings,
        ga_settings: ga.settings,
        history: ga.history,
        version: ga.version.to_string(),
    };
    result.stop_detail = result.stop_explanation();
    result
}

/// The scenario with the run's `[plan]` settings (its `[sim]` and `[contact]` untouched: the
/// verification's), and its copy with the screening tolerances and contact model (the GA's).
pub fn screening_scenarios(scenario: &Scenario, settings: &PlanSettings) -> (Scenario, Scenario) {
    let mut sc = scenario.clone();
    sc.plan = settings.clone();
    let mut screen = sc.clone();
    let gates = has_gates(&sc);
    screen.sim.solver = settings.screening_solver(&sc.sim.solver, gates);
    screen.contact = settings.screening_contact(&sc.contact, gates);
    (sc, screen)
}

/// Whether the scene has gates (`avoid = true` obstacles).
pub fn has_gates(scenario: &Scenario) -> bool {
    scenario.roles.iter().any(|r| r.avoid)
}

/// The best point re-simulated at the scenario's `[sim]` settings and `[contact]` model.
#[derive(Debug, Clone, Default)]
struct Verification {
    /// Its closest approach; `None` when nothing feasible was found or the re-simulation failed.
    closest: Option<ClosestApproach>,
    /// Gate violation of the re-simulated path, m·s.
    gate_violation: f64,
    /// Failure kind of the re-simulation (`step_budget`, ...).
    failure: Option<&'static str>,
    /// The tolerances and the contact model the GA simulated with.
    screen_rtol: f64,
    screen_atol: f64,
    screen_contact_model: ContactModel,
}

impl Verification {
    /// The re-simulation succeeded and touched no gate.
    fn ok(&self) -> bool {
        self.closest.is_some() && self.gate_violation == 0.0
    }
}

/// Re-simulate the best point with `score` (the scenario at its own tolerances and contact
/// model) and without the run's cancel flag, so an interrupted run still reports a verified
/// point. Nothing is simulated when nothing feasible was found.
fn verify(
    ga: &GaResult,
    screen: &Scenario,
    score: impl FnOnce(&[f64]) -> std::result::Result<(ClosestApproach, f64), &'static str>,
) -> Verification {
    let mut v = Verification {
        screen_rtol: screen.sim.solver.rtol,
        screen_atol: screen.sim.solver.atol,
        screen_contact_model: screen.contact.model,
        ..Verification::default()
    };
    if ga.best_cost.is_some() {
        match score(&ga.best_x) {
            Ok((c, gate)) => {
                v.closest = Some(c);
                v.gate_violation = gate;
            }
            Err(kind) => v.failure = Some(kind),
        }
    }
    v
}

/// The Fig. 4a landscape for the scenario's target (see [`cost_map::cost_map`]).
pub fn cost_map(scenario: &Scenario, angles: &[f64], torques: &[f64]) -> Result<CostMap> {
    cost_map_with(
        scenario,
        angles,
        torques,
        DEFAULT_MAX_GRID_POINTS,
        &Control::default(),
    )
}

/// [`cost_map`] with a cap on the grid points (angles × torques, checked before anything is
/// allocated) and cancellation: when `control` is cancelled the map is returned with the cells
/// not computed marked as NaN and counted in `interrupted`; `control` counts finished cells.
pub fn cost_map_with(
    scenario: &Scenario,
    angles: &[f64],
    torques: &[f64],
    max_points: usize,
    control: &Control,
) -> Result<CostMap> {
    check_cap(
        "grid",
        angles.len().checked_mul(torques.len()),
        max_points,
        "--max-points (max_points=)",
    )?;
    let obj = objective(scenario, &PlanOptions::default())?;
    cost_map::cost_map(scenario, &obj, angles, torques, control)
}

/// `n` evenly spaced values from `lo` to `hi` inclusive (`n == 1`: the midpoint).
pub fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![0.5 * (lo + hi)],
        _ => (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect(),
    }
}
