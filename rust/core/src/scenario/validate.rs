//! Every validation rule of trunkrs inputs, in one place: the scenario and its parts (chain,
//! obstacles, contact law, torque, solver and simulation settings, target, planner settings),
//! whatever built them — the TOML parser, `Scenario::replace`, a batch variant, a CLI flag, the
//! scene extractor. Errors are [`TrunkError::InvalidInput`] naming the scenario key and value.

use crate::dynamics::geometry::{joint_positions, link_obstacle_distances, segment_closest};
use crate::error::{Result, TrunkError};
use crate::params::{
    Chain, ContactLaw, ContactModel, MassModel, Obstacle, Sim, SolverSettings, Torque,
};

use super::limits;
use super::{PlanSettings, Scenario, Target, MAX_LINKS};

pub(super) fn invalid<T>(
    key: impl Into<String>,
    value: impl ToString,
    reason: impl Into<String>,
) -> Result<T> {
    Err(TrunkError::invalid(key, value, reason))
}

/// `[a, b, c]` with each number in its shortest exact form.
pub(super) fn fmt_list(v: &[f64]) -> String {
    let items: Vec<String> = v
        .iter()
        .map(|x| {
            let a = x.abs();
            if a != 0.0 && a.is_finite() && !(1e-6..1e21).contains(&a) {
                format!("{x:e}") // 1e300, not 301 digits
            } else {
                x.to_string()
            }
        })
        .collect();
    format!("[{}]", items.join(", "))
}

pub(super) fn list_of(len: usize) -> String {
    format!("a list of {len} values")
}

pub(super) fn check_finite(key: &str, v: f64) -> Result<()> {
    if !v.is_finite() {
        return invalid(key, v, "must be finite");
    }
    Ok(())
}

pub(super) fn check_positive(key: &str, v: f64) -> Result<()> {
    if !(v.is_finite() && v > 0.0) {
        return invalid(key, v, "must be finite and > 0");
    }
    Ok(())
}

pub(super) fn check_non_negative(key: &str, v: f64) -> Result<()> {
    if !(v.is_finite() && v >= 0.0) {
        return invalid(key, v, "must be finite and >= 0");
    }
    Ok(())
}

/// A TOML integer setting that must be at least `min`.
pub(super) fn count(key: &str, v: i64, min: i64) -> Result<usize> {
    if v < min {
        return invalid(key, v, format!("must be >= {min}"));
    }
    usize::try_from(v).or_else(|_| invalid(key, v, "too large"))
}

/// Integer settings are written back as TOML integers (i64).
pub(super) fn check_toml_int(key: &str, v: u64) -> Result<()> {
    if v > i64::MAX as u64 {
        return invalid(key, v, format!("must be <= {} (a TOML integer)", i64::MAX));
    }
    Ok(())
}

/// Finite `[lo, hi]` with lo < hi.
pub(super) fn check_bounds(key: &str, b: [f64; 2]) -> Result<()> {
    check_each(key, &b, check_finite)?;
    if b[0] >= b[1] {
        return invalid(key, fmt_list(&b), "lower bound must be < upper bound");
    }
    Ok(())
}

/// A non-zero, finite direction vector.
pub(super) fn check_direction(key: &str, v: [f64; 2]) -> Result<()> {
    check_each(key, &v, check_finite)?;
    if v[0] == 0.0 && v[1] == 0.0 {
        return invalid(key, fmt_list(&v), "must be a non-zero direction vector");
    }
    Ok(())
}

pub(super) fn model_name(m: MassModel) -> &'static str {
    match m {
        MassModel::Center => "center",
        MassModel::Tip => "tip",
        MassModel::Rod => "rod",
    }
}

/// [`check_positive`] for every entry, the key naming the index (`chain.link_masses[3]`).
pub(super) fn check_positive_each(key: &str, values: &[f64]) -> Result<()> {
    check_each(key, values, check_positive)
}

