//! The cost landscape of paper Fig. 4a: the closest approach over a grid of (start angle,
//! constant torque), evaluated in one parallel batch.

use rayon::prelude::*;
use serde::Serialize;

use crate::batch::Control;
use crate::error::{Result, TrunkError};
use crate::scenario::Scenario;

use super::cost::Objective;
use super::problems::TorqueAngleProblem;
use crate::dynamics::geometry::penetration;

/// One grid cell: `None` = start pose blocked, `Err(true)` = not computed (cancelled),
/// `Err(false)` = simulation failed, else (distance, cost, time).
type Cell = Option<std::result::Result<(f64, f64, f64), bool>>;

/// Minimum distances (and costs) on a `torques × angles` grid, row-major: entry
/// `[i * angles.len() + j]` is torque `torques[i]`, angle `angles[j]`. Grid points whose start
/// pose intersects an obstacle, or whose simulation failed, hold NaN (null in JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CostMap {
    pub angles: Vec<f64>,
    pub torques: Vec<f64>,
    /// Minimum tip–target distance, m.
    pub distance: Vec<f64>,
    /// Cost (= distance without direction terms), m.
    pub cost: Vec<f64>,
    /// Time of the closest approach, s.
    pub t_closest: Vec<f64>,
    /// Grid points whose start pose intersects an obstacle (not simulated).
    pub blocked: usize,
    /// Grid points whose simulation failed.
    pub failed: usize,
    /// Grid points not computed because the run was cancelled (0 for a complete map).
    pub interrupted: usize,
}

impl CostMap {
    /// Grid shape (rows = torques, columns = angles).
    pub fn shape(&self) -> (usize, usize) {
        (self.torques.len(), self.angles.len())
    }
}

/// Evaluate the cost of every (torque, angle) pair of the grid, in parallel on rayon's current
/// pool. The |τ| ≥ `plan.min_abs_torque` constraint is not applied: the map shows the whole
/// landscape (plots mark the band).
pub fn cost_map(
    scenario: &Scenario,
    objective: &Objective,
    angles: &[f64],
    torques: &[f64],
    control: &Control,
) -> Result<CostMap> {
    for (key, v) in [("angles", angles), ("torques", torques)] {
        if v.is_empty() {
            return Err(TrunkError::invalid(key, "[]", "must not be empty"));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(TrunkError::invalid(
                format!("{key}[{i}]"),
                v[i],
                "must be finite",
            ));
        }
    }
    let ch = &scenario.chain;
    let mut problem = TorqueAngleProblem::new(scenario, objective.clone());
    problem.control = control.clone();
    let cells: Vec<(f64, f64)> = torques
        .iter()
        .flat_map(|&t| angles.iter().map(move |&a| (t, a)))
        .collect();
    let scored: Vec<Cell> = cells
        .par_iter()
        .map(|&(t, a)| {
            let pose = vec![a; ch.n()];
            if penetration(&ch.lengths, &pose, ch.thickness, &scenario.obstacles) > 0.0 {
                control.tick();
                return None;
            }
            Some(
                problem
                    .score(&[t, a])
                    .map(|c| (c.distance, c.cost, c.t))
                    .map_err(|kind| kind == "interrupted"),
            )
        })
        .collect();
    let mut map = CostMap {
        angles: angles.to_vec(),
        torques: torques.to_vec(),
        distance: Vec::with_capacity(cells.len()),
        cost: Vec::with_capacity(cells.len()),
        t_closest: Vec::with_capacity(cells.len()),
        blocked: 0,
        failed: 0,
        interrupted: 0,
    };
    for s in scored {
        let (d, c, t) = match s {
            None => {
                map.blocked += 1;
                (f64::NAN, f64::NAN, f64::NAN)
            }
            Some(Err(cancelled)) => {
                if cancelled {
                    map.interrupted += 1;
                } else {
                    map.failed += 1;
                }
                (f64::NAN, f64::NAN, f64::NAN)
            }
            Some(Ok(v)) => v,
        };
        map.distance.push(d);
        map.cost.push(c);
        map.t_closest.push(t);
    }
    Ok(map)
}
