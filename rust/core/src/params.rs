//! Physical parameters of the chain, its obstacles, the contact law and the base torque (docs/model.md).
//! All quantities in SI units: m, kg, kg·m², N·m·s/rad, N·m/rad, N/m, N·s/m, s, rad.

use crate::error::{Result, TrunkError};
use serde::{Deserialize, Serialize};

/// Where each link's mass sits (docs/model.md, "Links and mass models").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum MassModel {
    /// Point mass at the link centre, no rotational inertia (the paper's text; the default).
    #[default]
    Center,
    /// Point mass at the distal end of the link (what the paper's printed matrices correspond to).
    Tip,
    /// Uniform slender rod: mass at the centre, inertia m L² / 12.
    Rod,
}

impl MassModel {
    /// Fraction of the link length from the proximal joint to the centre of mass.
    pub fn com_fraction(self) -> f64 {
        match self {
            MassModel::Center | MassModel::Rod => 0.5,
            MassModel::Tip => 1.0,
        }
    }
    /// Rotational inertia about the centre of mass, kg·m².
    pub fn inertia(self, mass_kg: f64, length_m: f64) -> f64 {
        match self {
            MassModel::Rod => mass_kg * length_m * length_m / 12.0,
            _ => 0.0,
        }
    }
}

/// The N-link chain. All vectors have length N; index 0 is the base link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Chain {
    /// Link lengths `L_i`, m.
    pub lengths: Vec<f64>,
    /// Link masses `m_i`, kg.
    pub masses: Vec<f64>,
    /// Centre-of-mass position as a fraction `c_i` of the link length from its proximal joint.
    pub com_fractions: Vec<f64>,
    /// Rotational inertia about the centre of mass `I_i`, kg·m².
    pub inertias: Vec<f64>,
    /// Joint damping `b_i` (joint i joins link i-1, or the ground for i = 0, to link i), N·m·s/rad.
    pub damping: Vec<f64>,
    /// Joint stiffness `k_i`, N·m/rad.
    pub stiffness: Vec<f64>,
    /// Rest angle `phi_i` of joint i (relative angle at which its spring is relaxed), rad.
    pub rest_angles: Vec<f64>,
    /// Link radius added to every obstacle radius for contact, m.
    pub thickness: f64,
}

fn check_positive(key: &str, values: &[f64]) -> Result<()> {
    for (i, &v) in values.iter().enumerate() {
        if !v.is_finite() || v <= 0.0 {
            return Err(TrunkError::invalid(
                format!("{key}[{i}]"),
                v,
                "must be finite and > 0",
            ));
        }
    }
    Ok(())
}

fn check_non_negative(key: &str, values: &[f64]) -> Result<()> {
    for (i, &v) in values.iter().enumerate() {
        if !v.is_finite() || v < 0.0 {
            return Err(TrunkError::invalid(
                format!("{key}[{i}]"),
                v,
                "must be finite and >= 0",
            ));
        }
    }
    Ok(())
}

fn check_len(key: &str, values: &[f64], n: usize) -> Result<()> {
    if values.len() != n {
        return Err(TrunkError::invalid(
            key,
            format!("a list of {} values", values.len()),
            format!("must have one value per link ({n})"),
        ));
    }
    Ok(())
}

impl Chain {
    /// Chain of `n` equal links from totals and a mass model.
    pub fn uniform(
        n: usize,
        total_length_m: f64,
        total_mass_kg: f64,
        model: MassModel,
        damping: f64,
        stiffness: f64,
    ) -> Result<Chain> {
        if n < 1 {
            return Err(TrunkError::invalid("chain.links", n, "must be >= 1"));
        }
        let l = total_length_m / n as f64;
        let m = total_mass_kg / n as f64;
        Chain::from_links(
            vec![l; n],
            vec![m; n],
            model,
            vec![damping; n],
            vec![stiffness; n],
            0.0,
        )
    }

    /// Chain from per-link lengths and masses (tapered trunks).
    pub fn from_links(
        lengths: Vec<f64>,
        masses: Vec<f64>,
        model: MassModel,
        damping: Vec<f64>,
        stiffness: Vec<f64>,
        thickness: f64,
    ) -> Result<Chain> {
        let n = lengths.len();
        let com = vec![model.com_fraction(); n];
        let inertias = lengths
            .iter()
            .zip(&masses)
            .map(|(&l, &m)| model.inertia(m, l))
            .collect();
        let chain = Chain {
            lengths,
            masses,
            com_fractions: com,
            inertias,
            damping,
            stiffness,
            rest_angles: vec![0.0; n],
            thickness,
        };
        chain.validate()?;
        Ok(chain)
    }

    /// Number of links N.
    pub fn n(&self) -> usize {
        self.lengths.len()
    }

    /// Total length, m.
    pub fn total_length(&self) -> f64 {
        self.lengths.iter().sum()
    }

