//! The planner's cost as a function of a batch of points, for optimizers other than the GA
//! (SciPy, CMA-ES, pymoo, ...) and for evaluating a GA generation elsewhere (Dask).
//!
//! [`CostFunction`] holds one problem of either kind with the run's settings (screening
//! included) and scores many points at once on rayon's pool: constraints first, and a
//! simulation only for a feasible point, exactly as the GA assesses its individuals, so a
//! point's score here is bit-identical to the GA's.

use rayon::prelude::*;

use crate::batch::Control;
use crate::error::Result;
use crate::ga::Problem;
use crate::scenario::{PlanSettings, Scenario};

use super::problems::{Obstacles, PlanningProblem, TorqueAngle, Variables};
use super::{effective_settings, objective, screening_scenarios, Objective, PlanKind, PlanOptions};

/// How one point scored.
#[derive(Debug, Clone, PartialEq)]
pub struct PointScore {
    /// Cost, m, when the point was simulated successfully (also when it touched a gate, which
    /// makes it infeasible); `None` when it was not simulated or its simulation failed.
    pub cost: Option<f64>,
    /// Constraint violation (m for a layout or torque band, m·s for a gate touch); 0 when
    /// feasible, [`crate::ga::FAILED_VIOLATION`] when the simulation failed.
    pub violation: f64,
    /// Whether it was simulated (infeasible layouts and starts are not).
    pub simulated: bool,
    /// The failure kind when the simulation failed (`step_budget`, ...).
    pub failure: Option<&'static str>,
}

impl PointScore {
    /// Feasible: simulated, no constraint violated.
    pub fn feasible(&self) -> bool {
        self.cost.is_some() && self.violation == 0.0
    }
}

/// One planning problem (either kind) with the run's settings, ready to score points.
#[derive(Debug, Clone)]
pub struct CostFunction {
    pub kind: PlanKind,
    /// The scenario with the run's `[plan]` (the verification's `[sim]` and `[contact]`).
    pub scenario: Scenario,
    /// Its copy with the screening tolerances and contact model (the GA's).
    pub screen: Scenario,
    pub objective: Objective,
    pub settings: PlanSettings,
}

impl CostFunction {
    /// The problem `options.kind` of `scenario` with `options` applied and validated as
    /// [`super::plan`] validates them.
    pub fn new(scenario: &Scenario, options: &PlanOptions) -> Result<Self> {
        let kind = options.kind;
        match kind {
            PlanKind::TorqueAngle => TorqueAngle::check(&super::Roles::of(scenario, false))?,
            PlanKind::Obstacles => Obstacles::check(&super::Roles::of(scenario, true))?,
        }
        // No run here, so no budget to cap.
        let options = PlanOptions {
            max_evaluations: Some(usize::MAX),
            ..options.clone()
        };
        let settings = effective_settings(&scenario.plan, &options)?;
        let objective = objective(scenario, &options)?;
        let (sc, screen) = screening_scenarios(scenario, &settings);
        Ok(CostFunction {
            kind,
            scenario: sc,
            screen,
            objective,
            settings,
        })
    }

    /// Run `f` on the problem, built on the screening scenario (`verified = false`, the GA's
    /// cost) or on the scenario's own model and tolerances (`verified = true`).
    fn with<T>(&self, verified: bool, f: impl FnOnce(&dyn ScoredProblem) -> T) -> T {
        let sc = if verified {
            &self.scenario
        } else {
            &self.screen
        };
        match self.kind {
            PlanKind::TorqueAngle => f(&PlanningProblem::<TorqueAngle>::new(
                sc,
                self.objective.clone(),
            )),
            PlanKind::Obstacles => f(&PlanningProblem::<Obstacles>::new(
                sc,
                self.objective.clone(),
            )),
        }
    }

    /// Variable names, in order.
    pub fn names(&self) -> Vec<String> {
        self.with(false, |p| p.names())
    }

    /// Lower and upper bounds of each variable.
    pub fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        self.with(false, |p| p.bounds())
    }

    /// The GA's repair of a point, then a clamp into the bounds: what the GA does to every
    /// child before assessing it (the torque mirrored out of the band `|τ| < min_abs_torque`).
    pub fn repair(&self, x: &mut [f64]) {
        let (lo, hi) = self.bounds();
        self.with(false, |p| p.repair(x));
        for (v, (l, h)) in x.iter_mut().zip(lo.iter().zip(&hi)) {
            *v = v.clamp(*l, *h);
        }
    }

    /// Constraint violation of a point before simulation (0: feasible so far).
    pub fn violation(&self, x: &[f64]) -> f64 {
        self.with(false, |p| p.constraint_violation(x))
    }

    /// Score `xs` in parallel, in order: each point's constraints, and when they hold its
    /// simulation (screening settings, or the scenario's own with `verified`). `control` stops
    /// outstanding simulations (they report the failure kind `interrupted`).
    pub fn score(&self, xs: &[Vec<f64>], verified: bool, control: &Control) -> Vec<PointScore> {
        self.with(verified, |p| {
            xs.par_iter().map(|x| score_point(p, x, control)).collect()
        })
    }
}

/// A planning problem that can score a point with its gate violation.
trait ScoredProblem: Problem {
    fn names(&self) -> Vec<String>;
    fn scored(&self, x: &[f64], control: &Control)
        -> std::result::Result<(f64, f64), &'static str>;
}

impl<V: Variables> ScoredProblem for PlanningProblem<'_, V> {
    fn names(&self) -> Vec<String> {
        PlanningProblem::names(self)
    }
    fn scored(
        &self,
        x: &[f64],
        control: &Control,
    ) -> std::result::Result<(f64, f64), &'static str> {
        self.score_in(self.scenario, x, control)
            .map(|(c, g)| (c.cost, g))
    }
}

fn score_point(p: &dyn ScoredProblem, x: &[f64], control: &Control) -> PointScore {
    let v = p.constraint_violation(x);
    let v = if v.is_finite() {
        v
    } else {
        crate::ga::FAILED_VIOLATION
    };
    if v > 0.0 {
        return PointScore {
            cost: None,
            violation: v,
            simulated: false,
            failure: None,
        };
    }
    match p.scored(x, control) {
        Ok((cost, gate)) if gate > 0.0 => PointScore {
            cost: Some(cost),
            violation: gate,
            simulated: true,
            failure: None,
        },
        Ok((cost, _)) => PointScore {
            cost: Some(cost),
            violation: 0.0,
            simulated: true,
            failure: None,
        },
        Err(kind) => PointScore {
            cost: None,
            violation: crate::ga::FAILED_VIOLATION,
            simulated: kind != "interrupted",
            failure: Some(kind),
        },
    }
}
