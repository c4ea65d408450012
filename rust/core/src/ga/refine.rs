//! Local refinement of the best point once the GA is near a zero of the cost
//! ([`super::GaSettings::refine`]): the GA's hybrid step, as MATLAB `ga`'s `HybridFcn` runs a
//! local solver from the GA's point, but run as soon as the GA is near instead of after it
//! stops.
//!
//! A cost that is a distance reaching zero, such as the planner's closest approach
//! `min_t |p(t) − T|` near a pass through the target, is a V-shaped valley: the absolute value
//! `|s(x)|` of a smooth signed offset `s`, zero on a curve of the variables. Any line that
//! crosses that curve reaches cost 0 on it. So from the best point `x0` with cost `c0 > 0`:
//!
//! 1. the gradient `g` of the cost by forward differences, in bound-normalised coordinates
//!    (step [`FD_STEP`] of each bound width; one point per free variable, one batch);
//! 2. the line `x(α) = x0 + α·d`, `d = −c0·g/|g|²` (the root of the linear model at `α = 1`),
//!    on which the cost is `|s(α)|`; `α = 1` and `α = 1 + BETA` in one batch;
//! 3. rounds of a sign-resolving secant: the three samples `(α, c)` of lowest cost are fitted
//!    by one straight line through `±c`, the sign flip placed where the least-squares residual
//!    is smallest (the exact V fits with residual 0 only with its true flip); the roots of the
//!    best two such fits are evaluated in one batch; until the cost is at most `aim` or after
//!    [`ROUNDS`] rounds.
//!
//! Every point is assessed as the GA assesses its children (repaired, clamped, constraints
//! first, then one [`Problem::evaluate_batch`]), and all the arithmetic runs on the calling
//! thread, so the result does not depend on the thread count or on where the batches are
//! computed. Infeasible and failed points are never used; a point moved by repair or clamping
//! counts as a candidate but not as a sample of the line.

use super::engine::finish;
use super::population::{assess_all, Outcome};
use super::problem::{Bounds, Problem};

/// Forward-difference step, as a fraction of each variable's bound width.
pub(crate) const FD_STEP: f64 = 1e-4;
/// Largest distance from `x0` along the line, in bound-normalised units (a fraction of the box).
const MAX_STEP: f64 = 0.05;
/// The second point of the first line batch, `α = 1 + BETA`.
const BETA: f64 = 0.25;
/// The refinement stops after the first line batch unless that brought the cost to at most
/// this fraction of the start's.
const ABANDON: f64 = 0.5;
/// Secant rounds after the first line batch.
pub(crate) const ROUNDS: usize = 4;

/// What a refinement found and what it cost.
#[derive(Debug, Default)]
pub(crate) struct Refinement {
    /// The best point found and its cost, when better than the starting point.
    pub best: Option<(Vec<f64>, f64)>,
    /// Evaluations (simulations) run, and of those, failed ones.
    pub evaluations: usize,
    pub failed: usize,
    /// Whether the run was cancelled meanwhile (the last batch is then ignored).
    pub cancelled: bool,
}

impl Refinement {
    /// Assess `xs` (already finished); their costs (`None`: infeasible or failed), or `None`
    /// when the run was cancelled meanwhile (the batch may have been cut short).
    fn assess<P: Problem + ?Sized>(
        &mut self,
        problem: &P,
        xs: &[Vec<f64>],
    ) -> Option<Vec<Option<f64>>> {
        let (outcomes, e, f) = assess_all(problem, xs);
        self.evaluations += e;
        self.failed += f;
        if problem.cancelled() {
            self.cancelled = true;
            return None;
        }
        let costs: Vec<Option<f64>> = outcomes.iter().map(Outcome::cost).collect();
        for (x, c) in xs.iter().zip(&costs) {
            if let Some(c) = *c {
                let better = match &self.best {
                    Some((_, b)) => c < *b,
                    None => false,
                };
                if better {
                    self.best = Some((x.clone(), c));
                }
            }
        }
        Some(costs)
    }

