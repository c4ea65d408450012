//! `[sim] method = "auto"`: a stepper per phase. Between contact events the motion is smooth and
//! the variable-order BDF (bdf.rs) takes one implicit solve per step with a Jacobian kept over
//! many steps; with contacts active the L-stable ESDIRK4 (sdirk.rs) with its Newton iteration
//! keeps the frozen-regime contact law under control (the contact normal turns with the iterate,
//! docs/integrator.md). The simulation loop builds a new stepper at every restart (onset, release,
//! regime switch, torque breakpoint), so the choice is made there, from the segment's active set.

use super::bdf::{Bdf, BdfDense};
use super::system::{StepFailure, System};
use crate::integrator::sdirk::{esdirk4, Hermite, Sdirk};
use crate::integrator::stepper::{DenseOutput, Stepper};

/// The stepper of one segment.
pub enum ByPhase {
    /// No active contact: BDF (both boxed: their buffers are large and unequal).
    Smooth(Box<Bdf>, Option<PhaseDense>),
    /// At least one active contact: ESDIRK4.
    Contact(Box<Sdirk>, Option<PhaseDense>),
}

/// The dense output of either stepper (a copy, refreshed after every step).
#[derive(Debug, Clone)]
pub enum PhaseDense {
    Bdf(BdfDense),
    Hermite(Hermite),
}

impl DenseOutput for PhaseDense {
    fn t_old(&self) -> f64 {
        match self {
            PhaseDense::Bdf(d) => d.t_old,
            PhaseDense::Hermite(d) => d.t_old,
        }
    }
    fn eval(&self, t: f64, out: &mut [f64]) {
        match self {
            PhaseDense::Bdf(d) => d.eval(t, out),
            PhaseDense::Hermite(d) => d.eval(t, out),
        }
    }
}

impl ByPhase {
    /// Whether a segment with this system is integrated by BDF.
    pub fn smooth(sys: &System) -> bool {
        sys.active.is_empty()
    }

    /// Start at (t0, y0), as the steppers' `new`.
    pub fn new(
        sys: &mut System,
        t0: f64,
        y0: Vec<f64>,
        rtol: f64,
        atol: Vec<f64>,
        max_step: f64,
        h0: f64,
    ) -> ByPhase {
        if ByPhase::smooth(sys) {
            ByPhase::Smooth(
                Box::new(Bdf::new(sys, t0, y0, rtol, atol, max_step, h0)),
                None,
            )
        } else {
            ByPhase::Contact(
                Box::new(Sdirk::new(sys, t0, y0, rtol, atol, max_step, h0).with_tableau(esdirk4())),
                None,
            )
        }
    }
}

