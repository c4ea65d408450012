//! Many simulations of one scenario with different base torques, start angles or obstacle layouts,
//! run in parallel with rayon. Each result is independent: one failing simulation never affects
//! the others, and the output order is the input order whatever the thread count.
//!
//! Every variant goes through the scenario's one validation path ([`Variant::apply`] builds the
//! modified scenario and calls [`Scenario::validate`]), so an override can never do what the
//! scenario file may not (e.g. start the chain inside an obstacle).
//!
//! Long runs take a [`Control`]: a cancel flag checked at every output sample of every
//! simulation (a sample is far less than 50 ms of work) and a counter of finished simulations
//! for progress reports.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use crate::dynamics::model::Model;
use crate::error::{Result, TrunkError};
use crate::integrator::simulate::simulate_cancellable;
use crate::params::{Obstacle, Start, Torque};
use crate::scenario::Scenario;
use crate::trajectory::Trajectory;
use rayon::prelude::*;

/// Cancellation flag and progress counter shared between a long run and whoever watches it
/// (a signal handler, the Python layer's polling loop). Cloning shares the same flag.
#[derive(Debug, Clone, Default)]
pub struct Control {
    cancelled: Arc<AtomicBool>,
    done: Arc<AtomicUsize>,
}

impl Control {
    /// A fresh, not cancelled control.
    pub fn new() -> Self {
        Self::default()
    }

    /// Ask the run to stop as soon as possible.
    pub fn cancel(&self) {
        self.cancelled.store(true, Ordering::SeqCst);
    }

    /// Whether [`Control::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }

    /// Count one finished work item (simulation).
    pub fn tick(&self) {
        self.done.fetch_add(1, Ordering::Relaxed);
    }

    /// Work items finished so far.
    pub fn done(&self) -> usize {
        self.done.load(Ordering::Relaxed)
    }
}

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

impl Variant {
    /// The scenario with this variant's overrides, validated like a scenario file (errors name
    /// the scenario key, e.g. `start.angle` for a start pose inside an obstacle).
    pub fn apply(&self, scenario: &Scenario) -> Result<Scenario> {
        let mut s = scenario.clone();
        if let Some(t) = self.torque {
            s.torque = Torque::Constant(t);
        }
        if let Some(a) = self.angle {
            s.start = Start::straight(s.n(), a);
        }
        if let Some(o) = &self.obstacles {
            s.obstacles = o.clone();
        }
        s.validate()?;
        Ok(s)
    }
}

/// Build the model and start state of `scenario` modified by `variant`, without validating the
/// combination. Only for callers that enforce the start-pose rule themselves (the planner's
/// constraints); everything else uses [`Variant::apply`].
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

/// Simulate a validated scenario. When `control` is cancelled during the run the trajectory
/// ends at the last output sample reached (check [`Control::is_cancelled`] to tell a cancelled
/// run from a finished one).
// Out of line: the instruction counts in docs/integrator.md are taken with callgrind's
// `--toggle-collect='*simulate_scenario*'` on the `method_probe` example, which calls this.
#[inline(never)]
pub fn simulate_scenario(scenario: &Scenario, control: &Control) -> Result<Trajectory> {
    simulate_until(scenario, &|| control.is_cancelled())
}

/// [`simulate_scenario`] that stops when `cancelled()` returns true; it is asked before every
/// integrator step and at every output sample (the Python binding polls for Ctrl-C in it).
pub fn simulate_until(scenario: &Scenario, cancelled: &dyn Fn() -> bool) -> Result<Trajectory> {
    let (model, start) = prepare(scenario, &Variant::default())?;
    let mut observer = |_t: f64, _tip: [f64; 2]| !cancelled();
    simulate_cancellable(&model, &start, &scenario.sim, &mut observer, cancelled)
        .map_err(|e| e.with_friction(scenario.contact.friction))
}

/// Simulate `scenario` modified by `variant` (validated first).
pub fn simulate_variant(scenario: &Scenario, variant: &Variant) -> Result<Trajectory> {
    simulate_scenario(&variant.apply(scenario)?, &Control::default())
}

/// Validate every variant (sequentially, before any simulation); errors carry the item index.
pub fn prepare_batch(scenario: &Scenario, variants: &[Variant]) -> Vec<Result<Scenario>> {
    variants
        .iter()
        .enumerate()
        .map(|(i, v)| v.apply(scenario).map_err(|e| e.at_item(i)))
        .collect()
}

