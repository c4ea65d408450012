//! The scenario file (docs/scenario.md): its types here; parsing in `build`, every validation rule
//! in `validate` (the one validation module), the canonical TOML writer in `write`, resource caps
//! in `limits`.
//!
//! A scenario is a TOML document with the tables `[chain]` (required), `[start]`, `[torque]`,
//! `[contact]`, `[[obstacle]]`, `[sim]`, `[target]` and `[plan]`. Syntax errors, unknown keys and
//! wrong types are [`TrunkError::Parse`] errors whose message starts with the dotted key path
//! (`chain.link_masses[3]: invalid type: ...`); every semantic problem is a
//! [`TrunkError::InvalidInput`] naming the key path and the offending value.
//!
//! Decisions the schema leaves open:
//! - `chain.length` (or `chain.link_lengths`) has no default; `chain.links` may be omitted when
//!   `chain.link_lengths` is given (and must agree with it when both are).
//! - `torque.times`/`torque.values` with `kind = "constant"` (the default kind), or `torque.value`
//!   with `kind = "piecewise"`, are errors rather than silently ignored.
//! - `sim.output_dt` must not exceed `sim.duration`; a `target.window` must start before
//!   `sim.duration`.
//! - Integer settings must fit a TOML integer (≤ 2^63 − 1), so that every valid scenario can be
//!   written back; `chain.links` is at most [`MAX_LINKS`].
//! - With obstacles present, `plan.angle_bounds` must contain at least one straight-chain start
//!   angle that does not put the chain inside an obstacle (checked on a fine grid).

mod build;
pub mod limits;
mod locate;
mod raw;
mod validate;
mod write;

use crate::error::{Result, TrunkError};
use crate::params::{Chain, ContactLaw, ContactModel, MassModel, Obstacle, Sim, Start, Torque};
use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::params::SolverSettings;

pub use limits::MAX_LINKS;
pub use validate::contact_model_named;

/// Default total chain mass, kg (docs/defaults.md: about 3 g per link for the paper's 10 links).
pub const DEFAULT_MASS: f64 = 0.03;
/// Default joint damping, N·m·s/rad (docs/defaults.md).
pub const DEFAULT_DAMPING: f64 = 5e-3;
/// Default start angle of the straight chain, rad (−15°; docs/scenario.md).
pub const DEFAULT_START_ANGLE: f64 = -0.2618;
/// Default constant base torque, N·m (docs/scenario.md).
pub const DEFAULT_TORQUE: f64 = 0.085;

/// A complete, validated scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    pub chain: Chain,
    pub start: Start,
    pub torque: Torque,
    pub contact: ContactLaw,
    pub obstacles: Vec<Obstacle>,
    /// Planner role of each obstacle (same order as `obstacles`; missing entries are fixed).
    #[serde(default)]
    pub roles: Vec<ObstacleRole>,
    pub sim: Sim,
    pub target: Option<Target>,
    pub plan: PlanSettings,
    /// The mass model the chain's centre-of-mass fractions and inertias were built with.
    pub mass_model: MassModel,
}

/// What the planner may do with an obstacle (`[[obstacle]]` keys `movable` and `avoid`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ObstacleRole {
    /// The planner chooses its x, y and radius within `plan.position_bounds` and
    /// `plan.radius_bounds`; the file's values are ignored by the planner (they are what
    /// `simulate` uses).
    pub movable: bool,
    /// A gate: the chain must not touch it (a feasibility constraint of the planner).
    pub avoid: bool,
}

/// What the planner aims the tip at.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// Target tip position x, m.
    pub x: f64,
    /// Target tip position y, m.
    pub y: f64,
    /// Desired direction of the tip velocity (any non-zero length).
    pub velocity: Option<[f64; 2]>,
    /// Desired direction of the last link (any non-zero length).
    pub orientation: Option<[f64; 2]>,
    /// Time window `[t0, t1]`, s, in which the target is to be reached.
    pub window: Option<[f64; 2]>,
    /// Weight of each direction term, m per unit of `1 − cos(angle)` (default 0.05 m).
    #[serde(default)]
    pub direction_weight: Option<f64>,
}

/// Replacements for `[target]` keys (see [`Scenario::with_target`]); `None` keeps the file's.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TargetOverrides {
    /// Tip position, m.
    pub position: Option<[f64; 2]>,
    /// Desired direction of the tip velocity.
    pub velocity: Option<[f64; 2]>,
    /// Desired direction of the last link.
    pub orientation: Option<[f64; 2]>,
    /// Time window `[t0, t1]`, s.
    pub window: Option<[f64; 2]>,
    /// Weight of each direction term, m.
    pub direction_weight: Option<f64>,
}

