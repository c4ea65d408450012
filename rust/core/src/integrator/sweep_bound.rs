//! Conservative advancement: the largest step after which the onset tests cannot have missed a
//! contact by a link passing through an obstacle.
//!
//! Onsets are tested on the dense output at the thirds of each step and at its end (the thirds
//! are skipped when no link can reach an obstacle within the step, see [`Sweep::reach`]). If a link
//! moves further than its gap to an obstacle plus half the obstacle's radius between two tests,
//! it can pass the obstacle's centre unseen. The closest-point normal then points the other way,
//! the link looks as if it were leaving, and no contact is ever made: the chain goes through the
//! obstacle. Loose tolerances allow steps that long. Measured on 150 random motions of the
//! two-obstacle Fig. 4 scene with the rigid model at rtol 1e-4: 16 ended more than 1 mm (up to
//! 0.57 m) from the converged motion before this bound, none after it
//! (`tests/rigid_contact.rs::loose_tolerances_do_not_step_through_obstacles`).

use crate::dynamics::contact::Active;
use crate::dynamics::model::{Model, Workspace};

/// What the links' speeds and gaps at a state allow the next step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sweep {
    /// Largest step such that, at the current speeds, no link not in contact with an obstacle
    /// moves further than its gap to that obstacle plus half the obstacle's radius, s (infinite
    /// at rest or without obstacles). The samples at the thirds of a step keep that true while a
    /// link's speed at most triples within the step.
    pub step: f64,
    /// Shortest time in which, at the current speeds, a link not in contact with an obstacle
    /// could close its gap to it, s. A step shorter than a third of it cannot make a contact
    /// (under the same at-most-tripling speed), so its tests at the thirds can be skipped.
    pub reach: f64,
}

/// The conservative-advancement bounds at state `y` (angles then rates, rad and rad/s).
/// Needs the kinematics of `y`'s angles in `ws` (the simulation loop's event tests leave them).
pub fn sweep_bound(model: &Model, y: &[f64], active: &[Active], ws: &Workspace) -> Sweep {
    let n = model.n;
    let mut bound = Sweep {
        step: f64::INFINITY,
        reach: f64::INFINITY,
    };
    if model.obstacles.is_empty() {
        return bound;
    }
    let omega = &y[n..2 * n];
    // Velocity of the link's proximal joint, m/s; a point of a straight link moves no faster
    // than the faster of its two joints.
    let mut v0 = [0.0f64, 0.0];
    for link in 0..n {
        let f = omega[link] * model.lengths[link];
        let v1 = [v0[0] - f * ws.sin[link], v0[1] + f * ws.cos[link]];
        let speed = v0[0].hypot(v0[1]).max(v1[0].hypot(v1[1]));
        v0 = v1;
        if speed == 0.0 {
            // A link at rest may start moving within the step: the tripling argument says
            // nothing from zero speed, so the thirds stay tested.
            bound.reach = 0.0;
            continue;
        }
        for (obstacle, o) in model.obstacles.iter().enumerate() {
            let pair = crate::dynamics::contact::Pair { link, obstacle };
            if active.iter().any(|a| a.pair == pair) {
                continue;
            }
            let gap = (-model.pair_geometry(pair, ws).depth).max(0.0);
            bound.step = bound.step.min((gap + 0.5 * o[2]) / speed);
            bound.reach = bound.reach.min(gap / speed);
        }
    }
    bound
}
