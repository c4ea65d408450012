//! Grazing passes (docs/integrator.md "Sensitive results"): a link that passes an obstacle closer
//! than the error control can resolve, or touches it only briefly, makes the result sensitive.
//! Whether such a pass touches or misses, and for how long, depends on errors of the size of the
//! tolerance, and the motion after it may differ by millimetres between tolerances. No tolerance
//! settles a graze of a few nanometres, so it is reported (`SolverStats::grazes`), not hidden.

use crate::dynamics::contact::{Active, Pair};
use crate::dynamics::model::{Model, Workspace};
use crate::integrator::stepper::DenseOutput;

/// Clearances below `RESOLUTION_FACTOR · (rtol + atol) · (chain length)` are not resolved: that is
/// the size of a position error the error control lets through over a run (4.4 µm for the 40 cm
/// chain at the default tolerances).
pub const RESOLUTION_FACTOR: f64 = 10.0;
/// A contact that ends within this time of its onset is a touch, and reported as grazing, s.
pub const BRIEF_TOUCH_S: f64 = 1e-4;
/// Inactive pairs closer than this multiple of the resolution at either end of a step have their
/// closest approach inside the step searched on the dense output.
const NEAR_FACTOR: f64 = 100.0;
/// Golden-section iterations of that search (bracket shrinks by 0.618 per iteration).
const SEARCH_ITERATIONS: usize = 40;
/// Points of the coarse scan of a step for a pair that may come near.
const SCAN: usize = 8;

/// The closest approach of every inactive pair, and the brief touches.
pub struct GrazeWatch {
    resolution: f64,
    /// Event values of every pair at the end of the last step (or restart).
    g_prev: Vec<f64>,
    /// The pair is inside a close pass already counted.
    in_pass: Vec<bool>,
    /// Onset time of each active pair (NaN when inactive).
    onset_t: Vec<f64>,
    /// Grazing passes and brief touches counted.
    pub count: usize,
    /// Time of the closest one, s.
    pub t: f64,
    /// Its clearance, m (0 for a touch).
    pub clearance: f64,
    /// The touch's duration, s (0 for a miss).
    pub touch: f64,
}

impl GrazeWatch {
    /// A watch for `model` at tolerances `rtol`, `atol`, starting from event values `g0`.
    pub fn new(model: &Model, rtol: f64, atol: f64, g0: &[f64]) -> Self {
        let length: f64 = model.lengths.iter().sum();
        GrazeWatch {
            resolution: RESOLUTION_FACTOR * (rtol + atol) * length,
            g_prev: g0.to_vec(),
            in_pass: vec![false; g0.len()],
            onset_t: vec![f64::NAN; g0.len()],
            count: 0,
            t: 0.0,
            clearance: f64::INFINITY,
            touch: 0.0,
        }
    }

    /// Write the counts into `stats`.
    pub fn report(&self, stats: &mut crate::integrator::system::SolverStats) {
        stats.grazes = self.count;
        if self.count > 0 {
            (
                stats.graze_t_s,
                stats.graze_clearance_m,
                stats.graze_touch_s,
            ) = (self.t, self.clearance, self.touch);
        }
    }

    /// The smallest clearance the error control resolves, m.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// The event values at a restart (the step before it ended at a located event).
    pub fn restart(&mut self, g: &[f64]) {
        self.g_prev.copy_from_slice(g);
    }

    /// A located onset (`onset`) or release of `pair` at time `t`.
    pub fn event(&mut self, model: &Model, pair: Pair, t: f64, onset: bool) {
        let p = pair.link * model.obstacles.len() + pair.obstacle;
        if onset {
            self.onset_t[p] = t;
            return;
        }
        let dt = t - self.onset_t[p];
        self.onset_t[p] = f64::NAN;
        // Just released, the pair's clearance grows from zero: it counts only once it has
        // receded beyond twice the resolution and comes back.
        self.in_pass[p] = true;
        if dt < BRIEF_TOUCH_S {
            self.count += 1;
            if self.clearance > 0.0 {
                (self.t, self.clearance, self.touch) = (t - dt, 0.0, dt);
            }
        }
    }