/// Genetic-algorithm settings (defaults are the paper's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanSettings {
    pub population: usize,
    pub generations: usize,
    /// Stop after this many generations without an improvement larger than `stall_tolerance`.
    pub stall_generations: usize,
    pub stall_tolerance: f64,
    /// Individuals copied unchanged; `None` = ceil(0.05 × population).
    pub elite_count: Option<usize>,
    pub crossover_fraction: f64,
    pub seed: u64,
    /// Smallest admissible |tau|, N·m (the paper's |tau| > 0.02).
    pub min_abs_torque: f64,
    /// Torque bounds, N·m.
    pub torque_bounds: [f64; 2],
    /// Start-angle bounds, rad.
    pub angle_bounds: [f64; 2],
    /// Obstacle radius bounds for movable obstacles, m.
    pub radius_bounds: [f64; 2],
    /// `[[xmin, xmax], [ymin, ymax]]` for movable obstacle centres, m.
    pub position_bounds: [[f64; 2]; 2],
    /// Screening relative tolerance: the integrator `rtol` of the GA's simulations (`None`:
    /// `sim.rtol`). The reported best point is re-simulated at `[sim]`'s tolerances.
    #[serde(default)]
    pub rtol: Option<f64>,
    /// Screening absolute tolerance of the GA's simulations (`None`: `sim.atol`).
    #[serde(default)]
    pub atol: Option<f64>,
    /// Screening contact model: the contact model of the GA's simulations (`None`:
    /// `contact.model`). The reported best point is re-simulated with `[contact]`'s.
    #[serde(default)]
    pub contact_model: Option<ContactModel>,
    /// Screen by default: with `rtol` / `contact_model` absent, the GA's simulations run at
    /// [`DEFAULT_SCREEN_RTOL`] (or `sim.rtol`, if looser) with the rigid contact model (in a
    /// scene with gates: the scenario's model and tolerances). `false`: the GA simulates exactly as `[sim]`
    /// and `[contact]` say (the paper's setting). The reported plan is verified either way.
    #[serde(default = "default_true")]
    pub screen: bool,
    /// Good-enough stop, m: the GA stops once its best candidate, re-simulated with the
    /// scenario's own model and tolerances, has a cost ≤ `goal`. 0: only the paper's stall rule
    /// and the generation cap stop it.
    #[serde(default = "default_goal")]
    pub goal: f64,
    /// Local refinement near the goal (docs/planner.md, "Good-enough stop"): once the best cost
    /// is within 100 × `goal`, refine the best point by a gradient and a secant step. `None`
    /// (the default): on with a goal and a target without direction terms; `Some(false)`: the
    /// GA alone; `Some(true)`: on with a goal, also with direction terms. No effect without a
    /// goal.
    #[serde(default)]
    pub refine: Option<bool>,
}

fn default_true() -> bool {
    true
}

fn default_goal() -> f64 {
    DEFAULT_GOAL
}

/// Default screening relative tolerance of the GA's simulations (docs/planner.md, "Screening").
pub const DEFAULT_SCREEN_RTOL: f64 = 1e-4;
/// Default screening absolute tolerance of the GA's simulations (docs/planner.md, "Screening").
pub const DEFAULT_SCREEN_ATOL: f64 = 1e-6;
/// Default good-enough stop `plan.goal`, m (0.1 mm; docs/planner.md, "Good-enough stop").
pub const DEFAULT_GOAL: f64 = 1e-4;

// 3.1416 is the paper's bound, not an approximation of π.
#[allow(clippy::approx_constant)]
impl Default for PlanSettings {
    fn default() -> Self {
        PlanSettings {
            population: 50,
            generations: 500,
            stall_generations: 50,
            stall_tolerance: 1e-6,
            elite_count: None,
            crossover_fraction: 0.8,
            seed: 1,
            min_abs_torque: 0.02,
            torque_bounds: [-0.1, 0.1],
            angle_bounds: [-3.1416, 3.1416],
            radius_bounds: [0.005, 0.05],
            position_bounds: [[-0.4, 0.4], [-0.4, 0.4]],
            rtol: None,
            atol: None,
            contact_model: None,
            screen: true,
            goal: DEFAULT_GOAL,
            refine: None,
        }
    }
}

impl PlanSettings {
    /// Number of elite individuals: `elite_count`, or ceil(0.05 × population).
    pub fn elite(&self) -> usize {
        self.elite_count
            .unwrap_or_else(|| (0.05 * self.population as f64).ceil() as usize)
    }

