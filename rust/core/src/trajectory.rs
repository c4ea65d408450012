//! The result of one simulation (docs/model.md "Output formats") and its CSV form, the common exchange format.

use crate::error::{Result, TrunkError};
use crate::stats::SolverStats;
use serde::Serialize;
use std::fmt::Write as _;

/// Contact onset or release.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum EventKind {
    Onset,
    Release,
}

/// One located contact event.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactEvent {
    /// Time of the event, s.
    pub t: f64,
    /// Link index (0 = base link).
    pub link: usize,
    /// Arc fraction of the contact point on the link.
    pub s: f64,
    /// Obstacle index in the scenario.
    pub obstacle: usize,
    pub kind: EventKind,
}

/// A simulated trajectory sampled every `output_dt`.
#[derive(Debug, Clone, Serialize)]
pub struct Trajectory {
    /// Number of links N.
    pub n: usize,
    /// Sample times, s (T).
    pub t: Vec<f64>,
    /// Absolute link angles, rad, row-major (T × N).
    pub theta: Vec<f64>,
    /// Link angular rates, rad/s, row-major (T × N).
    pub omega: Vec<f64>,
    /// Tip (end-effector) positions, m (T).
    pub tip: Vec<[f64; 2]>,
    /// Number of active contacts at each sample.
    pub n_contacts: Vec<usize>,
    /// Largest penetration depth of any active contact at each sample, m.
    pub max_depth: Vec<f64>,
    /// Mechanical energy at each sample: kinetic + joint springs + contact springs, J.
    pub energy: Vec<f64>,
    /// Located contact events, in time order.
    pub events: Vec<ContactEvent>,
    /// Integrator counters.
    pub stats: SolverStats,
}

impl Trajectory {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The contact part of both command-line tools' `simulate` summary line: `"contact 0.197 s,
    /// stuck 99.9 %"` (the share of the contact time in which every active contact sticks), or
    /// `"no contact"`. `trunkrs.Trajectory.contact_summary` prints the same text.
    pub fn contact_summary(&self) -> String {
        let contact = self.stats.time_stuck_s + self.stats.time_slip_s;
        if contact <= 0.0 {
            return "no contact".to_string();
        }
        let stuck = 100.0 * self.stats.time_stuck_s / contact;
        format!("contact {contact:.3} s, stuck {stuck:.1} %")
    }

    /// The grazing part of the summary line (integrator/graze.rs), empty when there was none:
    /// `"grazing at t = 0.367 s: clearance 74 nm, result sensitive"`, or for a brief touch
    /// `"grazing at t = 0.360 s: touched for 4.5 µs, result sensitive"`; the count when more.
    pub fn graze_summary(&self) -> String {
        let s = &self.stats;
        if s.grazes == 0 {
            return String::new();
        }
        let what = if s.graze_touch_s > 0.0 {
            format!("touched for {:.1} µs", s.graze_touch_s * 1e6)
        } else {
            format!("clearance {:.0} nm", s.graze_clearance_m * 1e9)
        };
        let more = if s.grazes > 1 {
            format!(" (closest of {})", s.grazes)
        } else {
            String::new()
        };
        format!(
            "grazing at t = {:.3} s: {what}, result sensitive{more}",
            s.graze_t_s
        )
    }

    /// The CSV of docs/model.md: `t,theta_1..theta_N,omega_1..omega_N,tip_x,tip_y,n_contacts`.
    pub fn to_csv_string(&self) -> String {
        let n = self.n;
        let mut s = String::with_capacity(self.len() * (2 * n + 4) * 24 + 256);
        s.push('t');
        for i in 1..=n {
            let _ = write!(s, ",theta_{i}");
        }
        for i in 1..=n {
            let _ = write!(s, ",omega_{i}");
        }
        s.push_str(",tip_x,tip_y,n_contacts\n");
        for k in 0..self.len() {
            // `{:e}` of an f64 prints the shortest representation that round-trips exactly.
            let _ = write!(s, "{:e}", self.t[k]);
            for v in &self.theta[k * n..(k + 1) * n] {
                let _ = write!(s, ",{v:e}");
            }
            for v in &self.omega[k * n..(k + 1) * n] {
                let _ = write!(s, ",{v:e}");
            }
            let _ = writeln!(
                s,
                ",{:e},{:e},{}",
                self.tip[k][0], self.tip[k][1], self.n_contacts[k]
            );
        }
        s
    }

    /// Write the CSV to `path`.
    pub fn write_csv(&self, path: &std::path::Path) -> Result<()> {
        std::fs::write(path, self.to_csv_string()).map_err(|e| TrunkError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }
}
