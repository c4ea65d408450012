//! Property tests of the loader and the integrator: whatever numbers a scenario holds (the
//! extremes of f64, tiny and huge values, signs), loading it either succeeds or returns a typed
//! error, and simulating a loaded one either finishes or returns a typed error: never a panic.
//! This is the class of `Torque::at` indexing out of bounds when the time became NaN (a
//! piecewise torque with start rates >= 1e155 or values near ±1e308).
//!
//! Bounded for CI: a small case count, short simulations and a small step budget, so the whole
//! file runs in seconds (`PROPTEST_CASES` raises the count for a longer local hunt).

use std::panic::{catch_unwind, AssertUnwindSafe};

use proptest::prelude::*;
use trunkrs_core::batch::{simulate_scenario, Control};
use trunkrs_core::scenario::Scenario;

/// Numbers that break arithmetic: zeros, subnormals, the extremes, values whose square or
/// product overflows, and ordinary ones.
fn nasty() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(-0.0),
        Just(5e-324),
        Just(1e-300),
        Just(1e-12),
        Just(1e155),
        Just(-1e155),
        Just(1e200),
        Just(1.7e308),
        Just(-1.7e308),
        Just(f64::MAX),
        Just(f64::MIN),
    ]
}

/// Mostly a plausible value in `lo..hi`, sometimes a nasty one: so that many cases pass
/// validation and reach the integrator with one or two extreme numbers.
fn value(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![4 => lo..hi, 1 => nasty()]
}

/// A TOML number (`{:e}` keeps every digit; never NaN or inf, which the parser refuses anyway).
fn num(v: f64) -> String {
    format!("{v:e}")
}

#[derive(Debug, Clone)]
struct Case {
    links: usize,
    length: f64,
    mass: f64,
    damping: f64,
    stiffness: f64,
    angle: f64,
    rate: f64,
    times: Vec<f64>,
    values: Vec<f64>,
    obstacle: (f64, f64, f64),
    friction: f64,
    gravity: (f64, f64),
    rigid: bool,
}

fn case() -> impl Strategy<Value = Case> {
    (
        (
            1usize..5,
            value(0.05, 1.0),
            value(0.005, 0.1),
            value(0.0, 0.01),
            value(0.0, 0.01),
        ),
        (value(-3.0, 3.0), value(-10.0, 10.0)),
        (
            proptest::collection::vec(value(0.0, 0.05), 1..4),
            proptest::collection::vec(value(-0.1, 0.1), 1..4),
        ),
        (
            (value(-0.5, 0.5), value(0.3, 0.6), value(0.01, 0.1)),
            value(0.0, 2.0),
            (value(-10.0, 10.0), value(-10.0, 10.0)),
            any::<bool>(),
        ),
    )
        .prop_map(
            |(
                (links, length, mass, damping, stiffness),
                (angle, rate),
                (mut times, values),
                (obstacle, friction, gravity, rigid),
            )| {
                // Increasing times pass validation more often; unsorted ones test the refusal.
                if times.len() > 1 && times[0] < 0.04 {
                    times.sort_by(f64::total_cmp);
                    times.dedup();
                }
                Case {
                    links,
                    length,
                    mass,
                    damping,
                    stiffness,
                    angle,
                    rate,
                    times,
                    values,
                    obstacle,
                    friction,
                    gravity,
                    rigid,
                }
            },
        )
}

impl Case {
    fn toml(&self, piecewise: bool) -> String {
        let list = |v: &[f64]| v.iter().map(|&x| num(x)).collect::<Vec<_>>().join(", ");
        let rates = vec![self.rate; self.links];
        let torque = if piecewise {
            let n = self.times.len().min(self.values.len());
            format!(
                "kind = \"piecewise\"\ntimes = [{}]\nvalues = [{}]",
                list(&self.times[..n]),
                list(&self.values[..n])
            )
        } else {
            format!("value = {}", num(self.values[0]))
        };
        format!(
            "[chain]\nlinks = {}\nlength = {}\nmass = {}\ndamping = {}\nstiffness = {}\n\
             [start]\nangle = {}\nrates = [{}]\n[torque]\n{torque}\n\
             [contact]\nfriction = {}\nmodel = \"{}\"\n\
             [[obstacle]]\nx = {}\ny = {}\nradius = {}\n\
             [sim]\nduration = 0.02\noutput_dt = 0.005\ngravity = [{}, {}]\nmax_steps = 300\n",
            self.links,
            num(self.length),
            num(self.mass),
            num(self.damping),
            num(self.stiffness),
            num(self.angle),
            list(&rates),
            num(self.friction),
            if self.rigid { "rigid" } else { "penalty" },
            num(self.obstacle.0),
            num(self.obstacle.1),
            num(self.obstacle.2),
            num(self.gravity.0),
            num(self.gravity.1),
        )
    }
}

/// Load and (if valid) simulate; a panic anywhere fails the property.
/// How many generated scenarios passed validation and were simulated.
static SIMULATED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

fn load_and_simulate(text: &str) -> std::result::Result<(), String> {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        if let Ok(sc) = Scenario::from_toml_str(text, "<proptest>") {
            SIMULATED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let _ = simulate_scenario(&sc, &Control::new());
        }
    }));
    outcome.map_err(|e| {
        let msg = e
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        format!("panicked ({msg}) on:\n{text}")
    })
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(500),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn loader_and_integrator_never_panic(c in case(), piecewise in any::<bool>()) {
        let outcome = load_and_simulate(&c.toml(piecewise));
        prop_assert!(outcome.is_ok(), "{}", outcome.unwrap_err());
    }

    #[test]
    fn loader_never_panics_on_arbitrary_text(text in "\\PC{0,200}") {
        let loaded = catch_unwind(|| Scenario::from_toml_str(&text, "<proptest>").is_ok());
        prop_assert!(loaded.is_ok(), "the loader panicked on {:?}", text);
    }
}

/// The two cases of issue 19, kept as plain tests: a piecewise torque with start rates of
/// 1e155 and one with values near ±1e308 load or fail with a typed error, never a panic.
#[test]
fn huge_start_rates_with_a_piecewise_torque_do_not_panic() {
    let base = "[chain]\nlinks = 3\nlength = 0.3\nmass = 0.03\n[torque]\nkind = \"piecewise\"\n\
                times = [0.0, 0.01, 0.02]\nvalues = [0.0, 0.05, 0.0]\n[sim]\nduration = 0.05\n";
    for rate in ["1e155", "-1e155", "1e200", "1.7e308"] {
        let text = format!("{base}[start]\nangle = 0.0\nrates = [{rate}, 0.0, 0.0]\n");
        load_and_simulate(&text).unwrap();
    }
    let text = "[chain]\nlinks = 3\nlength = 0.3\nmass = 0.03\n[torque]\nkind = \"piecewise\"\n\
                times = [0.0, 0.01]\nvalues = [1.7e308, -1.7e308]\n[sim]\nduration = 0.05\n";
    load_and_simulate(text).unwrap();
}

#[test]
fn torque_at_is_total() {
    use trunkrs_core::params::Torque;
    let t = Torque::Piecewise {
        times: vec![0.0, 1.0],
        values: vec![f64::MAX, f64::MIN],
    };
    assert!(t.at(f64::NAN).is_nan());
    assert!(t.at(0.5).is_finite());
    assert_eq!(t.at(-1.0), f64::MAX);
    assert_eq!(t.at(2.0), f64::MIN);
}
