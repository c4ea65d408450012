//! The canonical TOML writer: every setting written out, re-parsable to an equal scenario.

use super::raw::{
    Friction, Num, RawChain, RawContact, RawObstacle, RawPlan, RawScenario, RawSim, RawStart,
    RawTarget, RawTorque, TorqueKind, Two,
};
use super::Scenario;
use crate::params::Torque;

pub(super) fn to_i64(v: u64) -> i64 {
    i64::try_from(v).unwrap_or(i64::MAX)
}

/// Scalar if all values are equal, else the list.
pub(super) fn num_of(v: &[f64]) -> Num {
    match v.first() {
        Some(&first) if v.iter().all(|&x| x == first) => Num::One(first),
        _ => Num::Many(v.to_vec()),
    }
}

/// The total `t` such that `t / n` reproduces every (equal) value exactly, if there is one (so a
/// uniform chain is written as `length = 0.4`, not as a list).
pub(super) fn uniform_total(v: &[f64]) -> Option<f64> {
    let first = *v.first()?;
    if !v.iter().all(|&x| x == first) {
        return None;
    }
    let n = v.len() as f64;
    let sum: f64 = v.iter().sum();
    [first * n, sum]
        .into_iter()
        .find(|&t| t.is_finite() && t / n == first)
}

impl Scenario {
    /// The canonical TOML form: every setting written out, re-parsable to an equal scenario.
    pub fn to_toml_string(&self) -> String {
        let raw = self.to_raw();
        match toml::to_string(&raw) {
            Ok(s) => s,
            // Not reachable with the types used (floats, i64, strings, arrays, tables); kept
            // panic-free for the Python layer. The result fails to parse, visibly.
            Err(e) => format!("# cannot write scenario as TOML: {e}\n"),
        }
    }

    fn to_raw(&self) -> RawScenario {
        let ch = &self.chain;
        let (length, link_lengths) = match uniform_total(&ch.lengths) {
            Some(t) => (Some(t), None),
            None => (None, Some(ch.lengths.clone())),
        };
        let (mass, link_masses) = match uniform_total(&ch.masses) {
            Some(t) => (Some(t), None),
            None => (None, Some(ch.masses.clone())),
        };
        let chain = RawChain {
            links: Some(to_i64(ch.n() as u64)),
            length,
            link_lengths,
            mass,
            link_masses,
            mass_model: Some(self.mass_model),
            damping: Some(num_of(&ch.damping)),
            stiffness: Some(num_of(&ch.stiffness)),
            rest_angles: Some(num_of(&ch.rest_angles)),
            thickness: Some(ch.thickness),
        };
        let (angle, angles) = match num_of(&self.start.angles) {
            Num::One(a) => (Some(a), None),
            Num::Many(v) => (None, Some(v)),
        };
        let rates = self
            .start
            .rates
            .iter()
            .any(|&r| r != 0.0)
            .then(|| self.start.rates.clone());
        let torque = match &self.torque {
            Torque::Constant(v) => RawTorque {
                kind: Some(TorqueKind::Constant),
                value: Some(*v),
                ..RawTorque::default()
            },
            Torque::Piecewise { times, values } => RawTorque {
                kind: Some(TorqueKind::Piecewise),
                times: Some(times.clone()),
                values: Some(values.clone()),
                ..RawTorque::default()
            },
        };
        let sim = &self.sim;
        let p = &self.plan;
        RawScenario {
            chain,
            start: Some(RawStart {
                angle,
                angles,
                rates,
            }),
            torque: Some(torque),
            contact: Some(RawContact {
                stiffness: Some(self.contact.stiffness),
                damping: Some(self.contact.damping),
                friction: Some(Friction(self.contact.friction)),
                model: self.contact.rigid().then_some(self.contact.model),
                slip_cap: (self.contact.slip_cap != crate::params::ContactLaw::default().slip_cap)
                    .then_some(self.contact.slip_cap),
            }),
            obstacle: self
                .obstacles
                .iter()
                .enumerate()
                .map(|(i, o)| {
                    let role = self.role(i);
                    RawObstacle {
                        x: o.x,
                        y: o.y,
                        radius: o.radius,
                        movable: role.movable.then_some(true),
                        avoid: role.avoid.then_some(true),
                    }
                })
                .collect(),
            sim: Some(RawSim {
                duration: Some(sim.duration),
                output_dt: Some(sim.output_dt),
                gravity: Some(Two(sim.gravity)),
                rtol: Some(sim.solver.rtol),
                atol: Some(sim.solver.atol),
                max_step: Some(sim.solver.max_step),
                max_steps: Some(to_i64(sim.solver.max_steps as u64)),
                method: Some(sim.solver.method),
            }),
            target: self.target.map(|t| RawTarget {
                x: t.x,
                y: t.y,
                velocity: t.velocity.map(Two),
                orientation: t.orientation.map(Two),
                window: t.window.map(Two),
                direction_weight: t.direction_weight,
            }),
            plan: Some(RawPlan {
                population: Some(to_i64(p.population as u64)),
                generations: Some(to_i64(p.generations as u64)),
                stall_generations: Some(to_i64(p.stall_generations as u64)),
                stall_tolerance: Some(p.stall_tolerance),
                elite_count: p.elite_count.map(|e| to_i64(e as u64)),
                crossover_fraction: Some(p.crossover_fraction),
                seed: Some(to_i64(p.seed)),
                min_abs_torque: Some(p.min_abs_torque),
                torque_bounds: Some(Two(p.torque_bounds)),
                angle_bounds: Some(Two(p.angle_bounds)),
                radius_bounds: Some(Two(p.radius_bounds)),
                position_bounds: Some(Two(p.position_bounds.map(Two))),
                // Absent stays absent: "use [sim]'s" must survive a later change of [sim].
                rtol: p.rtol,
                atol: p.atol,
                contact_model: p.contact_model,
                screen: Some(p.screen),
                goal: Some(p.goal),
                // Absent stays absent: "by the target" must survive a later change of [target].
                refine: p.refine,
            }),
        }
    }
}
