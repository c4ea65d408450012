//! The scenario file (docs/scenario.md): parsing, validation and canonical writing.
//!
//! A scenario is a TOML document with the tables `[chain]` (required), `[start]`, `[torque]`,
//! `[contact]`, `[[obstacle]]`, `[sim]`, `[target]` and `[plan]`. Syntax errors, unknown keys and
//! wrong types are [`TrunkError::Parse`] errors whose message starts with the dotted key path
//! (`chain.link_masses[3]: invalid type: ...`); every semantic problem is a
//! [`TrunkError::InvalidInput`] naming the key path and the offending value.
//!
//! Decisions the schema leaves open:
//! - `chain.length` (or `chain.link_lengths`) has no default; `chain.links` may be omitted when
//!   `chain.link_lengths` is given (and must agree with it when both are).
//! - `torque.times`/`torque.values` with `kind = "constant"` (the default kind), or `torque.value`
//!   with `kind = "piecewise"`, are errors rather than silently ignored.
//! - `sim.output_dt` must not exceed `sim.duration`; a `target.window` must start before
//!   `sim.duration`.
//! - Integer settings must fit a TOML integer (≤ 2^63 − 1), so that every valid scenario can be
//!   written back; `chain.links` is at most [`MAX_LINKS`].
//! - With obstacles present, `plan.angle_bounds` must contain at least one straight-chain start
//!   angle that does not put the chain inside an obstacle (checked on a fine grid).

pub mod limits;
mod locate;
mod raw;

use crate::error::{Result, TrunkError};
use crate::geometry::{joint_positions, segment_closest};
use crate::params::{Chain, ContactLaw, MassModel, Obstacle, Sim, SolverSettings, Start, Torque};
use raw::{
    Friction, Num, RawChain, RawContact, RawObstacle, RawPlan, RawScenario, RawSim, RawStart,
    RawTarget, RawTorque, TorqueKind, Two,
};
use serde::{Deserialize, Serialize};
use std::path::Path;

pub use limits::MAX_LINKS;

/// Default total chain mass, kg (docs/defaults.md: about 3 g per link for the paper's 10 links).
pub const DEFAULT_MASS: f64 = 0.03;
/// Default joint damping, N·m·s/rad (docs/defaults.md).
pub const DEFAULT_DAMPING: f64 = 5e-3;
/// Default start angle of the straight chain, rad (−15°; docs/scenario.md).
pub const DEFAULT_START_ANGLE: f64 = -0.2618;
/// Default constant base torque, N·m (docs/scenario.md).
pub const DEFAULT_TORQUE: f64 = 0.085;

/// A complete, validated scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    pub chain: Chain,
    pub start: Start,
    pub torque: Torque,
    pub contact: ContactLaw,
    pub obstacles: Vec<Obstacle>,
    pub sim: Sim,
    pub target: Option<Target>,
    pub plan: PlanSettings,
    /// The mass model the chain's centre-of-mass fractions and inertias were built with.
    pub mass_model: MassModel,
}

/// What the planner aims the tip at.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// Target tip position x, m.
    pub x: f64,
    /// Target tip position y, m.
    pub y: f64,
    /// Desired direction of the tip velocity (any non-zero length).
    pub velocity: Option<[f64; 2]>,
    /// Desired direction of the last link (any non-zero length).
    pub orientation: Option<[f64; 2]>,
    /// Time window `[t0, t1]`, s, in which the target is to be reached.
    pub window: Option<[f64; 2]>,
}

/// Genetic-algorithm settings (defaults are the paper's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanSettings {
    pub population: usize,
    pub generations: usize,
    /// Stop after this many generations without an improvement larger than `stall_tolerance`.
    pub stall_generations: usize,
    pub stall_tolerance: f64,
    /// Individuals copied unchanged; `None` = ceil(0.05 × population).
    pub elite_count: Option<usize>,
    pub crossover_fraction: f64,
    pub seed: u64,
    /// Smallest admissible |tau|, N·m (the paper's |tau| > 0.02).
    pub min_abs_torque: f64,
    /// Torque bounds, N·m.
    pub torque_bounds: [f64; 2],
    /// Start-angle bounds, rad.
    pub angle_bounds: [f64; 2],
    /// Obstacle radius bounds for movable obstacles, m.
    pub radius_bounds: [f64; 2],
    /// `[[xmin, xmax], [ymin, ymax]]` for movable obstacle centres, m.
    pub position_bounds: [[f64; 2]; 2],
}

