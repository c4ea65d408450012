//! Many simulations of one scenario with different base torques, start angles or obstacle layouts,
//! run in parallel with rayon. Each result is independent: one failing simulation never affects
//! the others, and the output order is the input order whatever the thread count.

use crate::error::Result;
use crate::model::Model;
use crate::params::{Obstacle, Start, Torque};
use crate::scenario::Scenario;
use crate::simulate::simulate;
use crate::trajectory::Trajectory;
use rayon::prelude::*;

/// One variation of a base scenario; `None` keeps the scenario's value.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Variant {
    /// Constant base torque, N·m.
    pub torque: Option<f64>,
    /// Straight start at this absolute angle, rad.
    pub angle: Option<f64>,
    /// Obstacle layout replacing the scenario's.
    pub obstacles: Option<Vec<Obstacle>>,
}

/// Build the model and start state of `scenario` modified by `variant`.
pub fn prepare(scenario: &Scenario, variant: &Variant) -> Result<(Model, Start)> {
    let torque = variant
        .torque
        .map_or_else(|| scenario.torque.clone(), Torque::Constant);
    let obstacles = variant.obstacles.as_deref().unwrap_or(&scenario.obstacles);
    let model = Model::new(
        &scenario.chain,
        obstacles,
        scenario.contact,
        scenario.sim.gravity,
        torque,
    )?;
    let start = match variant.angle {
        Some(a) => Start::straight(scenario.n(), a),
        None => scenario.start.clone(),
    };
    Ok((model, start))
}

/// Simulate `scenario` modified by `variant`.
pub fn simulate_variant(scenario: &Scenario, variant: &Variant) -> Result<Trajectory> {
    let (model, start) = prepare(scenario, variant)?;
    simulate(&model, &start, &scenario.sim)
}

/// Simulate every variant in parallel (rayon's current pool).
pub fn simulate_batch(scenario: &Scenario, variants: &[Variant]) -> Vec<Result<Trajectory>> {
    variants
        .par_iter()
        .map(|v| simulate_variant(scenario, v))
        .collect()
}