    /// Check every field; errors name the field and the offending value.
    pub fn validate(&self) -> Result<()> {
        let n = self.n();
        if n < 1 {
            return Err(TrunkError::invalid("chain.links", n, "must be >= 1"));
        }
        check_positive("chain.link_lengths", &self.lengths)?;
        check_len("chain.link_masses", &self.masses, n)?;
        check_positive("chain.link_masses", &self.masses)?;
        check_len("chain.com_fractions", &self.com_fractions, n)?;
        for (i, &c) in self.com_fractions.iter().enumerate() {
            if !(c.is_finite() && c > 0.0 && c <= 1.0) {
                return Err(TrunkError::invalid(
                    format!("chain.com_fractions[{i}]"),
                    c,
                    "must be in (0, 1]",
                ));
            }
        }
        check_len("chain.inertias", &self.inertias, n)?;
        check_non_negative("chain.inertias", &self.inertias)?;
        check_len("chain.damping", &self.damping, n)?;
        check_non_negative("chain.damping", &self.damping)?;
        check_len("chain.stiffness", &self.stiffness, n)?;
        check_non_negative("chain.stiffness", &self.stiffness)?;
        check_len("chain.rest_angles", &self.rest_angles, n)?;
        for (i, &v) in self.rest_angles.iter().enumerate() {
            if !v.is_finite() {
                return Err(TrunkError::invalid(
                    format!("chain.rest_angles[{i}]"),
                    v,
                    "must be finite",
                ));
            }
        }
        if !self.thickness.is_finite() || self.thickness < 0.0 {
            return Err(TrunkError::invalid(
                "chain.thickness",
                self.thickness,
                "must be finite and >= 0",
            ));
        }
        Ok(())
    }
}

/// A fixed circular obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Obstacle {
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Radius, m.
    pub radius: f64,
}

impl Obstacle {
    /// Validate the obstacle at position `index` in the scenario.
    pub fn validate(&self, index: usize) -> Result<()> {
        for (name, v) in [("x", self.x), ("y", self.y)] {
            if !v.is_finite() {
                return Err(TrunkError::invalid(
                    format!("obstacle[{index}].{name}"),
                    v,
                    "must be finite",
                ));
            }
        }
        if !self.radius.is_finite() || self.radius <= 0.0 {
            return Err(TrunkError::invalid(
                format!("obstacle[{index}].radius"),
                self.radius,
                "must be finite and > 0",
            ));
        }
        Ok(())
    }
}

/// The contact law of docs/model.md: normal and tangential spring-damper, Coulomb cap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactLaw {
    /// Spring constant k, N/m (normal and tangential). Paper: 5e6.
    pub stiffness: f64,
    /// Damping constant c, N·s/m (normal and tangential). Paper: 5e4.
    pub damping: f64,
    /// Friction coefficient μ: 1 sticks in practice, 0 frictionless, `f64::INFINITY` uncapped.
    pub friction: f64,
}

impl Default for ContactLaw {
    fn default() -> Self {
        ContactLaw {
            stiffness: 5e6,
            damping: 5e4,
            friction: 1.0,
        }
    }
}

impl ContactLaw {
    /// Validate the law.
    pub fn validate(&self) -> Result<()> {
        if !self.stiffness.is_finite() || self.stiffness <= 0.0 {
            return Err(TrunkError::invalid(
                "contact.stiffness",
                self.stiffness,
                "must be finite and > 0",
            ));
        }
        if !self.damping.is_finite() || self.damping < 0.0 {
            return Err(TrunkError::invalid(
                "contact.damping",
                self.damping,
                "must be finite and >= 0",
            ));
        }
        if self.friction.is_nan() || self.friction < 0.0 {
            return Err(TrunkError::invalid(
                "contact.friction",
                self.friction,
                "must be >= 0 (inf = uncapped)",
            ));
        }
        Ok(())
    }
}

/// The base torque `tau(t)` between the ground and link 1, N·m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Torque {
    /// The same torque for all time (the paper).
    Constant(f64),
    /// Piecewise-linear through `(times[i], values[i])`, held at the end values outside.
    /// Also how a recorded drive log is replayed.
    Piecewise { times: Vec<f64>, values: Vec<f64> },
}

impl Torque {
    /// Torque at time `t` (s), N·m.
    pub fn at(&self, t: f64) -> f64 {
        match self {
            Torque::Constant(v) => *v,
            Torque::Piecewise { times, values } => {
                let n = times.len();
                if t <= times[0] {
                    return values[0];
                }
                if t >= times[n - 1] {
                    return values[n - 1];
                }
                // First index with times[k] > t; the segment is [k-1, k].
                let k = times.partition_point(|&x| x <= t);
                let (t0, t1) = (times[k - 1], times[k]);
                let w = (t - t0) / (t1 - t0);
                values[k - 1] + w * (values[k] - values[k - 1])
            }
        }
    }

