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
/// Golden-section iterations of that search (bracket shrinks by 0.618 per iteration).
const SEARCH_ITERATIONS: usize = 40;
/// Points of the coarse scan of a step for a pair that may come near.
const SCAN: usize = 8;
/// A pass that stays farther than this multiple of the resolution has receded: a later close
/// pass counts again.
const RECEDED: f64 = 2.0;

/// The closest approach of every inactive pair, and the brief touches.
pub struct GrazeWatch {
    resolution: f64,
    /// Event values of every pair at the end of the last step (or restart).
    g_prev: Vec<f64>,
    /// The pair is inside a close pass already counted.
    in_pass: Vec<bool>,
    /// Onset time of each active pair (NaN when inactive).
    onset_t: Vec<f64>,
    /// Scratch of `step`: the pairs scanned and their event values at the scan points.
    candidates: Vec<usize>,
    scan: Vec<f64>,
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
            candidates: Vec::with_capacity(g0.len()),
            scan: Vec::new(),
            count: 0,
            t: 0.0,
            clearance: f64::INFINITY,
            touch: 0.0,
        }
    }

    /// Write the counts into `stats`.
    pub fn report(&self, stats: &mut crate::stats::SolverStats) {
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
        if g_end.is_empty() {
            return; // no obstacle, no pair to watch (and no state to interpolate for one)
        }
        let n = model.n;
        let t_old = dense.t_old();
        // No point of the chain moves faster than Σ |ω_i| L_i (twice the step end's, for the
        // rates' change within the step): a pair's event value changes at most at that rate.
        dense.eval(t_new, y);
        let speed: f64 = (0..n).map(|i| y[n + i].abs() * model.lengths[i]).sum();
        let rate = 2.0 * speed;
        let reach = rate * (t_new - t_old);
        self.select(model, active, g_end, reach);
        if !self.candidates.is_empty() {
            self.coarse_scan(model, dense, t_new, g_end, ws, y);
            for c in 0..self.candidates.len() {
                self.search(model, dense, t_new, c, rate, ws, y);
            }
        }
        self.g_prev.copy_from_slice(g_end);
    }

    /// The pairs that can come within `RECEDED · resolution` inside the step (their event value
    /// at either end above −(that + `reach`)) into `candidates`; every other one has receded.
    fn select(&mut self, model: &Model, active: &[Active], g_end: &[f64], reach: f64) {
        let k = model.obstacles.len();
        let far = -RECEDED * self.resolution;
        self.candidates.clear();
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
            if g_end[p].max(self.g_prev[p]) < far - reach {
                self.in_pass[p] = false;
                continue;
            }
            self.candidates.push(p);
        }
    }

    /// The candidates' event values at the `SCAN + 1` points of the step (its ends known), one
    /// dense-output evaluation and one kinematics pass per inner point for all of them (into
    /// `scan`, `SCAN + 1` values per candidate).
    fn coarse_scan(
        &mut self,
        model: &Model,
        dense: &impl DenseOutput,
        t_new: f64,
        g_end: &[f64],
        ws: &mut Workspace,
        y: &mut [f64],
    ) {
        let k = model.obstacles.len();
        let t_old = dense.t_old();
        let dt = (t_new - t_old) / SCAN as f64;
        let links = self
            .candidates
            .iter()
            .map(|&p| p / k + 1)
            .max()
            .unwrap_or(0);
        self.scan.resize(self.candidates.len() * (SCAN + 1), 0.0);
        for (c, &p) in self.candidates.iter().enumerate() {
            self.scan[c * (SCAN + 1)] = self.g_prev[p];
            self.scan[c * (SCAN + 1) + SCAN] = g_end[p];
        }
        for j in 1..SCAN {
            dense.eval(t_old + j as f64 * dt, y);
            model.kinematics_to(&y[..model.n], links, ws); // the links up to the farthest pair's
            for (c, &p) in self.candidates.iter().enumerate() {
                let pair = Pair {
                    link: p / k,
                    obstacle: p % k,
                };
                self.scan[c * (SCAN + 1) + j] = model.pair_geometry(pair, ws).event;
            }
        }
    }

    /// Candidate `c`'s closest approach: a golden-section search around the best point of its
    /// coarse scan when that can be near (between scan points the pair moves at most
    /// `rate · dt`), stopped as soon as the bound `rate` on its event value's change decides
    /// the outcome (`decided`).
    #[allow(clippy::too_many_arguments)]
    fn search(
        &mut self,
        model: &Model,
        dense: &impl DenseOutput,
        t_new: f64,
        c: usize,
        rate: f64,
        ws: &mut Workspace,
        y: &mut [f64],
    ) {
        let p = self.candidates[c];
        let k = model.obstacles.len();
        let pair = Pair {
            link: p / k,
            obstacle: p % k,
        };
        let t_old = dense.t_old();
        let dt = (t_new - t_old) / SCAN as f64;
        let scan = &self.scan[c * (SCAN + 1)..(c + 1) * (SCAN + 1)];
        let (mut best, mut gbest) = (SCAN, scan[SCAN]);
        if scan[0] > gbest {
            (best, gbest) = (0, scan[0]);
        }
        for (j, &g) in scan.iter().enumerate().take(SCAN).skip(1) {
            if g > gbest {
                (best, gbest) = (j, g);
            }
        }
        if gbest < -RECEDED * self.resolution - rate * dt {
            self.in_pass[p] = false;
            return;
        }
        let a = t_old + best.saturating_sub(1) as f64 * dt;
        let b = (t_old + (best + 1).min(SCAN) as f64 * dt).min(t_new);
        let (res, closest) = (self.resolution, self.clearance);
        let settled =
            |g_best: f64, width: f64| decided(-g_best, -(g_best + rate * width), res, closest);
        let (t_min, g_max) = golden(a, b, |t| pair_event(model, dense, t, pair, ws, y), settled);
        // A search stopped early ends at a clearance that has the outcome of the full one.
        let clearance = -g_max;
        if clearance > RECEDED * self.resolution {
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

/// Does a search whose clearance lies in [`low`, `high`] already have its outcome? It has when
/// every clearance there gives the same one and none is recorded as the closest (`closest`):
/// all receded (above `RECEDED · res`), all between `res` and that, all touching (≤ 0), or all
/// counted without being the closest.
fn decided(high: f64, low: f64, res: f64, closest: f64) -> bool {
    low > RECEDED * res
        || (low >= res && high <= RECEDED * res)
        || high <= 0.0
        || (low > 0.0 && high < res && low >= closest)
}

/// Golden-section search for the maximum of `f` on [a, b] (ends included): (t, f(t)). Stops
/// before `SEARCH_ITERATIONS` when `stop(best value so far, bracket width)` says so.
fn golden(
    a: f64,
    b: f64,
    mut f: impl FnMut(f64) -> f64,
    mut stop: impl FnMut(f64, f64) -> bool,
) -> (f64, f64) {
    const R: f64 = 0.618_033_988_749_894_8;
    let (fa, fb) = (f(a), f(b));
    let (mut lo, mut hi) = (a, b);
    let mut x1 = hi - R * (hi - lo);
    let mut x2 = lo + R * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..SEARCH_ITERATIONS {
        if stop(fa.max(fb).max(f1).max(f2), hi - lo) {
            break;
        }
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
    use super::{decided, golden};

    #[test]
    fn golden_section_finds_an_interior_maximum_and_an_end_one() {
        let never = |_, _| false;
        let (t, v) = golden(0.0, 1.0, |t| -(t - 0.3_f64).powi(2), never);
        assert!((t - 0.3).abs() < 1e-7 && v.abs() < 1e-13, "{t} {v}");
        let (t, _) = golden(0.0, 1.0, |t| t, never);
        assert_eq!(t, 1.0);
    }

    #[test]
    fn a_search_stops_only_when_every_clearance_left_has_the_same_unrecorded_outcome() {
        let (res, none) = (1e-6, f64::INFINITY);
        assert!(decided(5e-6, 3e-6, res, none)); // receded
        assert!(decided(1.8e-6, 1.2e-6, res, none)); // between res and 2 res
        assert!(decided(-1e-7, -3e-7, res, none)); // touching
        assert!(decided(0.8e-6, 0.6e-6, res, 0.5e-6)); // counted, not the closest
        assert!(!decided(0.8e-6, 0.6e-6, res, none)); // the closest so far: searched out
        assert!(!decided(2.5e-6, 1.5e-6, res, none)); // receded or not
        assert!(!decided(1.2e-6, 0.8e-6, res, none)); // counted or not
        assert!(!decided(1e-7, -1e-7, res, none)); // touching or not
    }
}
