//! Obstacle roles in a planning problem (paper §4.3): which obstacles the planner moves, which
//! are gates the chain must not touch, and the two feasibility constraints they bring.
//!
//! - **Layout** (checked before simulating, so such layouts are never simulated): a movable
//!   obstacle must not overlap the base joint at the origin (`r + thickness` from it), any other
//!   obstacle (`r_i + r_j` apart), nor the start pose (summed link penetration, as
//!   [`crate::dynamics::geometry::penetration`]). The violation is the sum of the overlaps, m.
//! - **Gates** (`avoid = true`, checked after simulating): the violation is the penetration
//!   depth `max(0, r + thickness − dist(link, centre))` summed over links and gates and
//!   integrated over time on the output samples (rectangle rule, `Σ depth · Δt`), m·s. A gate
//!   is feasible exactly when no sampled pose touches it; a touch shorter than `sim.output_dt`
//!   between two samples can be missed. It is never added to the cost.
//!
//! Deb's rules compare the two violations directly; a layout overlap (never simulated) is a
//! different unit from a gate touch, which only matters among infeasible points.

use crate::dynamics::geometry::{joint_positions, penetration, segment_closest};
use crate::error::{Result, TrunkError};
use crate::params::Obstacle;
use crate::scenario::Scenario;
use crate::trajectory::Trajectory;
use serde::{Deserialize, Serialize};

/// One obstacle of a planned layout, with its role.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlacedObstacle {
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Radius, m.
    pub radius: f64,
    /// Placed by the planner.
    pub movable: bool,
    /// A gate the chain must not touch.
    pub avoid: bool,
}

impl PlacedObstacle {
    /// The circle without its role.
    pub fn circle(&self) -> Obstacle {
        Obstacle {
            x: self.x,
            y: self.y,
            radius: self.radius,
        }
    }
}

/// The roles of a scenario's obstacles for one planning run.
#[derive(Debug, Clone, PartialEq)]
pub struct Roles {
    /// The scenario's obstacles (file values; movable ones are replaced per point).
    pub base: Vec<Obstacle>,
    /// Indices of the movable obstacles, in file order.
    pub movable: Vec<usize>,
    /// Indices of the gates.
    pub gates: Vec<usize>,
    pub lengths: Vec<f64>,
    pub thickness: f64,
}

impl Roles {
    /// The roles of `scenario`. With `all_if_none` (obstacle planning) and no obstacle marked
    /// `movable`, every obstacle that is not a gate is movable (the behaviour before roles).
    pub fn of(scenario: &Scenario, all_if_none: bool) -> Roles {
        let k = scenario.obstacles.len();
        let mut movable: Vec<usize> = (0..k).filter(|&i| scenario.role(i).movable).collect();
        let gates: Vec<usize> = (0..k).filter(|&i| scenario.role(i).avoid).collect();
        if movable.is_empty() && all_if_none {
            movable = (0..k).filter(|&i| !scenario.role(i).avoid).collect();
        }
        Roles {
            base: scenario.obstacles.clone(),
            movable,
            gates,
            lengths: scenario.chain.lengths.clone(),
            thickness: scenario.chain.thickness,
        }
    }

    /// An error naming `obstacle` when nothing is movable (obstacle planning needs something).
    pub fn require_movable(&self) -> Result<()> {
        if self.movable.is_empty() {
            return Err(TrunkError::invalid(
                "obstacle",
                if self.base.is_empty() {
                    "none"
                } else {
                    "only gates"
                },
                "plan_obstacles needs at least one movable [[obstacle]] (movable = true, or \
                 any obstacle that is not avoid = true when none is marked)",
            ));
        }
        Ok(())
    }

    /// Variable names of the movable obstacles: `obstacle[i].x`, `.y`, `.radius` (file index i).
    pub fn names(&self) -> Vec<String> {
        self.movable
            .iter()
            .flat_map(|&i| {
                ["x", "y", "radius"]
                    .into_iter()
                    .map(move |k| format!("obstacle[{i}].{k}"))
            })
            .collect()
    }

    /// The full layout (file order) with the movable obstacles set from `triples`
    /// (`[x, y, r]` per movable obstacle).
    pub fn layout(&self, triples: &[f64]) -> Vec<Obstacle> {
        let mut out = self.base.clone();
        for (&i, c) in self.movable.iter().zip(triples.chunks_exact(3)) {
            out[i] = Obstacle {
                x: c[0],
                y: c[1],
                radius: c[2],
            };
        }
        out
    }

    /// The layout with roles, for the result.
    pub fn placed(&self, layout: &[Obstacle]) -> Vec<PlacedObstacle> {
        layout
            .iter()
            .enumerate()
            .map(|(i, o)| PlacedObstacle {
                x: o.x,
                y: o.y,
                radius: o.radius,
                movable: self.movable.contains(&i),
                avoid: self.gates.contains(&i),
            })
            .collect()
    }

    /// Overlap of the movable obstacles with the base, each other and the fixed obstacles, plus
    /// the start pose's penetration into the whole layout, m (0 when admissible).
    pub fn layout_violation(&self, layout: &[Obstacle], start_angles: &[f64]) -> f64 {
        let mut v = 0.0;
        for (a, &i) in self.movable.iter().enumerate() {
            let o = layout[i];
            v += (o.radius + self.thickness - o.x.hypot(o.y)).max(0.0);
            for (j, p) in layout.iter().enumerate() {
                // Pairs of movable obstacles once, movable–fixed always.
                let other_movable_earlier = self.movable[..a].contains(&j);
                if j == i || other_movable_earlier {
                    continue;
                }
                v += (o.radius + p.radius - (o.x - p.x).hypot(o.y - p.y)).max(0.0);
            }
        }
        v + penetration(&self.lengths, start_angles, self.thickness, layout)
    }

    /// Gate violation of a trajectory, m·s (0 when no sample touches a gate; gates are fixed).
    pub fn gate_violation(&self, traj: &Trajectory) -> f64 {
        if self.gates.is_empty() || traj.is_empty() {
            return 0.0;
        }
        let n = traj.n;
        let mut total = 0.0;
        for k in 0..traj.len() {
            // Rectangle rule with the sample's own interval (the last one reuses the previous).
            let dt = if k + 1 < traj.len() {
                traj.t[k + 1] - traj.t[k]
            } else if k > 0 {
                traj.t[k] - traj.t[k - 1]
            } else {
                0.0
            };
            let joints = joint_positions(&self.lengths, &traj.theta[k * n..(k + 1) * n]);
            for &g in &self.gates {
                let o = self.base[g];
                for seg in joints.windows(2) {
                    let d = segment_closest(seg[0], seg[1], [o.x, o.y]).dist;
                    let depth = (o.radius + self.thickness - d).max(0.0);
                    // A touch with dt = 0 (one sample) still counts.
                    total += depth * dt.max(f64::MIN_POSITIVE);
                }
            }
        }
        total
    }
}
