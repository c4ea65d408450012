//! The planning cost (paper Eq. 7): the closest approach of the tip to the target over the
//! continuous tip path, optionally restricted to a time window and extended by direction terms.
//!
//! # The path between samples
//! The simulator reports the tip every `output_dt`. Between two samples the path is taken as the
//! straight segment joining them (the trajectory's linear interpolant), and the closest point of
//! each segment to the target is found exactly (projection clamped to the segment). The cost is
//! therefore the distance of the target to the whole polyline, not only to its vertices; with
//! the default 1 ms sampling the chord error of the polyline itself is of order
//! `|v|·dt·κ·dt/8` (micrometres for the paper's scenes).
//!
//! # Time window
//! With `target.window = [t0, t1]` only the part of the path with `t0 ≤ t ≤ t1` counts: segments
//! are clipped to the window (the tip at `t0` and `t1` interpolated). The simulation is stopped at
//! the first sample at or after `t1` ([`Objective::stop_after`]); nothing later can change the
//! cost.
//!
//! # Direction terms (movable-obstacle planning, paper §4.3)
//! The paper's target there is a configuration: position, direction of the tip velocity and
//! direction of the last link. With `target.velocity` and/or `target.orientation` set, the cost
//! of a point of the path is
//!
//! `c(t) = |p(t) − T| + w·(1 − cos α_v(t)) + w·(1 − cos α_o(t))`
//!
//! where `α_v` is the angle between the desired and the actual tip velocity, `α_o` the angle
//! between the desired direction and the last link `u_N = (cos θ_N, sin θ_N)`, and `w` is
//! [`Objective::direction_weight`] (metres per unit of `1 − cos`; default
//! [`DEFAULT_DIRECTION_WEIGHT`] = 0.05 m, so a 90° error weighs as much as 5 cm of distance and
//! 10° as 0.76 mm). The cost is the minimum of `c` over the path. Per segment, `c` is evaluated
//! at the distance-closest point and at both (clipped) ends; the distance term is exact, the
//! direction terms are sampled there. Velocity and direction at an interpolated point come from
//! the linearly interpolated state (θ, ω): `v = Σ L_i ω_i (−sin θ_i, cos θ_i)`. A tip at rest
//! (|v| < 1e-12 m/s) has no direction and counts as 90° off. Only the direction of the vectors
//! matters, never their length (as in the paper). Without direction terms `c(t)` is the distance
//! and the cost is exactly Eq. 7.

use serde::{Deserialize, Serialize};

use crate::dynamics::geometry::segment_closest;
use crate::scenario::Target;
use crate::trajectory::Trajectory;

/// Default weight of each direction term, metres per unit of `1 − cos(angle)`.
pub const DEFAULT_DIRECTION_WEIGHT: f64 = 0.05;

/// Where and how close the tip came to the target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ClosestApproach {
    /// Time of the best point, s.
    pub t: f64,
    /// Tip position there, m.
    pub tip: [f64; 2],
    /// Distance from the tip to the target there, m.
    pub distance: f64,
    /// The cost there (= `distance` without direction terms), m.
    pub cost: f64,
    /// Angle between the desired and the actual tip velocity, rad (when the target has a velocity).
    pub velocity_angle: Option<f64>,
    /// Angle between the desired direction and the last link, rad (when the target has an
    /// orientation).
    pub orientation_angle: Option<f64>,
}

/// The cost of a trajectory with respect to a target.
#[derive(Debug, Clone, PartialEq)]
pub struct Objective {
    pub target: Target,
    /// Link lengths (for the tip velocity of the direction terms), m.
    pub lengths: Vec<f64>,
    /// Weight of each direction term, m.
    pub direction_weight: f64,
}