    /// The integrator settings of the GA's (screening) simulations: `solver` (the scenario's
    /// `[sim]` settings) with `plan.rtol` / `plan.atol` in place of its tolerances when given;
    /// absent, with `screen` on, the rtol is [`DEFAULT_SCREEN_RTOL`] unless `[sim]`'s is looser,
    /// except in a scene with gates (`has_gates`), which keeps `[sim]`'s: there the screening
    /// keeps the penalty law too, and on `examples/movable_c.toml` rtol 1e-4 alone cost more CPU
    /// (33 s against 28 s) and led the GA to a plan whose verified cost is 8.1 mm (1.2 mm at the
    /// screening tolerance) against 1.15 mm without screening.
    ///
    /// The atol, absent, is [`DEFAULT_SCREEN_ATOL`] under the same rule (`[sim]`'s if looser):
    /// on the fresh two-obstacle scene it took 15 % less CPU over five GA seeds than `[sim]`'s
    /// 1e-7, with the screening error unchanged (90th percentile 0.014 mm against 0.017 mm, on
    /// 150 random motions; on the Fig. 4 scene 0.014 mm against 0.021 mm).
    pub fn screening_solver(&self, solver: &SolverSettings, has_gates: bool) -> SolverSettings {
        let on = self.screen && !has_gates;
        let (default_rtol, default_atol) = if on {
            (
                solver.rtol.max(DEFAULT_SCREEN_RTOL),
                solver.atol.max(DEFAULT_SCREEN_ATOL),
            )
        } else {
            (solver.rtol, solver.atol)
        };
        SolverSettings {
            rtol: self.rtol.unwrap_or(default_rtol),
            atol: self.atol.unwrap_or(default_atol),
            ..*solver
        }
    }

    /// True when the GA's simulations differ from the scenario's (other tolerances or another
    /// contact model).
    pub fn screens(&self, solver: &SolverSettings, contact: &ContactLaw, has_gates: bool) -> bool {
        self.screening_solver(solver, has_gates) != *solver
            || self.screening_contact(contact, has_gates) != *contact
    }

    /// The contact law of the GA's (screening) simulations: `contact` (the scenario's
    /// `[contact]`) with `plan.contact_model` in place of its model when given; absent, with
    /// `screen` on, the rigid model, except in a scene with gates (`has_gates`), where the
    /// scenario's model is kept: a rigid chain stops on a gate's surface, so the gate's
    /// penetration measure would not see the touch. The rigid model ignores k and c, so they are
    /// kept for a penalty screening of a rigid scenario.
    pub fn screening_contact(&self, contact: &ContactLaw, has_gates: bool) -> ContactLaw {
        let default_model = if self.screen && !has_gates {
            ContactModel::Rigid
        } else {
            contact.model
        };
        ContactLaw {
            model: self.contact_model.unwrap_or(default_model),
            ..*contact
        }
    }
}

impl Scenario {
    /// Parse and validate a scenario from TOML text; `source_name` (a file name, or e.g.
    /// `"<string>"`) is quoted in parse errors.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Scenario> {
        let raw: raw::RawScenario =
            toml::from_str(text).map_err(|e| build::parse_error(text, source_name, &e))?;
        build::build(raw)
    }

    /// Read, parse and validate a scenario file.
    pub fn from_path(path: &Path) -> Result<Scenario> {
        let text = limits::read_text_input(path)?;
        Scenario::from_toml_str(&text, &path.display().to_string())
    }

    /// The role of obstacle `i` (fixed when not given).
    pub fn role(&self, i: usize) -> ObstacleRole {
        self.roles.get(i).copied().unwrap_or_default()
    }

    /// A validated copy with `[target]` keys replaced (the CLIs' and the Python `replace`'s
    /// target options). A position creates the target if the scenario has none; the other
    /// keys need a target (errors name `target`).
    pub fn with_target(&self, o: &TargetOverrides) -> Result<Scenario> {
        let mut s = self.clone();
        let mut t = match (s.target, o.position) {
            (_, Some([x, y])) => Target {
                x,
                y,
                ..s.target.unwrap_or(Target {
                    x,
                    y,
                    velocity: None,
                    orientation: None,
                    window: None,
                    direction_weight: None,
                })
            },
            (Some(t), None) => t,
            (None, None) if *o == TargetOverrides::default() => return Ok(s),
            (None, None) => {
                return Err(TrunkError::invalid(
                    "target",
                    "missing",
                    "target options need a [target] table or a target position",
                ))
            }
        };
        if o.velocity.is_some() {
            t.velocity = o.velocity;
        }
        if o.orientation.is_some() {
            t.orientation = o.orientation;
        }
        if o.window.is_some() {
            t.window = o.window;
        }
        if o.direction_weight.is_some() {
            t.direction_weight = o.direction_weight;
        }
        s.target = Some(t);
        s.validate()?;
        Ok(s)
    }

    /// Number of links N.
    pub fn n(&self) -> usize {
        self.chain.n()
    }
}

#[cfg(test)]
mod tests;
