//! The stall rule (defined in the module docs of `ga`).

use super::population::Outcome;

#[derive(Debug, Clone)]
pub(crate) struct StallTracker {
    tolerance: f64,
    reference: Option<Outcome>,
    count: usize,
}

impl StallTracker {
    pub fn new(tolerance: f64) -> Self {
        StallTracker {
            tolerance,
            reference: None,
            count: 0,
        }
    }

    /// Feeds the best so far after a generation (the first call sets the reference).
    pub fn update(&mut self, best: Outcome) {
        let significant = match self.reference {
            None => true,
            Some(r) => self.is_significant(r, best),
        };
        if significant {
            self.reference = Some(best);
            self.count = 0;
        } else {
            self.count += 1;
        }
    }

    /// Generations since the last significant improvement.
    pub fn count(&self) -> usize {
        self.count
    }

    fn is_significant(&self, r: Outcome, b: Outcome) -> bool {
        let tol = self.tolerance;
        match (r, b) {
            (Outcome::Infeasible { .. }, Outcome::Feasible { .. }) => true,
            (Outcome::Feasible { cost: rc }, Outcome::Feasible { cost: bc }) => {
                rc - bc > tol * rc.abs().max(1.0)
            }
            (
                Outcome::Infeasible { violation: rv, .. },
                Outcome::Infeasible { violation: bv, .. },
            ) => rv - bv > tol * rv.max(1.0),
            (Outcome::Feasible { .. }, Outcome::Infeasible { .. }) => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(c: f64) -> Outcome {
        Outcome::Feasible { cost: c }
    }

    #[test]
    fn counts_generations_without_significant_improvement() {
        let mut s = StallTracker::new(1e-3);
        s.update(f(0.5));
        assert_eq!(s.count(), 0);
        s.update(f(0.5));
        s.update(f(0.4995)); // 5e-4 < 1e-3 × max(1, 0.5): not significant
        assert_eq!(s.count(), 2);
        s.update(f(0.4988)); // 1.2e-3 below the reference 0.5: small steps add up
        assert_eq!(s.count(), 0);
        s.update(f(0.4985));
        assert_eq!(s.count(), 1);
        // Relative above 1: 1000 → 999.5 is 5e-4 relative, not significant; 998.9 is.
        let mut s = StallTracker::new(1e-6);
        s.update(f(1000.0));
        s.update(f(1000.0 - 5e-4));
        assert_eq!(s.count(), 1);
        s.update(f(1000.0 - 1.1e-3));
        assert_eq!(s.count(), 0);
    }

    #[test]
    fn feasibility_and_violation_improvements_reset() {
        let inf = |v: f64| Outcome::Infeasible {
            violation: v,
            failed: false,
        };
        let mut s = StallTracker::new(1e-6);
        s.update(inf(2.0));
        s.update(inf(2.0));
        assert_eq!(s.count(), 1);
        s.update(inf(1.0));
        assert_eq!(s.count(), 0);
        s.update(inf(1.0));
        s.update(f(100.0));
        assert_eq!(s.count(), 0);
    }
}
