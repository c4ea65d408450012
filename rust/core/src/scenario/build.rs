//! From the file as written ([`super::raw`]) to a [`Scenario`]: defaults, the checks that need
//! the file's own form (scalar vs list, either-or keys), then the one validation
//! ([`Scenario::validate`]); and toml errors as [`TrunkError::Parse`] with the key path.

use super::locate;
use super::raw::{
    Num, RawChain, RawContact, RawObstacle, RawPlan, RawScenario, RawSim, RawStart, RawTarget,
    RawTorque, TorqueKind,
};
use super::validate::{
    check_finite, check_non_negative, check_positive, count, fmt_list, invalid, list_of,
};
use super::{
    ObstacleRole, PlanSettings, Scenario, Target, DEFAULT_DAMPING, DEFAULT_MASS,
    DEFAULT_START_ANGLE, DEFAULT_TORQUE, MAX_LINKS,
};
use crate::error::{Result, TrunkError};
use crate::params::{Chain, ContactLaw, Obstacle, Sim, SolverSettings, Start, Torque};

/// Per-link values from a scalar or a list (`non_negative`: damping and stiffness).
pub(super) fn per_link(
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

/// A toml error as a [`TrunkError::Parse`]: `key.path: message (line L, column C)`.
pub(super) fn parse_error(text: &str, source_name: &str, e: &toml::de::Error) -> TrunkError {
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

/// Apply the defaults and the checks that need the file's own form (scalar vs list, XOR keys),
/// table by table in the file's order, then validate the whole.
pub(super) fn build(raw: RawScenario) -> Result<Scenario> {
    let model = raw.chain.mass_model.unwrap_or_default();
    let chain = chain(raw.chain)?;
    let n = chain.n();
    let start = start(raw.start, n)?;
    let torque = torque(raw.torque)?;
    let contact = contact(raw.contact);
    let (obstacles, roles) = obstacles(&raw.obstacle);
    let sim = sim(raw.sim)?;
    let target = target(raw.target);
    let plan = plan(raw.plan)?;
    let scenario = Scenario {
        chain,
        start,
        torque,
        contact,
        obstacles,
        roles,
        sim,
        target,
        plan,
        mass_model: model,
    };
    scenario.validate()?;
    Ok(scenario)
}

/// `[chain]`: the link count, lengths, masses and per-link joint values.
fn chain(c: RawChain) -> Result<Chain> {
    let n = link_count(&c)?;
    let lengths = link_lengths(c.length, c.link_lengths, n)?;
    let masses = link_masses(c.mass, c.link_masses, n)?;
    let model = c.mass_model.unwrap_or_default();
    let damping = per_link("chain.damping", c.damping, DEFAULT_DAMPING, n, true)?;
    let stiffness = per_link("chain.stiffness", c.stiffness, 0.0, n, true)?;
    let rest_angles = per_link("chain.rest_angles", c.rest_angles, 0.0, n, false)?;
    let thickness = c.thickness.unwrap_or(0.0);
    let mut chain = Chain::from_links(lengths, masses, model, damping, stiffness, thickness)?;
    chain.rest_angles = rest_angles;
    Ok(chain)
}

/// The number of links: `chain.links`, or the length of `chain.link_lengths` (both must agree).
fn link_count(c: &RawChain) -> Result<usize> {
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
    Ok(n)
}

/// Link lengths (m): `chain.length` split evenly, or `chain.link_lengths`.
fn link_lengths(length: Option<f64>, link_lengths: Option<Vec<f64>>, n: usize) -> Result<Vec<f64>> {
    let lengths = match (length, link_lengths) {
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
    Ok(lengths)
}

/// Link masses (kg): `chain.mass` (default [`DEFAULT_MASS`]) split evenly, or `chain.link_masses`.
fn link_masses(mass: Option<f64>, link_masses: Option<Vec<f64>>, n: usize) -> Result<Vec<f64>> {
    let masses = match (mass, link_masses) {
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
    Ok(masses)
}

/// `[start]`: one angle for every joint or one per joint (rad), and the rates (rad/s).
fn start(raw: Option<RawStart>, n: usize) -> Result<Start> {
    let s = raw.unwrap_or_default();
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
    Ok(Start { angles, rates })
}

/// `[torque]`: constant (default [`DEFAULT_TORQUE`]) or piecewise, with the keys of the other kind
/// refused.
fn torque(raw: Option<RawTorque>) -> Result<Torque> {
    let t = raw.unwrap_or_default();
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
    Ok(torque)
}

/// `[contact]`: the contact law with its defaults.
fn contact(raw: Option<RawContact>) -> ContactLaw {
    let k = raw.unwrap_or_default();
    let d = ContactLaw::default();
    ContactLaw {
        stiffness: k.stiffness.unwrap_or(d.stiffness),
        damping: k.damping.unwrap_or(d.damping),
        friction: k.friction.map_or(d.friction, |f| f.0),
        model: k.model.unwrap_or(d.model),
        slip_cap: k.slip_cap.unwrap_or(d.slip_cap),
    }
}

/// `[[obstacle]]`: the circles and their roles in planning.
fn obstacles(raw: &[RawObstacle]) -> (Vec<Obstacle>, Vec<ObstacleRole>) {
    let obstacles = raw
        .iter()
        .map(|o| Obstacle {
            x: o.x,
            y: o.y,
            radius: o.radius,
        })
        .collect();
    let roles = raw
        .iter()
        .map(|o| ObstacleRole {
            movable: o.movable.unwrap_or(false),
            avoid: o.avoid.unwrap_or(false),
        })
        .collect();
    (obstacles, roles)
}

/// `[sim]`: duration, output step, gravity and the solver settings.
fn sim(raw: Option<RawSim>) -> Result<Sim> {
    let r = raw.unwrap_or_default();
    let (ds, dv) = (Sim::default(), SolverSettings::default());
    Ok(Sim {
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
    })
}

/// `[target]`, if any.
fn target(raw: Option<RawTarget>) -> Option<Target> {
    raw.map(|t| Target {
        x: t.x,
        y: t.y,
        velocity: t.velocity.map(|v| v.0),
        orientation: t.orientation.map(|v| v.0),
        window: t.window.map(|v| v.0),
        direction_weight: t.direction_weight,
    })
}

/// `[plan]`: the planner's settings with their defaults.
fn plan(raw: Option<RawPlan>) -> Result<PlanSettings> {
    let p = raw.unwrap_or_default();
    let dp = PlanSettings::default();
    let opt_count = |key: &str, v: Option<i64>, min: i64, default: usize| -> Result<usize> {
        v.map_or(Ok(default), |v| count(key, v, min))
    };
    Ok(PlanSettings {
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
        rtol: p.rtol,
        atol: p.atol,
        contact_model: p.contact_model,
        screen: p.screen.unwrap_or(dp.screen),
        goal: p.goal.unwrap_or(dp.goal),
        refine: p.refine,
    })
}