// 3.1416 is the paper's bound, not an approximation of π.
#[allow(clippy::approx_constant)]
impl Default for PlanSettings {
    fn default() -> Self {
        PlanSettings {
            population: 50,
            generations: 500,
            stall_generations: 50,
            stall_tolerance: 1e-6,
            elite_count: None,
            crossover_fraction: 0.8,
            seed: 1,
            min_abs_torque: 0.02,
            torque_bounds: [-0.1, 0.1],
            angle_bounds: [-3.1416, 3.1416],
            radius_bounds: [0.005, 0.05],
            position_bounds: [[-0.4, 0.4], [-0.4, 0.4]],
        }
    }
}

fn invalid<T>(
    key: impl Into<String>,
    value: impl ToString,
    reason: impl Into<String>,
) -> Result<T> {
    Err(TrunkError::invalid(key, value, reason))
}

/// `[a, b, c]` with each number in its shortest exact form.
fn fmt_list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| x.to_string()).collect();
    format!("[{}]", items.join(", "))
}

fn list_of(len: usize) -> String {
    format!("a list of {len} values")
}

fn check_finite(key: &str, v: f64) -> Result<()> {
    if !v.is_finite() {
        return invalid(key, v, "must be finite");
    }
    Ok(())
}

fn check_positive(key: &str, v: f64) -> Result<()> {
    if !(v.is_finite() && v > 0.0) {
        return invalid(key, v, "must be finite and > 0");
    }
    Ok(())
}

fn check_non_negative(key: &str, v: f64) -> Result<()> {
    if !(v.is_finite() && v >= 0.0) {
        return invalid(key, v, "must be finite and >= 0");
    }
    Ok(())
}

/// A TOML integer setting that must be at least `min`.
fn count(key: &str, v: i64, min: i64) -> Result<usize> {
    if v < min {
        return invalid(key, v, format!("must be >= {min}"));
    }
    usize::try_from(v).or_else(|_| invalid(key, v, "too large"))
}

/// Integer settings are written back as TOML integers (i64).
fn check_toml_int(key: &str, v: u64) -> Result<()> {
    if v > i64::MAX as u64 {
        return invalid(key, v, format!("must be <= {} (a TOML integer)", i64::MAX));
    }
    Ok(())
}

fn to_i64(v: u64) -> i64 {
    i64::try_from(v).unwrap_or(i64::MAX)
}

/// Finite `[lo, hi]` with lo < hi.
fn check_bounds(key: &str, b: [f64; 2]) -> Result<()> {
    for (i, v) in b.iter().enumerate() {
        check_finite(&format!("{key}[{i}]"), *v)?;
    }
    if b[0] >= b[1] {
        return invalid(key, fmt_list(&b), "lower bound must be < upper bound");
    }
    Ok(())
}

/// A non-zero, finite direction vector.
fn check_direction(key: &str, v: [f64; 2]) -> Result<()> {
    for (i, c) in v.iter().enumerate() {
        check_finite(&format!("{key}[{i}]"), *c)?;
    }
    if v[0] == 0.0 && v[1] == 0.0 {
        return invalid(key, fmt_list(&v), "must be a non-zero direction vector");
    }
    Ok(())
}

fn model_name(m: MassModel) -> &'static str {
    match m {
        MassModel::Center => "center",
        MassModel::Tip => "tip",
        MassModel::Rod => "rod",
    }
}