    fn best_cost(&self) -> f64 {
        self.best.as_ref().map_or(f64::INFINITY, |b| b.1)
    }
}

/// Refine `x0` (feasible, cost `c0`) until its cost is at most `aim`, with at most
/// `dim + 2 + 2·ROUNDS` evaluations (see the module docs).
pub(crate) fn refine<P: Problem + ?Sized>(
    problem: &P,
    bounds: &Bounds,
    x0: &[f64],
    c0: f64,
    aim: f64,
) -> Refinement {
    let mut r = Refinement {
        best: Some((x0.to_vec(), c0)),
        ..Refinement::default()
    };
    let dim = bounds.dim();
    let free: Vec<usize> = (0..dim).filter(|&j| bounds.width(j) > 0.0).collect();
    if free.is_empty() || !(c0.is_finite() && c0 > aim) {
        return done(r, c0);
    }
    // 1. The gradient in normalised coordinates, by forward (at the upper bound: backward)
    //    differences.
    let fd: Vec<Vec<f64>> = free
        .iter()
        .map(|&j| {
            let mut x = x0.to_vec();
            let h = FD_STEP * bounds.width(j);
            x[j] = if x0[j] + h <= bounds.upper[j] {
                x0[j] + h
            } else {
                x0[j] - h
            };
            finish(problem, bounds, &mut x);
            x
        })
        .collect();
    let Some(costs) = r.assess(problem, &fd) else {
        return done(r, c0);
    };
    let mut g = vec![0.0; dim];
    for ((&j, x), c) in free.iter().zip(&fd).zip(&costs) {
        let du = (x[j] - x0[j]) / bounds.width(j);
        let moved_other = (0..dim).any(|k| k != j && x[k] != x0[k]);
        match c {
            Some(c) if du != 0.0 && !moved_other => g[j] = (c - c0) / du,
            _ => return done(r, c0),
        }
    }
    let gg: f64 = g.iter().map(|v| v * v).sum();
    if !(gg.is_finite() && gg > 0.0) {
        return done(r, c0);
    }
    // 2. The line: x(α) = x0 + α·d, d the step to the linear model's root.
    let d: Vec<f64> = (0..dim)
        .map(|j| -c0 * g[j] / gg * bounds.width(j))
        .collect();
    let alpha_max = MAX_STEP / (c0 / gg.sqrt());
    let point = |alpha: f64| -> (Vec<f64>, bool) {
        let raw: Vec<f64> = (0..dim).map(|j| x0[j] + alpha * d[j]).collect();
        let mut x = raw.clone();
        finish(problem, bounds, &mut x);
        let on_line = x == raw;
        (x, on_line)
    };
    let mut samples: Vec<(f64, f64)> = vec![(0.0, c0)];
    let mut alphas: Vec<f64> = [1.0, 1.0 + BETA]
        .into_iter()
        .map(|a: f64| a.min(alpha_max))
        .collect();
    alphas.dedup();
    for round in 0..=ROUNDS {
        if alphas.is_empty() || r.best_cost() <= aim {
            break;
        }
        let pts: Vec<(Vec<f64>, bool)> = alphas.iter().map(|&a| point(a)).collect();
        let xs: Vec<Vec<f64>> = pts.iter().map(|p| p.0.clone()).collect();
        let Some(costs) = r.assess(problem, &xs) else {
            break;
        };
        for ((&a, (_, on_line)), c) in alphas.iter().zip(&pts).zip(&costs) {
            if let (true, Some(c)) = (*on_line, c) {
                samples.push((a, *c));
            }
        }
        // The linear model's root must at least halve the cost; else the best is no V (a
        // local minimum of the distance, or a kink) and the GA carries on alone.
        if round == 0 && r.best_cost() > ABANDON * c0 {
            break;
        }
        if round == ROUNDS {
            break;
        }
        // 3. The next roots of the sign-resolving secant.
        alphas = secant_roots(&samples, alpha_max);
    }
    done(r, c0)
}

