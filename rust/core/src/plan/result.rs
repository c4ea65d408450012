//! What a planning run returns (docs/model.md, "Output formats"), serialisable to JSON and
//! back, and its summary in words (the one both command-line tools print).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::ga::{GaSettings, HistoryEntry, StopReason};
use crate::params::ContactModel;
use crate::scenario::{PlanSettings, Scenario, Target};

use super::cost::ClosestApproach;
use super::roles::PlacedObstacle;

/// Which problem was solved.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanKind {
    /// Constant torque and start angle, fixed obstacles (paper §4.1).
    #[default]
    TorqueAngle,
    /// Obstacle positions and radii, fixed torque and start (paper §4.3).
    Obstacles,
}

/// One named decision variable of the solution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Variable {
    pub name: String,
    pub value: f64,
    pub lower: f64,
    pub upper: f64,
}

/// The outcome of [`super::plan`]. Bit-identical for a given
/// scenario, options and seed whatever the number of threads, so it holds no timings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanResult {
    pub kind: PlanKind,
    /// The decision variables of the best point, in the GA's order.
    pub variables: Vec<Variable>,
    /// Planned constant base torque, N·m (torque/angle planning).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torque: Option<f64>,
    /// Planned straight start angle, rad (torque/angle planning).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angle: Option<f64>,
    /// The obstacle layout of the plan, every obstacle in file order with its role flags
    /// (obstacle planning, and torque/angle planning with movable obstacles).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub obstacles: Option<Vec<PlacedObstacle>>,
    /// Whether the best point satisfies every constraint and simulated successfully.
    pub feasible: bool,
    /// Its cost (Eq. 7, plus direction terms when the target has them), m, verified: from
    /// re-simulating the point at the scenario's `[sim]` tolerances. `None` if nothing
    /// feasible was found or the re-simulation failed (`verify_failure`).
    pub cost: Option<f64>,
    /// The GA's own cost of the best point, m: from its simulation at the screening tolerances
    /// (`screen_rtol`, `screen_atol`); equal to `cost` when those are `[sim]`'s.
    #[serde(default)]
    pub screen_cost: Option<f64>,
    /// Relative tolerance of the GA's simulations (`plan.rtol`, else `sim.rtol`).
    #[serde(default = "unknown", deserialize_with = "null_as_unknown")]
    pub screen_rtol: f64,
    /// Absolute tolerance of the GA's simulations (`plan.atol`, else `sim.atol`).
    #[serde(default = "unknown", deserialize_with = "null_as_unknown")]
    pub screen_atol: f64,
    /// Contact model of the GA's simulations (`plan.contact_model`, else `contact.model`); the
    /// verification (`cost`, `closest`) always uses the scenario's `contact.model`.
    #[serde(default)]
    pub screen_contact_model: ContactModel,
    /// Why the re-simulation at the scenario's tolerances failed (a failure kind such as
    /// `step_budget`), when it did; the plan is then reported infeasible.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[serde(default)]
    pub verify_failure: Option<String>,
    /// Its constraint violation (0 when feasible; includes the verified gate violation).
    #[serde(default)]
    pub violation: f64,
    /// Closest approach of the best point (time, tip, distance), from re-simulating it at the
    /// scenario's `[sim]` tolerances.
    pub closest: Option<ClosestApproach>,
    /// The target aimed at.
    pub target: Target,
    /// Weight of each direction term, m (used only when the target has directions).
    #[serde(default)]
    pub direction_weight: f64,
    /// Generations run after the initial population.
    pub generations: usize,
    /// Simulations run by the GA (infeasible points are never simulated).
    pub evaluations: usize,
    /// Of those, failed ones.
    pub failed_evaluations: usize,
    /// Re-simulations of a best point with the scenario's own model and tolerances by the
    /// good-enough stop (`plan.goal`); not counted in `evaluations`.
    #[serde(default)]
    pub verifications: usize,
    /// Of `evaluations`, the simulations of the local refinement that the good-enough stop
    /// runs near the goal (docs/planner.md).
    #[serde(default)]
    pub refinements: usize,
    /// Failed simulations by kind (`step_budget`, `diverged`, `chattering`, ...).
    #[serde(default)]
    pub failures: BTreeMap<String, usize>,
    pub stop_reason: StopReason,
    /// Why it stopped, in words ([`PlanResult::stop_explanation`]).
    #[serde(default)]
    pub stop_detail: String,
    pub seed: u64,
    /// The scenario's `[plan]` settings with the run's overrides applied.
    pub settings: PlanSettings,
    /// The GA settings they map to (elite count resolved).
    pub ga_settings: GaSettings,
    /// Per generation (generation 0 first): best cost so far and mean feasible cost.
    pub history: Vec<HistoryEntry>,
    /// Version of trunkrs-core that produced it.
    pub version: String,
}

/// A tolerance a plan file written before screening existed does not record (NaN).
fn unknown() -> f64 {
    f64::NAN
}

/// JSON writes NaN as `null`; read it back as NaN.
fn null_as_unknown<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

