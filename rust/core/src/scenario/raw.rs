//! The scenario file as written (docs/scenario.md): one struct per table, every key by the name users type,
//! no defaults applied yet. Serde does the syntax and type checks here (unknown keys are errors in
//! every table); the parent module applies the defaults and the semantic checks.

use crate::params::MassModel;
use serde::de::{self, Deserializer, SeqAccess, Unexpected, Visitor};
use serde::{Deserialize, Serialize, Serializer};
use std::fmt;

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    pub chain: RawChain,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<RawStart>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque: Option<RawTorque>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact: Option<RawContact>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacle: Vec<RawObstacle>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sim: Option<RawSim>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<RawTarget>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan: Option<RawPlan>,
}

#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawChain {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub links: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link_lengths: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link_masses: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_model: Option<MassModel>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<Num>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<Num>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rest_angles: Option<Num>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStart {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angles: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rates: Option<Vec<f64>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum TorqueKind {
    Constant,
    Piecewise,
}

#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTorque {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<TorqueKind>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub times: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<f64>>,
}

#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawContact {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<Friction>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<crate::params::ContactModel>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slip_cap: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawObstacle {
    pub x: f64,
    pub y: f64,
    pub radius: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub movable: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub avoid: Option<bool>,
}

#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSim {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_dt: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<Two<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rtol: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub atol: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_step: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steps: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<crate::params::Method>,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTarget {
    pub x: f64,
    pub y: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Two<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<Two<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<Two<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction_weight: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPlan {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub population: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub generations: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stall_generations: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stall_tolerance: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elite_count: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crossover_fraction: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_abs_torque: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_bounds: Option<Two<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle_bounds: Option<Two<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_bounds: Option<Two<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_bounds: Option<Two<Two<f64>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rtol: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub atol: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_model: Option<crate::params::ContactModel>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub screen: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refine: Option<bool>,
}

/// A per-link quantity: one number for every link, or a list of N.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Num {
    One(f64),
    Many(Vec<f64>),
}

impl Serialize for Num {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Num::One(v) => s.serialize_f64(*v),
            Num::Many(v) => v.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Num, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Num;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or a list of numbers (one per link)")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Num, E> {
                Ok(Num::One(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Num, E> {
                Ok(Num::One(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Num, E> {
                Ok(Num::One(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Num, A::Error> {
                let mut out = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    out.push(v);
                }
                Ok(Num::Many(out))
            }
        }
        d.deserialize_any(V)
    }
}

/// The friction coefficient: a number, TOML's `inf`, or the string `"inf"` (uncapped).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Friction(pub f64);

impl Serialize for Friction {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(self.0)
    }
}

impl<'de> Deserialize<'de> for Friction {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Friction, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Friction;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number, inf or \"inf\"")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Friction, E> {
                Ok(Friction(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Friction, E> {
                Ok(Friction(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Friction, E> {
                Ok(Friction(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Friction, E> {
                match v.trim().to_ascii_lowercase().as_str() {
                    "inf" | "+inf" | "infinity" => Ok(Friction(f64::INFINITY)),
                    _ => Err(E::invalid_value(Unexpected::Str(v), &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// A pair (`[lo, hi]`, `[x, y]`, ...): exactly two elements. (serde's `[T; 2]` would silently
/// accept longer TOML arrays.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Two<T>(pub [T; 2]);

impl<T: Serialize> Serialize for Two<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Two<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Two<T>, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = Two<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an array of 2 elements")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Two<T>, A::Error> {
                let mut items = Vec::with_capacity(2);
                while let Some(v) = seq.next_element::<T>()? {
                    items.push(v);
                }
                let len = items.len();
                match <[T; 2]>::try_from(items) {
                    Ok(pair) => Ok(Two(pair)),
                    Err(_) => Err(de::Error::invalid_length(len, &self)),
                }
            }
        }
        d.deserialize_seq(V(std::marker::PhantomData))
    }
}