/// `a + s (b − a)` for points.
fn lerp2(a: [f64; 2], b: [f64; 2], s: f64) -> [f64; 2] {
    [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Angle between two vectors, rad; a zero vector counts as 90° off.
fn angle_between(a: [f64; 2], b: [f64; 2]) -> f64 {
    let na = (a[0] * a[0] + a[1] * a[1]).sqrt();
    let nb = (b[0] * b[0] + b[1] * b[1]).sqrt();
    if na < 1e-12 || nb == 0.0 {
        return std::f64::consts::FRAC_PI_2;
    }
    ((a[0] * b[0] + a[1] * b[1]) / (na * nb))
        .clamp(-1.0, 1.0)
        .acos()
}

impl Objective {
    /// The objective for `target` on a chain with link `lengths`, default direction weight.
    pub fn new(target: Target, lengths: &[f64]) -> Self {
        Objective {
            target,
            lengths: lengths.to_vec(),
            direction_weight: DEFAULT_DIRECTION_WEIGHT,
        }
    }

    /// True when the target asks for a velocity or orientation direction.
    pub fn has_directions(&self) -> bool {
        self.target.velocity.is_some() || self.target.orientation.is_some()
    }

    /// The time after which nothing can change the cost (the window end), if any.
    pub fn stop_after(&self) -> Option<f64> {
        self.target.window.map(|w| w[1])
    }

    /// Direction terms at sample `k` blended with sample `k + 1` by `lam` (0 = sample k).
    /// Returns (added cost, velocity angle, orientation angle).
    fn directions(&self, traj: &Trajectory, k: usize, lam: f64) -> (f64, Option<f64>, Option<f64>) {
        if !self.has_directions() {
            return (0.0, None, None);
        }
        let n = traj.n;
        let k1 = (k + 1).min(traj.len() - 1);
        let th = |i: usize| {
            let a = traj.theta[k * n + i];
            a + lam * (traj.theta[k1 * n + i] - a)
        };
        let om = |i: usize| {
            let a = traj.omega[k * n + i];
            a + lam * (traj.omega[k1 * n + i] - a)
        };
        let w = self.direction_weight;
        let mut extra = 0.0;
        let vel = self.target.velocity.map(|want| {
            let mut v = [0.0, 0.0];
            for i in 0..n {
                let (s, c) = th(i).sin_cos();
                let l = self.lengths.get(i).copied().unwrap_or(0.0);
                v[0] -= l * om(i) * s;
                v[1] += l * om(i) * c;
            }
            let a = angle_between(v, want);
            extra += w * (1.0 - a.cos());
            a
        });
        let ori = self.target.orientation.map(|want| {
            let (s, c) = th(n - 1).sin_cos();
            let a = angle_between([c, s], want);
            extra += w * (1.0 - a.cos());
            a
        });
        (extra, vel, ori)
    }

    fn point(&self, traj: &Trajectory, k: usize, lam: f64) -> ClosestApproach {
        let k1 = (k + 1).min(traj.len() - 1);
        let tip = lerp2(traj.tip[k], traj.tip[k1], lam);
        let t = traj.t[k] + lam * (traj.t[k1] - traj.t[k]);
        let d = dist(tip, [self.target.x, self.target.y]);
        let (extra, velocity_angle, orientation_angle) = self.directions(traj, k, lam);
        ClosestApproach {
            t,
            tip,
            distance: d,
            cost: d + extra,
            velocity_angle,
            orientation_angle,
        }
    }

    /// The best point of the (windowed) continuous tip path, `None` when no part of the
    /// trajectory lies in the window.
    pub fn closest_approach(&self, traj: &Trajectory) -> Option<ClosestApproach> {
        let len = traj.len();
        if len == 0 || traj.tip.len() != len {
            return None;
        }
        let [w0, w1] = self
            .target
            .window
            .unwrap_or([f64::NEG_INFINITY, f64::INFINITY]);
        let goal = [self.target.x, self.target.y];
        let mut best: Option<ClosestApproach> = None;
        let mut consider = |c: ClosestApproach| {
            let better = match &best {
                Some(b) => c.cost < b.cost,
                None => true,
            };
            if better {
                best = Some(c);
            }
        };
        if len == 1 {
            if traj.t[0] >= w0 && traj.t[0] <= w1 {
                consider(self.point(traj, 0, 0.0));
            }
            return best;
        }
        for k in 0..len - 1 {
            let (ta, tb) = (traj.t[k], traj.t[k + 1]);
            let dt = tb - ta;
            if dt.is_nan() || dt <= 0.0 {
                continue;
            }
            let lo = ((w0 - ta) / dt).max(0.0);
            let hi = ((w1 - ta) / dt).min(1.0);
            if lo > hi {
                continue;
            }
            let pa = lerp2(traj.tip[k], traj.tip[k + 1], lo);
            let pb = lerp2(traj.tip[k], traj.tip[k + 1], hi);
            let c = segment_closest(pa, pb, goal);
            consider(self.point(traj, k, lo + c.s * (hi - lo)));
            if self.has_directions() {
                consider(self.point(traj, k, lo));
                consider(self.point(traj, k, hi));
            }
        }
        best
    }
}