/// Per-link values from a scalar or a list (`non_negative`: damping and stiffness).
fn per_link(
    key: &str,
    value: Option<Num>,
    default: f64,
    n: usize,
    non_negative: bool,
) -> Result<Vec<f64>> {
    match value {
        None => Ok(vec![default; n]),
        Some(Num::One(v)) => {
            if non_negative {
                check_non_negative(key, v)?;
            } else {
                check_finite(key, v)?;
            }
            Ok(vec![v; n])
        }
        Some(Num::Many(v)) => {
            if v.len() != n {
                return invalid(
                    key,
                    list_of(v.len()),
                    format!("must have one value per link ({n})"),
                );
            }
            Ok(v)
        }
    }
}

/// Scalar if all values are equal, else the list.
fn num_of(v: &[f64]) -> Num {
    match v.first() {
        Some(&first) if v.iter().all(|&x| x == first) => Num::One(first),
        _ => Num::Many(v.to_vec()),
    }
}

/// The total `t` such that `t / n` reproduces every (equal) value exactly, if there is one (so a
/// uniform chain is written as `length = 0.4`, not as a list).
fn uniform_total(v: &[f64]) -> Option<f64> {
    let first = *v.first()?;
    if !v.iter().all(|&x| x == first) {
        return None;
    }
    let n = v.len() as f64;
    let sum: f64 = v.iter().sum();
    [first * n, sum]
        .into_iter()
        .find(|&t| t.is_finite() && t / n == first)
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
            for (i, t) in w.iter().enumerate() {
                check_finite(&format!("target.window[{i}]"), *t)?;
            }
            if !(w[0] >= 0.0 && w[0] < w[1]) {
                return invalid("target.window", fmt_list(&w), "must satisfy 0 <= t0 < t1");
            }
        }
        Ok(())
    }
}

impl PlanSettings {
    /// Number of elite individuals: `elite_count`, or ceil(0.05 × population).
    pub fn elite(&self) -> usize {
        self.elite_count
            .unwrap_or_else(|| (0.05 * self.population as f64).ceil() as usize)
    }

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
            check_bounds(&format!("plan.position_bounds[{i}]"), *b)?;
        }
        Ok(())
    }
}