    /// Breakpoints inside (t0, t1): the integrator restarts there because the torque's slope jumps.
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Torque::Constant(_) => Vec::new(),
            Torque::Piecewise { times, .. } => times.clone(),
        }
    }

    /// Validate the profile.
    pub fn validate(&self) -> Result<()> {
        match self {
            Torque::Constant(v) => {
                if !v.is_finite() {
                    return Err(TrunkError::invalid("torque.value", v, "must be finite"));
                }
            }
            Torque::Piecewise { times, values } => {
                if times.is_empty() {
                    return Err(TrunkError::invalid(
                        "torque.times",
                        "[]",
                        "needs at least one point",
                    ));
                }
                if times.len() != values.len() {
                    return Err(TrunkError::invalid(
                        "torque.values",
                        format!("a list of {} values", values.len()),
                        format!("must have as many values as torque.times ({})", times.len()),
                    ));
                }
                for (i, (&t, &v)) in times.iter().zip(values).enumerate() {
                    if !t.is_finite() {
                        return Err(TrunkError::invalid(
                            format!("torque.times[{i}]"),
                            t,
                            "must be finite",
                        ));
                    }
                    if !v.is_finite() {
                        return Err(TrunkError::invalid(
                            format!("torque.values[{i}]"),
                            v,
                            "must be finite",
                        ));
                    }
                    if i > 0 && t <= times[i - 1] {
                        return Err(TrunkError::invalid(
                            format!("torque.times[{i}]"),
                            t,
                            "times must be strictly increasing",
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

/// Initial state: absolute link angles (rad, from +x, CCW) and rates (rad/s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Start {
    pub angles: Vec<f64>,
    pub rates: Vec<f64>,
}

impl Start {
    /// A straight chain at `angle` rad, at rest.
    pub fn straight(n: usize, angle: f64) -> Start {
        Start {
            angles: vec![angle; n],
            rates: vec![0.0; n],
        }
    }
}

/// Which implicit integrator to use (docs/integrator.md compares them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// L-stable SDIRK of order 4 with a fresh Jacobian per stage (the default).
    #[default]
    Sdirk4,
    /// Radau IIA of order 5 with simplified Newton (SciPy's algorithm).
    Radau5,
}

/// Integrator settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SolverSettings {
    /// The integrator.
    pub method: Method,
    /// Relative tolerance of the local error test.
    pub rtol: f64,
    /// Absolute tolerance on angles (rad); rates use `atol` × `rate_scale`.
    pub atol: f64,
    /// Largest step, s (0 = no limit other than the output grid).
    pub max_step: f64,
    /// Step budget (accepted + rejected) per simulation.
    pub max_steps: usize,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            method: Method::Sdirk4,
            rtol: 1e-6,
            atol: 1e-7,
            max_step: 0.0,
            max_steps: 200_000,
        }
    }
}

impl SolverSettings {
    /// Validate tolerances and budget.
    pub fn validate(&self) -> Result<()> {
        if !(self.rtol.is_finite() && self.rtol > 0.0 && self.rtol < 1.0) {
            return Err(TrunkError::invalid(
                "sim.rtol",
                self.rtol,
                "must be in (0, 1)",
            ));
        }
        if !(self.atol.is_finite() && self.atol > 0.0) {
            return Err(TrunkError::invalid(
                "sim.atol",
                self.atol,
                "must be finite and > 0",
            ));
        }
        if !(self.max_step.is_finite() && self.max_step >= 0.0) {
            return Err(TrunkError::invalid(
                "sim.max_step",
                self.max_step,
                "must be finite and >= 0",
            ));
        }
        if self.max_steps == 0 {
            return Err(TrunkError::invalid("sim.max_steps", 0, "must be >= 1"));
        }
        Ok(())
    }
}

/// What to simulate for how long, and how finely to report it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sim {
    /// Simulated time, s.
    pub duration: f64,
    /// Sample interval of the returned trajectory, s.
    pub output_dt: f64,
    /// In-plane gravity (gx, gy), m/s²; zero for the paper's horizontal plane.
    pub gravity: [f64; 2],
    /// Integrator settings.
    pub solver: SolverSettings,
}

impl Default for Sim {
    fn default() -> Self {
        Sim {
            duration: 0.5,
            output_dt: 1e-3,
            gravity: [0.0, 0.0],
            solver: SolverSettings::default(),
        }
    }
}

impl Sim {
    /// Validate duration, sampling, gravity and solver settings.
    pub fn validate(&self) -> Result<()> {
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(TrunkError::invalid(
                "sim.duration",
                self.duration,
                "must be finite and > 0",
            ));
        }
        if !(self.output_dt.is_finite() && self.output_dt > 0.0) {
            return Err(TrunkError::invalid(
                "sim.output_dt",
                self.output_dt,
                "must be finite and > 0",
            ));
        }
        let samples = self.duration / self.output_dt;
        if samples > crate::scenario::limits::MAX_OUTPUT_SAMPLES {
            return Err(TrunkError::invalid(
                "sim.output_dt",
                self.output_dt,
                format!(
                    "gives {samples:.3e} output samples, more than the cap of {:.0e}; use a \
                     larger sim.output_dt or a shorter sim.duration",
                    crate::scenario::limits::MAX_OUTPUT_SAMPLES
                ),
            ));
        }
        for (i, g) in self.gravity.iter().enumerate() {
            if !g.is_finite() {
                return Err(TrunkError::invalid(
                    format!("sim.gravity[{i}]"),
                    g,
                    "must be finite",
                ));
            }
        }
        self.solver.validate()
    }
}