/// Simulate prepared items in parallel (rayon's current pool). Invalid items keep their error;
/// items not finished when `control` is cancelled are [`TrunkError::Interrupted`].
pub fn simulate_prepared(items: &[Result<Scenario>], control: &Control) -> Vec<Result<Trajectory>> {
    items
        .par_iter()
        .map(|item| {
            let r = match item {
                Err(e) => Err(e.clone()),
                Ok(_) if control.is_cancelled() => Err(TrunkError::Interrupted),
                Ok(sc) => match simulate_scenario(sc, control) {
                    Ok(t) if control.is_cancelled() && !reached_end(&t, sc) => {
                        Err(TrunkError::Interrupted)
                    }
                    r => r,
                },
            };
            control.tick();
            r
        })
        .collect()
}

/// Whether `traj` got to its last output sample (it was not cut short by a cancel).
fn reached_end(traj: &Trajectory, scenario: &Scenario) -> bool {
    traj.t
        .last()
        .is_some_and(|&t| t + scenario.sim.output_dt > scenario.sim.duration)
}

/// Simulate every variant in parallel (rayon's current pool).
pub fn simulate_batch(scenario: &Scenario, variants: &[Variant]) -> Vec<Result<Trajectory>> {
    simulate_prepared(&prepare_batch(scenario, variants), &Control::default())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = "[chain]\nlinks = 3\nlength = 0.3\n[start]\nangle = 0.0\n\
                         [[obstacle]]\nx = 0.0\ny = 0.15\nradius = 0.03\n\
                         [sim]\nduration = 0.02\noutput_dt = 0.01\n";

    fn key(e: &TrunkError) -> &str {
        match e {
            TrunkError::InvalidInput { key, .. } => key,
            _ => panic!("not an input error: {e}"),
        }
    }

    #[test]
    fn every_override_is_validated_like_the_file() {
        let sc = Scenario::from_toml_str(SCENE, "t").unwrap();
        // Straight up at pi/2 runs through the obstacle at (0, 0.15).
        let inside = Variant {
            angle: Some(std::f64::consts::FRAC_PI_2),
            ..Variant::default()
        };
        let e = simulate_variant(&sc, &inside).unwrap_err();
        assert_eq!(key(&e), "start.angle");
        let over_start = Variant {
            obstacles: Some(vec![Obstacle {
                x: 0.2,
                y: 0.0,
                radius: 0.02,
            }]),
            ..Variant::default()
        };
        assert_eq!(
            key(&simulate_variant(&sc, &over_start).unwrap_err()),
            "start.angle"
        );
        let nan_torque = Variant {
            torque: Some(f64::NAN),
            ..Variant::default()
        };
        assert_eq!(
            key(&simulate_variant(&sc, &nan_torque).unwrap_err()),
            "torque.value"
        );
        // Batch items keep their index in the message and do not stop the others.
        let out = simulate_batch(&sc, &[Variant::default(), inside]);
        assert!(out[0].is_ok());
        let msg = out[1].as_ref().unwrap_err().to_string();
        assert!(
            msg.contains("start.angle") && msg.ends_with("; batch item 1)"),
            "{msg}"
        );
    }

    #[test]
    fn a_cancelled_batch_reports_interrupted_items() {
        let sc = Scenario::from_toml_str(SCENE, "t").unwrap();
        let control = Control::new();
        control.cancel();
        let items = prepare_batch(&sc, &[Variant::default(), Variant::default()]);
        let out = simulate_prepared(&items, &control);
        assert!(out
            .iter()
            .all(|r| matches!(r, Err(TrunkError::Interrupted))));
        assert_eq!(control.done(), 2);
    }

    #[test]
    fn an_obstacle_over_the_base_is_blamed_on_the_obstacle() {
        let text = SCENE.replace("y = 0.15", "y = 0.01");
        let e = Scenario::from_toml_str(&text, "t").unwrap_err();
        assert_eq!(key(&e), "obstacle[0]");
        assert!(e.to_string().contains("covers the base joint"), "{e}");
    }

    #[test]
    fn chattering_message_names_the_friction_in_use() {
        let e = TrunkError::Chattering {
            t: 0.1,
            link: 2,
            obstacle: 0,
            events: 100,
            window: 1e-3,
        };
        let finite = e.clone().with_friction(1.0).to_string();
        assert!(finite.contains("contact.friction = 1"), "{finite}");
        assert!(!finite.contains("inf"), "{finite}");
        let inf = e.with_friction(f64::INFINITY).to_string();
        assert!(inf.contains("contact.friction = inf"), "{inf}");
    }
}