impl Scenario {
    /// Parse and validate a scenario from TOML text; `source_name` (a file name, or e.g.
    /// `"<string>"`) is quoted in parse errors.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Scenario> {
        let raw: RawScenario =
            toml::from_str(text).map_err(|e| parse_error(text, source_name, &e))?;
        build(raw)
    }

    /// Read, parse and validate a scenario file.
    pub fn from_path(path: &Path) -> Result<Scenario> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| TrunkError::Io {
            path: name.clone(),
            message: e.to_string(),
        })?;
        Scenario::from_toml_str(&text, &name)
    }

    /// Number of links N.
    pub fn n(&self) -> usize {
        self.chain.n()
    }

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

    /// The canonical TOML form: every setting written out, re-parsable to an equal scenario.
    pub fn to_toml_string(&self) -> String {
        let raw = self.to_raw();
        match toml::to_string(&raw) {
            Ok(s) => s,
            // Not reachable with the types used (floats, i64, strings, arrays, tables); kept
            // panic-free for the Python layer. The result fails to parse, visibly.
            Err(e) => format!("# cannot write scenario as TOML: {e}\n"),
        }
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
        for (i, &a) in s.angles.iter().enumerate() {
            check_finite(&format!("start.angles[{i}]"), a)?;
        }
        for (i, &r) in s.rates.iter().enumerate() {
            check_finite(&format!("start.rates[{i}]"), r)?;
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
        for (i, seg) in joints.windows(2).enumerate() {
            for (j, o) in self.obstacles.iter().enumerate() {
                let r = o.radius + self.chain.thickness;
                let c = segment_closest(seg[0], seg[1], [o.x, o.y]);
                if c.dist < r {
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
                             distance {:.6} m < radius + thickness {r} m",
                            c.dist
                        ),
                    );
                }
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

    fn to_raw(&self) -> RawScenario {
        let ch = &self.chain;
        let (length, link_lengths) = match uniform_total(&ch.lengths) {
            Some(t) => (Some(t), None),
            None => (None, Some(ch.lengths.clone())),
        };
        let (mass, link_masses) = match uniform_total(&ch.masses) {
            Some(t) => (Some(t), None),
            None => (None, Some(ch.masses.clone())),
        };
        let chain = RawChain {
            links: Some(to_i64(ch.n() as u64)),
            length,
            link_lengths,
            mass,
            link_masses,
            mass_model: Some(self.mass_model),
            damping: Some(num_of(&ch.damping)),
            stiffness: Some(num_of(&ch.stiffness)),
            rest_angles: Some(num_of(&ch.rest_angles)),
            thickness: Some(ch.thickness),
        };
        let (angle, angles) = match num_of(&self.start.angles) {
            Num::One(a) => (Some(a), None),
            Num::Many(v) => (None, Some(v)),
        };
        let rates = self
            .start
            .rates
            .iter()
            .any(|&r| r != 0.0)
            .then(|| self.start.rates.clone());
        let torque = match &self.torque {
            Torque::Constant(v) => RawTorque {
                kind: Some(TorqueKind::Constant),
                value: Some(*v),
                ..RawTorque::default()
            },
            Torque::Piecewise { times, values } => RawTorque {
                kind: Some(TorqueKind::Piecewise),
                times: Some(times.clone()),
                values: Some(values.clone()),
                ..RawTorque::default()
            },
        };
        let sim = &self.sim;
        let p = &self.plan;
        RawScenario {
            chain,
            start: Some(RawStart {
                angle,
                angles,
                rates,
            }),
            torque: Some(torque),
            contact: Some(RawContact {
                stiffness: Some(self.contact.stiffness),
                damping: Some(self.contact.damping),
                friction: Some(Friction(self.contact.friction)),
            }),
            obstacle: self
                .obstacles
                .iter()
                .map(|o| RawObstacle {
                    x: o.x,
                    y: o.y,
                    radius: o.radius,
                })
                .collect(),
            sim: Some(RawSim {
                duration: Some(sim.duration),
                output_dt: Some(sim.output_dt),
                gravity: Some(Two(sim.gravity)),
                rtol: Some(sim.solver.rtol),
                atol: Some(sim.solver.atol),
                max_step: Some(sim.solver.max_step),
                max_steps: Some(to_i64(sim.solver.max_steps as u64)),
                method: Some(sim.solver.method),
            }),
            target: self.target.map(|t| RawTarget {
                x: t.x,
                y: t.y,
                velocity: t.velocity.map(Two),
                orientation: t.orientation.map(Two),
                window: t.window.map(Two),
            }),
            plan: Some(RawPlan {
                population: Some(to_i64(p.population as u64)),
                generations: Some(to_i64(p.generations as u64)),
                stall_generations: Some(to_i64(p.stall_generations as u64)),
                stall_tolerance: Some(p.stall_tolerance),
                elite_count: p.elite_count.map(|e| to_i64(e as u64)),
                crossover_fraction: Some(p.crossover_fraction),
                seed: Some(to_i64(p.seed)),
                min_abs_torque: Some(p.min_abs_torque),
                torque_bounds: Some(Two(p.torque_bounds)),
                angle_bounds: Some(Two(p.angle_bounds)),
                radius_bounds: Some(Two(p.radius_bounds)),
                position_bounds: Some(Two(p.position_bounds.map(Two))),
            }),
        }
    }
}

/// A toml error as a [`TrunkError::Parse`]: `key.path: message (line L, column C)`.
fn parse_error(text: &str, source_name: &str, e: &toml::de::Error) -> TrunkError {
    let mut message = e
        .message()
        .trim()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ");
    if message.starts_with("missing field `chain`") {
        // The one required top-level table; toml points this error at the document's first
        // table, which would wrongly name that table as the culprit.
        message = "missing table [chain] (missing field `chain`)".to_owned();
    } else if let Some(span) = e.span() {
        let pos = span.start.min(text.len());
        let (line, col) = locate::line_col(text, pos);
        message = match locate::key_path(text, span) {
            Some(path) if !path.is_empty() => {
                format!("{path}: {message} (line {line}, column {col})")
            }
            _ => format!("{message} (line {line}, column {col})"),
        };
    }
    TrunkError::Parse {
        source_name: source_name.to_owned(),
        message,
    }
}

/// Apply the defaults and the checks that need the file's own form (scalar vs list, XOR keys).
fn build(raw: RawScenario) -> Result<Scenario> {
    let c = raw.chain;
    let n = match (c.links, &c.link_lengths) {
        (Some(k), Some(ll)) if k >= 1 && ll.len() as i64 != k => {
            return invalid(
                "chain.link_lengths",
                list_of(ll.len()),
                format!("must have one value per link (chain.links = {k})"),
            )
        }
        (Some(k), _) => {
            let n = count("chain.links", k, 1)?;
            if n > MAX_LINKS {
                return invalid("chain.links", k, format!("must be <= {MAX_LINKS}"));
            }
            n
        }
        (None, Some(ll)) if ll.is_empty() => {
            return invalid("chain.link_lengths", "[]", "needs at least one link")
        }
        (None, Some(ll)) => ll.len(),
        (None, None) => {
            return invalid(
                "chain.links",
                "missing",
                "give chain.links (with chain.length) or chain.link_lengths",
            )
        }
    };
    let lengths = match (c.length, c.link_lengths) {
        (Some(l), Some(_)) => {
            return invalid(
                "chain.length",
                l,
                "give either chain.length or chain.link_lengths, not both",
            )
        }
        (Some(l), None) => {
            check_positive("chain.length", l)?;
            vec![l / n as f64; n]
        }
        (None, Some(ll)) => ll,
        (None, None) => {
            return invalid(
                "chain.length",
                "missing",
                "give chain.length (total, m) or chain.link_lengths",
            )
        }
    };
    let masses = match (c.mass, c.link_masses) {
        (Some(m), Some(_)) => {
            return invalid(
                "chain.mass",
                m,
                "give either chain.mass or chain.link_masses, not both",
            )
        }
        (m, None) => {
            let m = m.unwrap_or(DEFAULT_MASS);
            check_positive("chain.mass", m)?;
            vec![m / n as f64; n]
        }
        (None, Some(v)) => {
            if v.len() != n {
                return invalid(
                    "chain.link_masses",
                    list_of(v.len()),
                    format!("must have one value per link ({n})"),
                );
            }
            v
        }
    };
    let model = c.mass_model.unwrap_or_default();
    let damping = per_link("chain.damping", c.damping, DEFAULT_DAMPING, n, true)?;
    let stiffness = per_link("chain.stiffness", c.stiffness, 0.0, n, true)?;
    let rest_angles = per_link("chain.rest_angles", c.rest_angles, 0.0, n, false)?;
    let thickness = c.thickness.unwrap_or(0.0);
    let mut chain = Chain::from_links(lengths, masses, model, damping, stiffness, thickness)?;
    chain.rest_angles = rest_angles;

    let s = raw.start.unwrap_or_default();
    let angles = match (s.angle, s.angles) {
        (Some(_), Some(v)) => {
            return invalid(
                "start.angles",
                fmt_list(&v),
                "give either start.angle or start.angles, not both",
            )
        }
        (Some(a), None) => {
            check_finite("start.angle", a)?;
            vec![a; n]
        }
        (None, Some(v)) => v,
        (None, None) => vec![DEFAULT_START_ANGLE; n],
    };
    let rates = s.rates.unwrap_or_else(|| vec![0.0; n]);
    let start = Start { angles, rates };

    let t = raw.torque.unwrap_or_default();
    let torque = match t.kind.unwrap_or(TorqueKind::Constant) {
        TorqueKind::Constant => {
            for (key, v) in [("torque.times", &t.times), ("torque.values", &t.values)] {
                if let Some(v) = v {
                    return invalid(key, fmt_list(v), "only used with kind = \"piecewise\"");
                }
            }
            Torque::Constant(t.value.unwrap_or(DEFAULT_TORQUE))
        }
        TorqueKind::Piecewise => {
            if let Some(v) = t.value {
                return invalid(
                    "torque.value",
                    v,
                    "only used with kind = \"constant\" (piecewise uses torque.times and \
                     torque.values)",
                );
            }
            let need = "kind = \"piecewise\" needs torque.times and torque.values";
            let Some(times) = t.times else {
                return invalid("torque.times", "missing", need);
            };
            let Some(values) = t.values else {
                return invalid("torque.values", "missing", need);
            };
            Torque::Piecewise { times, values }
        }
    };

    let k = raw.contact.unwrap_or_default();
    let d = ContactLaw::default();
    let contact = ContactLaw {
        stiffness: k.stiffness.unwrap_or(d.stiffness),
        damping: k.damping.unwrap_or(d.damping),
        friction: k.friction.map_or(d.friction, |f| f.0),
    };

    let obstacles = raw
        .obstacle
        .iter()
        .map(|o| Obstacle {
            x: o.x,
            y: o.y,
            radius: o.radius,
        })
        .collect();

    let r = raw.sim.unwrap_or_default();
    let (ds, dv) = (Sim::default(), SolverSettings::default());
    let sim = Sim {
        duration: r.duration.unwrap_or(ds.duration),
        output_dt: r.output_dt.unwrap_or(ds.output_dt),
        gravity: r.gravity.map_or(ds.gravity, |g| g.0),
        solver: SolverSettings {
            method: r.method.unwrap_or(dv.method),
            rtol: r.rtol.unwrap_or(dv.rtol),
            atol: r.atol.unwrap_or(dv.atol),
            max_step: r.max_step.unwrap_or(dv.max_step),
            max_steps: match r.max_steps {
                Some(m) => count("sim.max_steps", m, 1)?,
                None => dv.max_steps,
            },
        },
    };

    let target = raw.target.map(|t| Target {
        x: t.x,
        y: t.y,
        velocity: t.velocity.map(|v| v.0),
        orientation: t.orientation.map(|v| v.0),
        window: t.window.map(|v| v.0),
    });

    let p = raw.plan.unwrap_or_default();
    let dp = PlanSettings::default();
    let opt_count = |key: &str, v: Option<i64>, min: i64, default: usize| -> Result<usize> {
        v.map_or(Ok(default), |v| count(key, v, min))
    };
    let plan = PlanSettings {
        population: opt_count("plan.population", p.population, 2, dp.population)?,
        generations: opt_count("plan.generations", p.generations, 1, dp.generations)?,
        stall_generations: opt_count(
            "plan.stall_generations",
            p.stall_generations,
            1,
            dp.stall_generations,
        )?,
        stall_tolerance: p.stall_tolerance.unwrap_or(dp.stall_tolerance),
        elite_count: p
            .elite_count
            .map(|e| count("plan.elite_count", e, 0))
            .transpose()?,
        crossover_fraction: p.crossover_fraction.unwrap_or(dp.crossover_fraction),
        seed: match p.seed {
            Some(s) => count("plan.seed", s, 0)? as u64,
            None => dp.seed,
        },
        min_abs_torque: p.min_abs_torque.unwrap_or(dp.min_abs_torque),
        torque_bounds: p.torque_bounds.map_or(dp.torque_bounds, |b| b.0),
        angle_bounds: p.angle_bounds.map_or(dp.angle_bounds, |b| b.0),
        radius_bounds: p.radius_bounds.map_or(dp.radius_bounds, |b| b.0),
        position_bounds: p
            .position_bounds
            .map_or(dp.position_bounds, |b| b.0.map(|r| r.0)),
    };

    let scenario = Scenario {
        chain,
        start,
        torque,
        contact,
        obstacles,
        sim,
        target,
        plan,
        mass_model: model,
    };
    scenario.validate()?;
    Ok(scenario)
}

#[cfg(test)]
mod tests;
