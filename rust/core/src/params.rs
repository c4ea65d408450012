//! Physical parameters of the chain, its obstacles, the contact law and the base torque
//! (docs/model.md). All quantities in SI units: m, kg, kg·m², N·m·s/rad, N·m/rad, N/m, N·s/m, s,
//! rad. The types only: their `validate` methods live with every other check in
//! `scenario/validate.rs`, the one validation module.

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

/// How contact is modelled (docs/model.md "Contact law" and "Rigid contact").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactModel {
    /// The paper's stiff spring-damper with a Coulomb cap (the reference).
    #[default]
    Penalty,
    /// Its rigid limit: a unilateral constraint with Coulomb friction and a plastic impact.
    Rigid,
}

/// The contact law of docs/model.md: normal and tangential spring-damper, Coulomb cap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactLaw {
    /// Spring constant k, N/m (normal and tangential). Paper: 5e6.
    pub stiffness: f64,
    /// Damping constant c, N·s/m (normal and tangential). Paper: 5e4.
    pub damping: f64,
    /// Friction coefficient μ: 10 (the default) sticks in the paper's scenes, 0 is
    /// frictionless, `f64::INFINITY` uncapped (penalty model only). The paper has no friction
    /// coefficient: its tangential spring-damper holds the contact point (docs/defaults.md).
    pub friction: f64,
    /// Penalty (k, c above) or rigid (k and c unused).
    #[serde(default)]
    pub model: ContactModel,
    /// Slip cap f, 0 ≤ f < 1 (0 = off): a contact's friction coefficient is lowered to
    /// `min(μ, f W_nn / (σ W_nt))` where the friction force along −σ t would move the contact
    /// point into the obstacle (`σ W_nt > 0`, W = J M⁻¹ Jᵀ of the contact point), so that no slip
    /// reaches Painlevé's case `W_nn − μ σ W_nt < 0` (`dynamics::contact::capped_friction`).
    #[serde(default)]
    pub slip_cap: f64,
}

impl ContactLaw {
    /// Is this the rigid contact model?
    #[inline]
    pub fn rigid(&self) -> bool {
        self.model == ContactModel::Rigid
    }
}

/// The default friction coefficient μ: the smallest round value at which the paper's scenes stick
/// in both contact models (docs/defaults.md "Friction").
pub const DEFAULT_FRICTION: f64 = 10.0;

impl Default for ContactLaw {
    fn default() -> Self {
        ContactLaw {
            stiffness: 5e6,
            damping: 5e4,
            friction: DEFAULT_FRICTION,
            model: ContactModel::Penalty,
            slip_cap: 0.0,
        }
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
    /// Torque at time `t` (s), N·m. Total: a NaN `t` (a diverging integration) gives NaN,
    /// which the integrator reports as divergence, never an index out of bounds.
    pub fn at(&self, t: f64) -> f64 {
        match self {
            Torque::Constant(v) => *v,
            Torque::Piecewise { times, values } => {
                let (Some(&first), Some(&last)) = (times.first(), times.last()) else {
                    return f64::NAN;
                };
                if t.is_nan() {
                    return f64::NAN;
                }
                if t <= first {
                    return values[0];
                }
                if t >= last {
                    return values[values.len() - 1];
                }
                // First index with times[k] > t; the segment is [k-1, k] (1 <= k < n here).
                let k = times.partition_point(|&x| x <= t).clamp(1, times.len() - 1);
                let (t0, t1) = (times[k - 1], times[k]);
                let w = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
                // (1 - w) v0 + w v1 stays finite for finite values, where v0 + w (v1 - v0)
                // overflows when the values are near ±f64::MAX.
                (1.0 - w) * values[k - 1] + w * values[k]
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
    /// L-stable SDIRK of order 4, stage order 1 (Hairer & Wanner).
    Sdirk4,
    /// Radau IIA of order 5 with simplified Newton (SciPy's algorithm).
    Radau5,
    /// ESDIRK of order 4 with stage order 2 (Kennedy & Carpenter's ESDIRK4(3)6L[2]SA), the
    /// default.
    #[default]
    Esdirk4,
    /// Variable-order BDF (NDF, orders 1-5, SciPy's algorithm) in every phase.
    Bdf,
    /// BDF while no contact is active, ESDIRK4 while one is (integrator/phases.rs).
    Auto,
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
            method: Method::Esdirk4,
            rtol: 1e-6,
            atol: 1e-7,
            max_step: 0.0,
            max_steps: 200_000,
        }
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