/// [`check_non_negative`] for every entry.
pub(super) fn check_non_negative_each(key: &str, values: &[f64]) -> Result<()> {
    check_each(key, values, check_non_negative)
}

/// `check` for every entry; an error names the entry (`key[i]`). The entry's key is formatted
/// only for a failing entry: a scenario is validated at every simulation, and formatting every
/// key cost more than a short simulation's setup.
pub(super) fn check_each(
    key: &str,
    values: &[f64],
    check: fn(&str, f64) -> Result<()>,
) -> Result<()> {
    for (i, &v) in values.iter().enumerate() {
        if check(key, v).is_err() {
            check(&format!("{key}[{i}]"), v)?;
        }
    }
    Ok(())
}

pub(super) fn check_len(key: &str, values: &[f64], n: usize) -> Result<()> {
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
    /// Check every field; errors name the field and the offending value.
    pub fn validate(&self) -> Result<()> {
        let n = self.n();
        if n < 1 {
            return Err(TrunkError::invalid("chain.links", n, "must be >= 1"));
        }
        check_positive_each("chain.link_lengths", &self.lengths)?;
        check_len("chain.link_masses", &self.masses, n)?;
        check_positive_each("chain.link_masses", &self.masses)?;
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
        check_non_negative_each("chain.inertias", &self.inertias)?;
        check_len("chain.damping", &self.damping, n)?;
        check_non_negative_each("chain.damping", &self.damping)?;
        check_len("chain.stiffness", &self.stiffness, n)?;
        check_non_negative_each("chain.stiffness", &self.stiffness)?;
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
        if !(self.slip_cap >= 0.0 && self.slip_cap < 1.0) {
            // f = 1 leaves a capped slip with no normal mobility (W_nn − μ σ W_nt = 0).
            return Err(TrunkError::invalid(
                "contact.slip_cap",
                self.slip_cap,
                "must be >= 0 and < 1 (0 = off)",
            ));
        }
        if self.slip_cap > 0.0 && !(self.friction > 0.0 && self.friction.is_finite()) {
            // The cap bounds a finite Coulomb friction; without one nothing slips to cap, and
            // a cap that silently does nothing would mislead.
            return Err(TrunkError::invalid(
                "contact.slip_cap",
                self.slip_cap,
                format!(
                    "acts only with a finite contact.friction > 0 (it is {}); use 0 (off)",
                    self.friction
                ),
            ));
        }
        if self.rigid() && self.friction.is_infinite() {
            // A stuck rigid contact that would have to pull while its release drives the point
            // into the obstacle has no rigid motion at μ = inf (the Fig. 1 scene reaches that
            // state at t = 0.303 s); a finite μ lets it slip. Refused here, before any step.
            return Err(TrunkError::invalid(
                "contact.friction",
                self.friction,
                "uncapped friction needs contact.model = \"penalty\": with contact.model = \
                 \"rigid\" a stuck contact can reach a state with no rigid motion; use a finite friction \
                 (the default 10 sticks in the paper's scenes)",
            ));
        }
        Ok(())
    }
}

