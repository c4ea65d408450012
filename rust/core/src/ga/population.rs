//! Assessing individuals (in parallel) and ordering them by Deb's feasibility rules.

use std::cmp::Ordering;

use rayon::prelude::*;

use super::problem::Problem;

/// Violation given to a failed evaluation and to a NaN/infinite violation: larger than any
/// finite violation, and finite so results still serialise as numbers.
pub const FAILED_VIOLATION: f64 = f64::MAX;

/// How an individual scored.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Outcome {
    Feasible {
        cost: f64,
    },
    /// `failed`: the evaluation itself failed (its violation is [`FAILED_VIOLATION`]).
    Infeasible {
        violation: f64,
        failed: bool,
    },
}

impl Outcome {
    pub fn cost(&self) -> Option<f64> {
        match *self {
            Outcome::Feasible { cost } => Some(cost),
            Outcome::Infeasible { .. } => None,
        }
    }

    pub fn violation(&self) -> f64 {
        match *self {
            Outcome::Feasible { .. } => 0.0,
            Outcome::Infeasible { violation, .. } => violation,
        }
    }

    /// Deb's rules: feasible beats infeasible; feasible by cost, infeasible by violation.
    /// `total_cmp` makes it a total order (costs are finite here anyway).
    pub fn deb_cmp(&self, other: &Outcome) -> Ordering {
        match (self, other) {
            (Outcome::Feasible { cost: a }, Outcome::Feasible { cost: b }) => a.total_cmp(b),
            (Outcome::Feasible { .. }, Outcome::Infeasible { .. }) => Ordering::Less,
            (Outcome::Infeasible { .. }, Outcome::Feasible { .. }) => Ordering::Greater,
            (
                Outcome::Infeasible { violation: a, .. },
                Outcome::Infeasible { violation: b, .. },
            ) => a.total_cmp(b),
        }
    }
}

/// The constraint violation of `x`, a NaN or infinite one as [`FAILED_VIOLATION`].
fn violation_of<P: Problem + ?Sized>(problem: &P, x: &[f64]) -> f64 {
    let v = problem.constraint_violation(x);
    if v.is_nan() || v.is_infinite() {
        FAILED_VIOLATION
    } else {
        v
    }
}

/// The outcome of an evaluated point. Returns it and whether it counts as an evaluation.
fn classify<P: Problem + ?Sized>(problem: &P, scored: Option<(f64, f64)>) -> (Outcome, bool) {
    let outcome = match scored {
        Some((cost, post)) if cost.is_finite() && post.is_finite() && post > 0.0 => {
            Outcome::Infeasible {
                violation: post,
                failed: false,
            }
        }
        Some((cost, post)) if cost.is_finite() && !post.is_nan() && post <= 0.0 => {
            Outcome::Feasible { cost }
        }
        // Cut short by cancellation: not an evaluation, not a failure.
        _ if problem.cancelled() => {
            return (
                Outcome::Infeasible {
                    violation: FAILED_VIOLATION,
                    failed: false,
                },
                false,
            )
        }
        _ => Outcome::Infeasible {
            violation: FAILED_VIOLATION,
            failed: true,
        },
    };
    (outcome, true)
}

/// Scores `xs`: constraints first, then the (expensive) cost of the feasible points in one
/// [`Problem::evaluate_batch`] (parallel by default). Results keep input order and the counts
/// are summed afterwards on the calling thread, so nothing depends on scheduling. Returns
/// (outcomes, evaluations, failed).
pub(crate) fn assess_all<P: Problem + ?Sized>(
    problem: &P,
    xs: &[Vec<f64>],
) -> (Vec<Outcome>, usize, usize) {
    let violations: Vec<f64> = xs.par_iter().map(|x| violation_of(problem, x)).collect();
    let feasible: Vec<&[f64]> = xs
        .iter()
        .zip(&violations)
        .filter(|(_, &v)| v <= 0.0)
        .map(|(x, _)| x.as_slice())
        .collect();
    let mut evaluated = problem.evaluate_batch(&feasible).into_iter();
    let scored: Vec<(Outcome, bool)> = violations
        .iter()
        .map(|&v| {
            if v > 0.0 {
                (
                    Outcome::Infeasible {
                        violation: v,
                        failed: false,
                    },
                    false,
                )
            } else {
                // A batch shorter than asked counts its missing points as failed.
                classify(problem, evaluated.next().flatten())
            }
        })
        .collect();
    let evaluations = scored.iter().filter(|s| s.1).count();
    let failed = scored
        .iter()
        .filter(|s| matches!(s.0, Outcome::Infeasible { failed: true, .. }))
        .count();
    (
        scored.into_iter().map(|s| s.0).collect(),
        evaluations,
        failed,
    )
}

/// Indices ordered best first by Deb's rules, ties broken by index (a total, stable order).
pub(crate) fn order(outcomes: &[Outcome]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..outcomes.len()).collect();
    idx.sort_by(|&a, &b| outcomes[a].deb_cmp(&outcomes[b]).then(a.cmp(&b)));
    idx
}

/// `rank[i]` = position of individual i in `order`.
pub(crate) fn ranks(order: &[usize]) -> Vec<usize> {
    let mut rank = vec![0; order.len()];
    for (pos, &i) in order.iter().enumerate() {
        rank[i] = pos;
    }
    rank
}

/// Mean cost over the feasible individuals (summed in index order), and their number.
pub(crate) fn feasible_mean(outcomes: &[Outcome]) -> (Option<f64>, usize) {
    let costs: Vec<f64> = outcomes.iter().filter_map(Outcome::cost).collect();
    if costs.is_empty() {
        (None, 0)
    } else {
        (
            Some(costs.iter().sum::<f64>() / costs.len() as f64),
            costs.len(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn feas(c: f64) -> Outcome {
        Outcome::Feasible { cost: c }
    }
    fn infeas(v: f64) -> Outcome {
        Outcome::Infeasible {
            violation: v,
            failed: false,
        }
    }

    #[test]
    fn deb_order_with_index_tiebreak() {
        let outs = [
            infeas(0.5),
            feas(3.0),
            Outcome::Infeasible {
                violation: FAILED_VIOLATION,
                failed: true,
            },
            feas(1.0),
            infeas(0.1),
            feas(1.0),
        ];
        // A feasible point with a huge cost still beats every infeasible one.
        assert_eq!(order(&outs), vec![3, 5, 1, 4, 0, 2]);
        assert_eq!(ranks(&order(&outs)), vec![4, 2, 5, 0, 3, 1]);
        assert_eq!(feasible_mean(&outs), (Some(5.0 / 3.0), 3));
        assert_eq!(feasible_mean(&[infeas(1.0)]), (None, 0));
    }
}
