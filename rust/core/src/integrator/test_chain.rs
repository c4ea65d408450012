//! Scenes shared by the steppers' unit tests.

use crate::dynamics::model::Model;
use crate::integrator::system::System;
use crate::params::{Chain, ContactLaw, MassModel, Obstacle, Torque};
use crate::stats::SolverStats;

/// `chain` among `obstacles` with the default contact law, no gravity and the constant base
/// torque `tau` (N·m).
pub fn model_of(chain: &Chain, obstacles: &[Obstacle], tau: f64) -> Model {
    Model::new(
        chain,
        obstacles,
        ContactLaw::default(),
        [0.0, 0.0],
        Torque::Constant(tau),
    )
    .unwrap()
}

/// A smooth, mildly stiff free chain: 4 rods, 16 cm and 12 g in all, joint damping
/// 2e-3 N·m·s/rad and stiffness 0.01 N·m/rad, 0.01 N·m at the base.
pub fn chain_model() -> Model {
    let chain = Chain::uniform(4, 0.16, 0.012, MassModel::Rod, 2e-3, 0.01).unwrap();
    model_of(&chain, &[], 0.01)
}

/// `chain_model`'s start: angles (rad) and rates (rad/s).
pub fn y0() -> Vec<f64> {
    vec![0.0, 0.3, 0.6, 0.9, 2.0, 1.0, 0.0, -1.0]
}

/// The system of `model` with no active contact and fresh counters.
pub fn system(model: &Model) -> System<'_> {
    System {
        model,
        active: Vec::new(),
        ws: model.workspace(),
        stats: SolverStats::default(),
    }
}