impl Torque {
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

/// A contact model by its scenario name (`contact.model`, `plan.contact_model`): `"penalty"`
/// or `"rigid"`, exactly as the TOML file spells them. For the doors that take a string (the
/// Python keywords); an error names `key` and the quoted value.
pub fn contact_model_named(key: &str, name: &str) -> Result<ContactModel> {
    match name {
        "penalty" => Ok(ContactModel::Penalty),
        "rigid" => Ok(ContactModel::Rigid),
        _ => invalid(key, format!("{name:?}"), "must be \"penalty\" or \"rigid\""),
    }
}

/// An integrator relative tolerance (`sim.rtol`, `plan.rtol`): in (0, 1).
pub(super) fn check_rtol(key: &str, v: f64) -> Result<()> {
    if !(v.is_finite() && v > 0.0 && v < 1.0) {
        return invalid(key, v, "must be in (0, 1)");
    }
    Ok(())
}

/// An integrator absolute tolerance (`sim.atol`, `plan.atol`): finite and > 0.
pub(super) fn check_atol(key: &str, v: f64) -> Result<()> {
    if !(v.is_finite() && v > 0.0) {
        return invalid(key, v, "must be finite and > 0");
    }
    Ok(())
}

impl SolverSettings {
    /// Validate tolerances and budget.
    pub fn validate(&self) -> Result<()> {
        check_rtol("sim.rtol", self.rtol)?;
        check_atol("sim.atol", self.atol)?;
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

impl Target {
    /// Check the target on its own (the window against the simulation is checked by the scenario).
    pub fn validate(&self) -> Result<()> {
        check_finite("target.x", self.x)?;
        check_finite("target.y", self.y)?;
        if let Some(v) = self.velocity {
            check_direction("target.velocity", v)?;
        }
        if let Some(v) = self.orientation {
            check_direction("target.orientation", v)?;
        }
        if let Some(w) = self.window {
            check_each("target.window", &w, check_finite)?;
            if !(w[0] >= 0.0 && w[0] < w[1]) {
                return invalid("target.window", fmt_list(&w), "must satisfy 0 <= t0 < t1");
            }
        }
        if let Some(w) = self.direction_weight {
            if !(w.is_finite() && w >= 0.0) {
                return invalid("target.direction_weight", w, "must be finite and >= 0");
            }
        }
        Ok(())
    }
}

impl PlanSettings {
    /// Check every setting; errors name the `plan.*` key and the value.
    pub fn validate(&self) -> Result<()> {
        if self.population < 2 {
            return invalid("plan.population", self.population, "must be >= 2");
        }
        check_toml_int("plan.population", self.population as u64)?;
        if self.generations < 1 {
            return invalid("plan.generations", self.generations, "must be >= 1");
        }
        check_toml_int("plan.generations", self.generations as u64)?;
        if self.stall_generations < 1 {
            return invalid(
                "plan.stall_generations",
                self.stall_generations,
                "must be >= 1",
            );
        }
        check_toml_int("plan.stall_generations", self.stall_generations as u64)?;
        check_non_negative("plan.stall_tolerance", self.stall_tolerance)?;
        check_non_negative("plan.goal", self.goal)?;
        if let Some(e) = self.elite_count {
            if e >= self.population {
                return invalid(
                    "plan.elite_count",
                    e,
                    format!("must be < plan.population ({})", self.population),
                );
            }
        }
        let c = self.crossover_fraction;
        if !(c.is_finite() && (0.0..=1.0).contains(&c)) {
            return invalid("plan.crossover_fraction", c, "must be in [0, 1]");
        }
        check_toml_int("plan.seed", self.seed)?;
        check_non_negative("plan.min_abs_torque", self.min_abs_torque)?;
        check_bounds("plan.torque_bounds", self.torque_bounds)?;
        let [lo, hi] = self.torque_bounds;
        let m = self.min_abs_torque;
        if !(hi >= m || lo <= -m) {
            return invalid(
                "plan.torque_bounds",
                fmt_list(&self.torque_bounds),
                format!("contains no torque with |tau| >= plan.min_abs_torque ({m})"),
            );
        }
        check_bounds("plan.angle_bounds", self.angle_bounds)?;
        check_bounds("plan.radius_bounds", self.radius_bounds)?;
        if self.radius_bounds[0] <= 0.0 {
            return invalid(
                "plan.radius_bounds",
                fmt_list(&self.radius_bounds),
                "radii must be > 0",
            );
        }
        for (i, b) in self.position_bounds.iter().enumerate() {
            if check_bounds("plan.position_bounds", *b).is_err() {
                check_bounds(&format!("plan.position_bounds[{i}]"), *b)?;
            }
        }
        // The screening tolerances follow `sim.rtol` / `sim.atol`'s rules.
        if let Some(r) = self.rtol {
            check_rtol("plan.rtol", r)?;
        }
        if let Some(a) = self.atol {
            check_atol("plan.atol", a)?;
        }
        Ok(())
    }
}

impl Scenario {
    /// Check the whole scenario (called by the parsers; use it again after editing a scenario in
    /// code). Errors name the scenario key and the offending value.
    pub fn validate(&self) -> Result<()> {
        self.chain.validate()?;
        let n = self.chain.n();
        if n > MAX_LINKS {
            return invalid("chain.links", n, format!("must be <= {MAX_LINKS}"));
        }
        self.check_mass_model()?;
        self.check_start_values()?;
        self.torque.validate()?;
        self.contact.validate()?;
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate(i)?;
        }
        self.check_roles()?;
        self.sim.validate()?;
        if self.sim.output_dt > self.sim.duration {
            return invalid(
                "sim.output_dt",
                self.sim.output_dt,
                format!("must be <= sim.duration ({} s)", self.sim.duration),
            );
        }
        check_toml_int("sim.max_steps", self.sim.solver.max_steps as u64)?;
        let samples = (self.sim.duration / self.sim.output_dt).floor() + 1.0;
        let values = samples * (2 * n + 3) as f64;
        if values > limits::MAX_OUTPUT_VALUES {
            return invalid(
                "sim.output_dt",
                self.sim.output_dt,
                format!(
                    "{samples:.0} samples of {n} links are {values:.2e} stored numbers, more than \
                     the cap of {:.0e} (0.8 GB); use a larger sim.output_dt or a shorter \
                     sim.duration",
                    limits::MAX_OUTPUT_VALUES
                ),
            );
        }
        if let Some(t) = &self.target {
            t.validate()?;
            if let Some(w) = t.window {
                if w[0] >= self.sim.duration {
                    return invalid(
                        "target.window",
                        fmt_list(&w),
                        format!("starts at or after sim.duration ({} s)", self.sim.duration),
                    );
                }
            }
        }
        self.plan.validate()?;
        self.check_start_pose()?;
        self.check_angle_bounds_feasible()?;
        Ok(())
    }

    fn check_mass_model(&self) -> Result<()> {
        let model = self.mass_model;
        let ch = &self.chain;
        for i in 0..ch.n() {
            let c = model.com_fraction();
            if ch.com_fractions[i] != c {
                return invalid(
                    format!("chain.com_fractions[{i}]"),
                    ch.com_fractions[i],
                    format!(
                        "does not match chain.mass_model = \"{}\" ({c}); build the chain with \
                         Chain::from_links",
                        model_name(model)
                    ),
                );
            }
            let want = model.inertia(ch.masses[i], ch.lengths[i]);
            if (ch.inertias[i] - want).abs() > 1e-9 * want.abs() {
                return invalid(
                    format!("chain.inertias[{i}]"),
                    ch.inertias[i],
                    format!(
                        "does not match chain.mass_model = \"{}\" ({want}); build the chain with \
                         Chain::from_links",
                        model_name(model)
                    ),
                );
            }
        }
        Ok(())
    }

    fn check_start_values(&self) -> Result<()> {
        let n = self.chain.n();
        let s = &self.start;
        if s.angles.len() != n {
            return invalid(
                "start.angles",
                list_of(s.angles.len()),
                format!("must have one value per link ({n})"),
            );
        }
        if s.rates.len() != n {
            return invalid(
                "start.rates",
                list_of(s.rates.len()),
                format!("must have one value per link ({n})"),
            );
        }
        check_each("start.angles", &s.angles, check_finite)?;
        check_each("start.rates", &s.rates, check_finite)?;
        Ok(())
    }

    /// Obstacle roles: never both movable and avoid, and position
    /// bounds that leave some place for a movable obstacle off the base.
    fn check_roles(&self) -> Result<()> {
        // Roles beyond the obstacle count (a layout with fewer obstacles given to simulate)
        // are ignored: roles go by index.
        for i in 0..self.obstacles.len() {
            let role = self.role(i);
            if role.movable && role.avoid {
                return invalid(
                    format!("obstacle[{i}].avoid"),
                    true,
                    "an obstacle cannot be both movable and avoid (a gate stays where the file \
                     puts it)",
                );
            }
        }
        if (0..self.obstacles.len()).any(|i| self.role(i).movable) {
            // The farthest admissible centre from the base (at the origin): if even it lies
            // within the smallest radius (plus thickness) of the base, no layout is admissible.
            let [[x0, x1], [y0, y1]] = self.plan.position_bounds;
            let far = x0.abs().max(x1.abs()).hypot(y0.abs().max(y1.abs()));
            let reach = self.plan.radius_bounds[0] + self.chain.thickness;
            if far <= reach {
                return invalid(
                    "plan.position_bounds",
                    format!("[[{x0}, {x1}], [{y0}, {y1}]]"),
                    format!(
                        "every admissible centre puts a movable obstacle of radius >= \
                         plan.radius_bounds[0] ({}) on the base at the origin",
                        self.plan.radius_bounds[0]
                    ),
                );
            }
        }
        Ok(())
    }

    /// No link of the start pose may be closer to an obstacle centre than radius + thickness.
    /// An obstacle covering the base joint is the obstacle's fault, not the start angle's (no
    /// start pose avoids it).
    fn check_start_pose(&self) -> Result<()> {
        for (j, o) in self.obstacles.iter().enumerate() {
            let r = o.radius + self.chain.thickness;
            let d = o.x.hypot(o.y);
            if d < r {
                return invalid(
                    format!("obstacle[{j}]"),
                    format!("(x = {}, y = {}, radius = {})", o.x, o.y, o.radius),
                    format!(
                        "covers the base joint at the origin (centre distance {d:.6} m < radius \
                         + thickness {r} m), so no start pose is free of it"
                    ),
                );
            }
        }
        let angles = &self.start.angles;
        let joints = joint_positions(&self.chain.lengths, angles);
        let straight = angles.iter().all(|&a| a == angles[0]);
        for (i, j, dist) in link_obstacle_distances(&joints, &self.obstacles) {
            let r = self.obstacles[j].radius + self.chain.thickness;
            if dist < r {
                let (key, value) = if straight {
                    ("start.angle", angles[0])
                } else {
                    ("start.angles", angles[i])
                };
                return invalid(
                    key,
                    value,
                    format!(
                        "the start pose puts link {i} (0-based) inside obstacle[{j}]: closest \
                         distance {dist:.6} m < radius + thickness {r} m"
                    ),
                );
            }
        }
        Ok(())
    }

    /// With obstacles, at least one straight-chain start angle inside `plan.angle_bounds` must be
    /// free of them (checked on a grid of 4097 angles).
    fn check_angle_bounds_feasible(&self) -> Result<()> {
        if self.obstacles.is_empty() {
            return Ok(());
        }
        const SAMPLES: usize = 4096;
        let [lo, hi] = self.plan.angle_bounds;
        let len = self.chain.total_length();
        let h = self.chain.thickness;
        let free = (0..=SAMPLES).any(|k| {
            let a = lo + (hi - lo) * k as f64 / SAMPLES as f64;
            let tip = [len * a.cos(), len * a.sin()];
            self.obstacles
                .iter()
                .all(|o| segment_closest([0.0, 0.0], tip, [o.x, o.y]).dist >= o.radius + h)
        });
        if !free {
            return invalid(
                "plan.angle_bounds",
                fmt_list(&self.plan.angle_bounds),
                "every straight start angle in these bounds puts the chain inside an obstacle",
            );
        }
        Ok(())
    }
}