    /// An accepted step over [`t_old`, `t_new`] with no located event, whose end has event values
    /// `g_end`; `y` is scratch of the state's length. Overwrites the kinematics in `ws`.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        model: &Model,
        dense: &impl DenseOutput,
        t_new: f64,
        active: &[Active],
        g_end: &[f64],
        ws: &mut Workspace,
        y: &mut [f64],
    ) {
        let (n, k) = (model.n, model.obstacles.len());
        let t_old = dense.t_old();
        let near = -NEAR_FACTOR * self.resolution;
        // No point of the chain moves faster than Σ |ω_i| L_i (twice the step end's, for the
        // rates' change within the step): a pair farther than that times the step at both ends
        // cannot come near inside it.
        dense.eval(t_new, y);
        let speed: f64 = (0..n).map(|i| y[n + i].abs() * model.lengths[i]).sum();
        let reach = 2.0 * speed * (t_new - t_old);
        for p in 0..g_end.len() {
            let pair = Pair {
                link: p / k,
                obstacle: p % k,
            };
            // A link next to an active contact on the same obstacle shares its joint with it:
            // its event value is near zero without any pass.
            let beside = |a: &Active| {
                a.pair.obstacle == pair.obstacle && a.pair.link.abs_diff(pair.link) <= 1
            };
            if active.iter().any(beside) {
                continue;
            }
            if g_end[p].max(self.g_prev[p]) < near - reach {
                self.in_pass[p] = false;
                continue;
            }
            // A coarse scan, then a golden-section search around its best point when that can
            // be near (between scan points the pair moves at most reach / SCAN).
            let dt = (t_new - t_old) / SCAN as f64;
            let (mut best, mut gbest) = (SCAN, g_end[p]);
            if self.g_prev[p] > gbest {
                (best, gbest) = (0, self.g_prev[p]);
            }
            for j in 1..SCAN {
                let g = pair_event(model, dense, t_old + j as f64 * dt, pair, ws, y);
                if g > gbest {
                    (best, gbest) = (j, g);
                }
            }
            if gbest < near - reach / SCAN as f64 {
                self.in_pass[p] = false;
                continue;
            }
            let a = t_old + best.saturating_sub(1) as f64 * dt;
            let b = (t_old + (best + 1).min(SCAN) as f64 * dt).min(t_new);
            let (t_min, g_max) = golden(a, b, |t| pair_event(model, dense, t, pair, ws, y));
            let clearance = -g_max;
            if clearance > 2.0 * self.resolution {
                self.in_pass[p] = false;
            } else if clearance < self.resolution && clearance > 0.0 {
                if !self.in_pass[p] {
                    self.in_pass[p] = true;
                    self.count += 1;
                }
                if clearance < self.clearance {
                    (self.clearance, self.t) = (clearance, t_min);
                }
            }
        }
        self.g_prev.copy_from_slice(g_end);
    }
}

fn pair_event(
    model: &Model,
    dense: &impl DenseOutput,
    t: f64,
    pair: Pair,
    ws: &mut Workspace,
    y: &mut [f64],
) -> f64 {
    dense.eval(t, y);
    model.kinematics_to(&y[..model.n], pair.link + 1, ws); // the links up to the pair's
    model.pair_geometry(pair, ws).event
}

/// Golden-section search for the maximum of `f` on [a, b] (ends included): (t, f(t)).
fn golden(a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> (f64, f64) {
    const R: f64 = 0.618_033_988_749_894_8;
    let (fa, fb) = (f(a), f(b));
    let (mut lo, mut hi) = (a, b);
    let mut x1 = hi - R * (hi - lo);
    let mut x2 = lo + R * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..SEARCH_ITERATIONS {
        if f1 >= f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - R * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + R * (hi - lo);
            f2 = f(x2);
        }
    }
    [(a, fa), (b, fb), (x1, f1), (x2, f2)]
        .into_iter()
        .fold(
            (a, f64::NEG_INFINITY),
            |best, c| if c.1 > best.1 { c } else { best },
        )
}

#[cfg(test)]
mod tests {
    use super::golden;

    #[test]
    fn golden_section_finds_an_interior_maximum_and_an_end_one() {
        let (t, v) = golden(0.0, 1.0, |t| -(t - 0.3_f64).powi(2));
        assert!((t - 0.3).abs() < 1e-7 && v.abs() < 1e-13, "{t} {v}");
        let (t, _) = golden(0.0, 1.0, |t| t);
        assert_eq!(t, 1.0);
    }
}