impl PlanResult {
    /// Pretty JSON text.
    pub fn to_json_pretty(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// Why the run stopped, in words, e.g. `goal: the verified cost 0.061 mm is within the
    /// goal 0.1 mm (plan.goal)`.
    pub fn stop_explanation(&self) -> String {
        let mm = |v: f64| format!("{:.3} mm", v * 1e3);
        let s = &self.settings;
        match self.stop_reason {
            StopReason::Goal => format!(
                "goal: the best plan, verified with the scenario's own model and tolerances, \
                 has cost {} <= the goal {} (plan.goal)",
                self.cost.map_or_else(|| "?".into(), mm),
                mm(s.goal)
            ),
            StopReason::Stall => format!(
                "stall: {} generations without an improvement of the GA's best cost by more \
                 than {:e} m (plan.stall_generations){}",
                s.stall_generations,
                s.stall_tolerance,
                if s.goal > 0.0 {
                    format!("; the goal {} was not reached", mm(s.goal))
                } else {
                    String::new()
                }
            ),
            StopReason::Generations => format!(
                "generations: the cap of {} generations (plan.generations){}",
                s.generations,
                if s.goal > 0.0 {
                    format!("; the goal {} was not reached", mm(s.goal))
                } else {
                    String::new()
                }
            ),
            StopReason::TargetReached => "target_reached: the GA's cost reached target_cost".into(),
            StopReason::Observer => "observer: the progress callback asked to stop".into(),
            StopReason::Interrupted => {
                "interrupted: the best plan of the completed generations".into()
            }
        }
    }

    /// Minimum tip–target distance of the plan, m (None when nothing feasible was found).
    pub fn distance(&self) -> Option<f64> {
        self.closest.map(|c| c.distance)
    }

    /// The result from its JSON text (as [`Self::to_json_pretty`] writes it; other keys, such
    /// as a run's `wall_time_s`, are ignored).
    pub fn from_json(text: &str) -> std::result::Result<Self, serde_json::Error> {
        serde_json::from_str(text)
    }

    /// The summary in words: stop reason, variables, layout, closest approach, screening and
    /// counts. `scenario` is the one planned for (its `[sim]` tolerances and `[contact]` model
    /// are the verification's); without it (a result read from a file), the screening line shows
    /// when the screening cost differs from the verified one. `wall_s` is the run's wall time, s.
    pub fn summary(&self, scenario: Option<&Scenario>, wall_s: f64) -> String {
        let mut lines = vec![format!("stop reason: {}", self.stop_text())];
        lines.extend(self.variables.iter().map(|v| {
            format!(
                "{:<20} = {:.6}   (bounds [{}, {}])",
                v.name, v.value, v.lower, v.upper
            )
        }));
        lines.extend(self.obstacle_lines());
        lines.extend(self.closest_lines());
        if let Some(kind) = &self.verify_failure {
            lines.push(format!(
                "the best screened point failed its re-simulation at the scenario's tolerances \
                 ({kind})"
            ));
        }
        lines.extend(self.screening_line(scenario));
        let refined = if self.refinements > 0 {
            format!(", {} of them refining the best", self.refinements)
        } else {
            String::new()
        };
        lines.push(format!(
            "{} generations, {} simulations ({} failed{refined}), seed {}, {wall_s:.2} s wall",
            self.generations, self.evaluations, self.failed_evaluations, self.seed
        ));
        lines.join("\n")
    }

    /// The stop detail, or the explanation when it is empty.
    fn stop_text(&self) -> String {
        if self.stop_detail.is_empty() {
            self.stop_explanation()
        } else {
            self.stop_detail.clone()
        }
    }

    /// One line per obstacle of the layout, with its role.
    fn obstacle_lines(&self) -> Vec<String> {
        let role = |o: &PlacedObstacle| match (o.movable, o.avoid) {
            (true, _) => "placed",
            (false, true) => "gate",
            _ => "fixed",
        };
        self.obstacles
            .iter()
            .flatten()
            .enumerate()
            .map(|(i, o)| {
                format!(
                    "obstacle[{i}] ({}): x {:.4} m, y {:.4} m, radius {:.4} m",
                    role(o),
                    o.x,
                    o.y,
                    o.radius
                )
            })
            .collect()
    }

    /// The closest approach and its direction errors, or that nothing feasible was found.
    fn closest_lines(&self) -> Vec<String> {
        let Some(c) = self.closest else {
            return vec![format!(
                "no feasible plan found (violation {:.3e})",
                self.violation
            )];
        };
        let mut lines = vec![format!(
            "closest approach: {:.3} mm at t = {:.4} s, tip ({:.4}, {:.4}) m; cost {:.6} m",
            c.distance * 1e3,
            c.t,
            c.tip[0],
            c.tip[1],
            c.cost
        )];
        if let Some(a) = c.velocity_angle {
            lines.push(format!(
                "velocity direction error: {:.2} deg",
                a.to_degrees()
            ));
        }
        if let Some(a) = c.orientation_angle {
            lines.push(format!("orientation error: {:.2} deg", a.to_degrees()));
        }
        lines
    }

    /// The GA's own cost, when it simulated otherwise than the verification.
    fn screening_line(&self, scenario: Option<&Scenario>) -> Option<String> {
        let c = self.screen_cost?;
        let screened = match scenario {
            Some(sc) => {
                (
                    self.screen_rtol,
                    self.screen_atol,
                    self.screen_contact_model,
                ) != (sc.sim.solver.rtol, sc.sim.solver.atol, sc.contact.model)
            }
            None => self.cost != Some(c),
        };
        let verified = scenario.map_or_else(String::new, |sc| {
            format!(", {} contact", model_name(sc.contact.model))
        });
        screened.then(|| {
            format!(
                "screening cost {c:.6} m (GA simulations at rtol {:e}, atol {:e}, {} contact; \
                 the closest approach above is re-simulated at [sim]'s tolerances{verified})",
                self.screen_rtol,
                self.screen_atol,
                model_name(self.screen_contact_model)
            )
        })
    }
}

/// A contact model as the scenario file spells it.
fn model_name(m: ContactModel) -> &'static str {
    match m {
        ContactModel::Penalty => "penalty",
        ContactModel::Rigid => "rigid",
    }
}
