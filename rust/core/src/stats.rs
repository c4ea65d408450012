//! The counters reported with every trajectory (`Trajectory::stats`): the integrator fills them,
//! the trajectory carries them. A module of its own, so that neither imports the other for it.

use serde::Serialize;

/// Counters reported with every trajectory. The `_free` / `_contact` pairs split accepted steps,
/// simulated time and Newton iterations by phase (no active contact / at least one).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SolverStats {
    pub steps: usize,
    pub rejected_steps: usize,
    /// Rejections because the local error estimate exceeded the tolerance.
    pub rejected_error: usize,
    /// Rejections because Newton did not converge.
    pub rejected_newton: usize,
    pub rhs_evaluations: usize,
    pub jacobian_evaluations: usize,
    pub factorizations: usize,
    pub newton_iterations: usize,
    pub newton_failures: usize,
    pub steps_free: usize,
    pub steps_contact: usize,
    /// Simulated time covered by free / contact steps, s (mean step = time / steps).
    pub time_free_s: f64,
    pub time_contact_s: f64,
    pub newton_iterations_free: usize,
    pub newton_iterations_contact: usize,
    /// Located events by kind.
    pub onsets: usize,
    pub releases: usize,
    pub regime_switches: usize,
    /// Contacts switched to the live (unfrozen) law because their regime flipped too often.
    pub live_contacts: usize,
    /// Integrator restarts (one per located event time) and the smallest and summed first step
    /// size after a restart, s.
    pub restarts: usize,
    pub restart_first_step_min_s: f64,
    pub restart_first_step_sum_s: f64,
    /// Steps bounded by conservative advancement (integrator/sweep_bound.rs): the controller
    /// would have stepped further than a link may move near an obstacle.
    pub sweep_limited: usize,
    /// Which block of the state dominated the error norm of each error test (accepted or not).
    pub error_dominated_by_angles: usize,
    pub error_dominated_by_rates: usize,
    pub error_dominated_by_slip: usize,
    /// Contact time split by the friction regime, s: every active contact sticking
    /// (`time_stuck_s`) or at least one slipping (`time_slip_s`); they add up to the simulated
    /// time with a contact active. The paper's contact sticks (docs/defaults.md "Friction").
    pub time_stuck_s: f64,
    pub time_slip_s: f64,
    /// Grazing passes (integrator/graze.rs): a link passed an obstacle closer than the error
    /// control resolves, or touched it for less than 0.1 ms; the result is sensitive to the
    /// tolerance there. The closest one's time (s), clearance (m, 0 for a touch) and touch
    /// duration (s, 0 for a miss); all three are 0 when `grazes` is 0.
    pub grazes: usize,
    pub graze_t_s: f64,
    pub graze_clearance_m: f64,
    pub graze_touch_s: f64,
}

impl SolverStats {
    /// Record an accepted step of size `h` taken with `contacts` active contacts.
    pub fn accepted(&mut self, h: f64, contacts: usize) {
        self.steps += 1;
        if contacts == 0 {
            self.steps_free += 1;
            self.time_free_s += h;
        } else {
            self.steps_contact += 1;
            self.time_contact_s += h;
        }
    }
    /// Record `dt` seconds of contact, with every contact sticking (`stuck`) or not.
    pub fn contact_time(&mut self, dt: f64, stuck: bool) {
        if stuck {
            self.time_stuck_s += dt;
        } else {
            self.time_slip_s += dt;
        }
    }
    /// Record `it` Newton iterations in the current phase.
    pub fn newton(&mut self, it: usize, contacts: usize) {
        self.newton_iterations += it;
        if contacts == 0 {
            self.newton_iterations_free += it;
        } else {
            self.newton_iterations_contact += it;
        }
    }
    /// Record a rejected step; `newton` tells the cause.
    pub fn rejected(&mut self, newton: bool) {
        self.rejected_steps += 1;
        if newton {
            self.rejected_newton += 1;
        } else {
            self.rejected_error += 1;
        }
    }
    /// Record the first step size tried after a restart.
    pub fn restart(&mut self, h: f64) {
        if self.restarts == 0 || h < self.restart_first_step_min_s {
            self.restart_first_step_min_s = h;
        }
        self.restarts += 1;
        self.restart_first_step_sum_s += h;
    }
}