impl Stepper for ByPhase {
    type Dense = PhaseDense;
    fn step(&mut self, sys: &mut System, t_bound: f64) -> Result<(), StepFailure> {
        match self {
            ByPhase::Smooth(s, out) => {
                s.step(sys, t_bound)?;
                // BDF only writes its dense output: hand it over and give BDF the old buffer.
                let d = s.dense.as_mut().expect("a step was taken");
                match out {
                    Some(PhaseDense::Bdf(o)) => std::mem::swap(o, d),
                    _ => *out = s.dense.take().map(PhaseDense::Bdf),
                }
            }
            ByPhase::Contact(s, out) => {
                s.step(sys, t_bound)?;
                let d = s.dense.as_ref().expect("a step was taken");
                match out {
                    Some(PhaseDense::Hermite(o)) => o.clone_from(d),
                    _ => *out = Some(PhaseDense::Hermite(d.clone())),
                }
            }
        }
        Ok(())
    }
    fn t(&self) -> f64 {
        match self {
            ByPhase::Smooth(s, _) => s.t,
            ByPhase::Contact(s, _) => s.t,
        }
    }
    fn y(&self) -> &[f64] {
        match self {
            ByPhase::Smooth(s, _) => &s.y,
            ByPhase::Contact(s, _) => &s.y,
        }
    }
    fn take_y(&mut self) -> Vec<f64> {
        match self {
            ByPhase::Smooth(s, _) => std::mem::take(&mut s.y),
            ByPhase::Contact(s, _) => std::mem::take(&mut s.y),
        }
    }
    fn dense(&self) -> Option<&PhaseDense> {
        match self {
            ByPhase::Smooth(_, d) | ByPhase::Contact(_, d) => d.as_ref(),
        }
    }
    fn next_step(&self) -> f64 {
        match self {
            ByPhase::Smooth(s, _) => s.next_step(),
            ByPhase::Contact(s, _) => s.next_step(),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::integrator::simulate::simulate;
    use crate::integrator::test_chain::model_of;
    use crate::params::{Chain, MassModel, Method, Obstacle, Sim, SolverSettings, Start};
    use crate::trajectory::{EventKind, Trajectory};

    /// The Fig. 1 scene (10 links, one obstacle, 0.5 s) with the given method and rtol.
    fn fig1(method: Method, rtol: f64, obstacle: bool) -> Trajectory {
        let chain = Chain::uniform(10, 0.4, 0.03, MassModel::Center, 5e-3, 0.0).unwrap();
        let obstacles = [Obstacle {
            x: 0.0,
            y: 0.2,
            radius: 0.05,
        }];
        let model = model_of(&chain, if obstacle { &obstacles[..] } else { &[] }, 0.085);
        let sim = Sim {
            solver: SolverSettings {
                method,
                rtol,
                atol: rtol * 1e-2,
                ..Default::default()
            },
            ..Default::default()
        };
        simulate(&model, &Start::straight(10, -15f64.to_radians()), &sim).unwrap()
    }

    fn max_tip_distance(a: &Trajectory, b: &Trajectory) -> f64 {
        assert_eq!(a.tip.len(), b.tip.len());
        a.tip
            .iter()
            .zip(&b.tip)
            .map(|(p, q)| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt())
            .fold(0.0, f64::max)
    }

    #[test]
    fn auto_agrees_with_esdirk4_across_onsets_and_releases() {
        // Fig. 1 goes free -> contact -> free -> ...: auto switches from BDF to ESDIRK4 and back
        // at every onset and release. Against ESDIRK4 throughout, at a tight tolerance, the tip
        // paths and the event times agree.
        let ours = fig1(Method::Auto, 1e-8, true);
        let theirs = fig1(Method::Esdirk4, 1e-8, true);
        let onsets = |t: &Trajectory| {
            t.events
                .iter()
                .filter(|e| e.kind == EventKind::Onset)
                .count()
        };
        let releases = |t: &Trajectory| {
            t.events
                .iter()
                .filter(|e| e.kind == EventKind::Release)
                .count()
        };
        assert!(
            onsets(&ours) >= 1 && releases(&ours) >= 1,
            "{:?}",
            ours.events
        );
        assert!(ours.stats.steps_free > 0 && ours.stats.steps_contact > 0);
        assert_eq!(ours.events.len(), theirs.events.len());
        for (a, b) in ours.events.iter().zip(&theirs.events) {
            assert_eq!((a.kind, a.link, a.obstacle), (b.kind, b.link, b.obstacle));
            assert!((a.t - b.t).abs() < 1e-5, "event at {} vs {}", a.t, b.t);
        }
        let d = max_tip_distance(&ours, &theirs);
        assert!(d < 1e-6, "tip paths differ by {d:e} m");
        // The contact phases are ESDIRK4's own: about the same contact steps (each starts from
        // the step the free phase hands over).
        let (a, b) = (
            ours.stats.steps_contact as f64,
            theirs.stats.steps_contact as f64,
        );
        assert!((a - b).abs() <= 0.05 * b, "contact steps {a} vs {b}");
        // The free phases are BDF's: more, cheaper steps.
        assert!(ours.stats.steps_free > theirs.stats.steps_free);
    }

    #[test]
    fn auto_is_bdf_on_a_free_chain_and_agrees_with_esdirk4() {
        let auto = fig1(Method::Auto, 1e-6, false);
        let bdf = fig1(Method::Bdf, 1e-6, false);
        assert_eq!(auto.tip, bdf.tip, "no contact: auto is BDF throughout");
        let tight = fig1(Method::Esdirk4, 1e-10, false);
        let d = max_tip_distance(&auto, &tight);
        assert!(d < 1e-5, "BDF at rtol 1e-6 is {d:e} m off");
        assert!(d > 0.0);
    }
}