/// The refinement with `best` kept only when it improved on `c0`.
fn done(mut r: Refinement, c0: f64) -> Refinement {
    if r.best.as_ref().is_some_and(|b| b.1 >= c0) {
        r.best = None;
    }
    r
}

/// Up to two new points `α` (within `±alpha_max`, none already sampled): the roots of the
/// best two straight-line fits of `±c` through the three samples of lowest cost, each fit
/// with its own placement of the sign flip (see the module docs).
pub(crate) fn secant_roots(samples: &[(f64, f64)], alpha_max: f64) -> Vec<f64> {
    let mut near: Vec<(f64, f64)> = samples.to_vec();
    near.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.total_cmp(&b.0)));
    near.truncate(3);
    near.sort_by(|a, b| a.0.total_cmp(&b.0));
    if near.len() < 2 {
        return Vec::new();
    }
    // Fit s = a + b·α to s_i = c_i (i < k), −c_i (i ≥ k): the flip after sample k − 1.
    let mut fits: Vec<(f64, f64)> = Vec::new(); // (residual, root)
    for k in 0..=near.len() {
        let pts: Vec<(f64, f64)> = near
            .iter()
            .enumerate()
            .map(|(i, &(a, c))| (a, if i < k { c } else { -c }))
            .collect();
        let Some((a, b, res)) = line_fit(&pts) else {
            continue;
        };
        if b == 0.0 {
            continue;
        }
        let root = -a / b;
        // The root must lie where this fit puts the flip.
        let lo = if k == 0 {
            f64::NEG_INFINITY
        } else {
            near[k - 1].0
        };
        let hi = near.get(k).map_or(f64::INFINITY, |p| p.0);
        if root.is_finite() && root >= lo && root <= hi && root.abs() <= alpha_max {
            fits.push((res, root));
        }
    }
    fits.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut out: Vec<f64> = Vec::new();
    for (_, root) in fits {
        let fresh = samples.iter().all(|s| s.0 != root) && out.iter().all(|&o| o != root);
        if fresh && out.len() < 2 {
            out.push(root);
        }
    }
    out
}

/// Least-squares line `s = a + b·α` through `pts`: `(a, b, sum of squared residuals)`;
/// `None` when the α are all equal.
fn line_fit(pts: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let n = pts.len() as f64;
    let ma = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let ms = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let saa: f64 = pts.iter().map(|p| (p.0 - ma).powi(2)).sum();
    if saa.is_nan() || saa <= 0.0 {
        return None;
    }
    let sas: f64 = pts.iter().map(|p| (p.0 - ma) * (p.1 - ms)).sum();
    let b = sas / saa;
    let a = ms - b * ma;
    let res = pts.iter().map(|p| (p.1 - a - b * p.0).powi(2)).sum();
    Some((a, b, res))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_secant_finds_the_root_of_an_exact_v() {
        // c(α) = 2·|α − 1.1|, sampled at 0, 1, 1.25: the flip lies between 1 and 1.25.
        let v = |a: f64| 2.0 * (a - 1.1_f64).abs();
        let s: Vec<(f64, f64)> = [0.0, 1.0, 1.25].iter().map(|&a| (a, v(a))).collect();
        let roots = secant_roots(&s, 10.0);
        assert!((roots[0] - 1.1).abs() < 1e-12, "{roots:?}");
        // All on one side: extrapolated.
        let s: Vec<(f64, f64)> = [0.0, 0.5, 0.8].iter().map(|&a| (a, v(a))).collect();
        assert!((secant_roots(&s, 10.0)[0] - 1.1).abs() < 1e-12);
        // Never beyond alpha_max, nor at a sampled point.
        let capped = secant_roots(&s, 1.0);
        assert!(capped
            .iter()
            .all(|a| a.abs() <= 1.0 && ![0.0, 0.5, 0.8].contains(a)));
    }
}
