//! Tests of the scenario parser and validator. All fixtures are inline strings.

// 3.1416 is the paper's angle bound, not an approximation of π.
#![allow(clippy::approx_constant)]

use super::*;

/// The full example scenario of the file format (docs/scenario.md), verbatim.
const DESIGN_EXAMPLE: &str = r#"
[chain]
links = 10            # N
length = 0.4          # total length, m   (or link_lengths = [...])
mass = 0.03           # total mass, kg    (or link_masses = [...])
mass_model = "center" # center | tip | rod
damping = 5e-3        # b, N·m·s/rad, scalar or list of N
stiffness = 0.0       # joint stiffness, N·m/rad, scalar or list
thickness = 0.0       # link radius added to obstacle radii, m

[start]
angle = -0.2618       # rad: straight chain at this angle (or angles = [...] per link)
# rates = [...]       # rad/s per link, default 0

[torque]
kind = "constant"     # constant | piecewise
value = 0.085         # N·m
# times = [...]; values = [...]   for piecewise-linear

[contact]
stiffness = 5e6       # N/m, normal and tangential
damping = 5e4         # N·s/m, normal and tangential
friction = 1.0        # μ: 1 = sticking in practice (default), 0 = frictionless, inf = uncapped

[[obstacle]]
x = 0.0
y = 0.2
radius = 0.05

[sim]
duration = 0.5        # s
output_dt = 0.001     # s, sample interval of the returned trajectory

[target]              # for planning
x = -0.15
y = -0.1
# velocity = [1.0, 0.0]      # desired direction of tip velocity (unit or not)
# orientation = [0.0, 1.0]   # desired direction of the last link

[plan]                # GA settings; defaults = the paper's
population = 50
generations = 500
stall_generations = 50
seed = 1
min_abs_torque = 0.02 # N·m, the paper's |tau| > 0.02
torque_bounds = [-0.1, 0.1]
angle_bounds = [-3.1416, 3.1416]
"#;

/// The smallest valid scenario: 10 links, 0.4 m, everything else default.
const CHAIN: &str = "[chain]\nlinks = 10\nlength = 0.4\n";

/// A scenario exercising every optional key (tapered rod chain, bent pose, piecewise torque,
/// uncapped friction, two obstacles, full target, every plan setting).
const EVERYTHING: &str = r#"
[chain]
link_lengths = [0.1, 0.09, 0.08, 0.07]
link_masses = [0.012, 0.01, 0.008, 0.006]
mass_model = "rod"
damping = [5e-3, 4e-3, 3e-3, 2e-3]
stiffness = [0.0, 0.01, 0.02, 0.03]
rest_angles = [0.0, 0.1, -0.1, 0.2]
thickness = 0.004

[start]
angles = [-0.3, -0.2, -0.1, 0.0]
rates = [0.5, 0.0, -0.5, 1.0]

[torque]
kind = "piecewise"
times = [0.0, 0.1, 0.3]
values = [0.0, 0.08, -0.02]

[contact]
stiffness = 1e6
damping = 2e4
friction = "inf"

[[obstacle]]
x = 0.0
y = 0.2
radius = 0.05

[[obstacle]]
x = -0.2
y = -0.1
radius = 0.03

[sim]
duration = 0.8
output_dt = 0.002
gravity = [0.0, -9.81]
rtol = 1e-5
atol = 1e-8
max_step = 0.01
max_steps = 50000

[target]
x = -0.15
y = 0.1
velocity = [1.0, 0.0]
orientation = [0.0, 2.0]
window = [0.2, 0.7]

[plan]
population = 40
generations = 300
stall_generations = 30
stall_tolerance = 1e-8
elite_count = 4
crossover_fraction = 0.7
seed = 12345
min_abs_torque = 0.01
torque_bounds = [-0.2, 0.15]
angle_bounds = [-1.5, 1.5]
radius_bounds = [0.01, 0.04]
position_bounds = [[-0.3, 0.3], [-0.2, 0.35]]
rtol = 1e-4
atol = 1e-6
contact_model = "rigid"
"#;

fn parse(text: &str) -> Result<Scenario> {
    Scenario::from_toml_str(text, "test.toml")
}

fn ok(text: &str) -> Scenario {
    match parse(text) {
        Ok(s) => s,
        Err(e) => panic!("expected a valid scenario, got: {e}\n--- text ---\n{text}"),
    }
}

/// Asserts that `r` is an `InvalidInput` error with exactly this key and value, both in its
/// message; returns the reason. `context` ends the panic message of any other result.
fn assert_invalid<T: std::fmt::Debug>(
    r: Result<T>,
    key: &str,
    value: &str,
    context: &str,
) -> String {
    match r {
        Err(e @ TrunkError::InvalidInput { .. }) => {
            let msg = e.to_string();
            let TrunkError::InvalidInput {
                key: k,
                value: v,
                reason,
            } = e
            else {
                unreachable!()
            };
            assert_eq!(k, key, "wrong key in: {msg}");
            assert_eq!(v, value, "wrong value in: {msg}");
            assert!(msg.contains(key) && msg.contains(value), "{msg}");
            reason
        }
        other => panic!("expected InvalidInput for `{key}`, got {other:?}{context}"),
    }
}

/// [`assert_invalid`] on parsing `text`.
fn expect_invalid(text: &str, key: &str, value: &str) -> String {
    assert_invalid(parse(text), key, value, &format!("\n--- text ---\n{text}"))
}

/// [`assert_invalid`] on validating `s`.
fn expect_validate_error(s: &Scenario, key: &str, value: &str) -> String {
    assert_invalid(s.validate(), key, value, "")
}

/// Asserts a `Parse` error whose message contains every needle; returns the message.
fn expect_parse(text: &str, needles: &[&str]) -> String {
    match parse(text) {
        Err(TrunkError::Parse {
            source_name,
            message,
        }) => {
            assert_eq!(source_name, "test.toml");
            for n in needles {
                assert!(message.contains(n), "`{n}` not in: {message}");
            }
            message
        }
        other => panic!("expected a Parse error, got {other:?}\n--- text ---\n{text}"),
    }
}

fn with(extra: &str) -> String {
    format!("{CHAIN}{extra}")
}

/// [`expect_invalid`] on [`with`] of each `(extra, key, value)`, in order.
fn expect_each_invalid(cases: &[(&str, &str, &str)]) {
    for (extra, key, value) in cases {
        expect_invalid(&with(extra), key, value);
    }
}

// ---------------------------------------------------------------------------------------------
// Valid input
// ---------------------------------------------------------------------------------------------

#[test]
fn design_example_every_field() {
    let s = ok(DESIGN_EXAMPLE);
    assert_eq!(s.n(), 10);
    assert_eq!(s.chain.lengths, vec![0.4 / 10.0; 10]);
    assert_eq!(s.chain.masses, vec![0.03 / 10.0; 10]);
    assert_eq!(s.chain.com_fractions, vec![0.5; 10]);
    assert_eq!(s.chain.inertias, vec![0.0; 10]);
    assert_eq!(s.chain.damping, vec![5e-3; 10]);
    assert_eq!(s.chain.stiffness, vec![0.0; 10]);
    assert_eq!(s.chain.rest_angles, vec![0.0; 10]);
    assert_eq!(s.chain.thickness, 0.0);
    assert_eq!(s.mass_model, MassModel::Center);
    assert_eq!(s.start.angles, vec![-0.2618; 10]);
    assert_eq!(s.start.rates, vec![0.0; 10]);
    assert_eq!(s.torque, Torque::Constant(0.085));
    assert_eq!(
        s.contact,
        ContactLaw {
            stiffness: 5e6,
            damping: 5e4,
            friction: 1.0,
            model: crate::params::ContactModel::Penalty,
            slip_cap: 0.0,
        }
    );
    assert_eq!(
        s.obstacles,
        vec![Obstacle {
            x: 0.0,
            y: 0.2,
            radius: 0.05
        }]
    );
    assert_eq!(s.sim.duration, 0.5);
    assert_eq!(s.sim.output_dt, 0.001);
    assert_eq!(s.sim.gravity, [0.0, 0.0]);
    assert_eq!(s.sim.solver, SolverSettings::default());
    assert_eq!(
        s.target,
        Some(Target {
            x: -0.15,
            y: -0.1,
            velocity: None,
            orientation: None,
            window: None,
            direction_weight: None
        })
    );
    let p = &s.plan;
    assert_eq!(p.population, 50);
    assert_eq!(p.generations, 500);
    assert_eq!(p.stall_generations, 50);
    assert_eq!(p.seed, 1);
    assert_eq!(p.min_abs_torque, 0.02);
    assert_eq!(p.torque_bounds, [-0.1, 0.1]);
    assert_eq!(p.angle_bounds, [-3.1416, 3.1416]);
    // Not in the example: defaults.
    assert_eq!(p.stall_tolerance, 1e-6);
    assert_eq!(p.elite_count, None);
    assert_eq!(p.crossover_fraction, 0.8);
    assert_eq!(p.radius_bounds, [0.005, 0.05]);
    assert_eq!(p.position_bounds, [[-0.4, 0.4], [-0.4, 0.4]]);
}

#[test]
fn defaults_from_minimal_chain() {
    let s = ok(CHAIN);
    assert_eq!(s.n(), 10);
    assert_eq!(s.chain.lengths, vec![0.04; 10]);
    assert_eq!(s.chain.masses, vec![0.003; 10]);
    assert_eq!(s.chain.damping, vec![5e-3; 10]);
    assert_eq!(s.chain.stiffness, vec![0.0; 10]);
    assert_eq!(s.chain.rest_angles, vec![0.0; 10]);
    assert_eq!(s.chain.thickness, 0.0);
    assert_eq!(s.mass_model, MassModel::Center);
    assert_eq!(s.start, Start::straight(10, -0.2618));
    assert_eq!(s.torque, Torque::Constant(0.085));
    assert_eq!(s.contact, ContactLaw::default());
    assert!(s.obstacles.is_empty());
    assert_eq!(s.sim, Sim::default());
    assert_eq!(s.sim.duration, 0.5);
    assert_eq!(s.sim.output_dt, 0.001);
    assert_eq!(s.sim.solver.max_steps, 200_000);
    assert_eq!(s.target, None);
    assert_eq!(s.plan, PlanSettings::default());
    // The chain equals the params constructor's.
    let c = Chain::uniform(10, 0.4, 0.03, MassModel::Center, 5e-3, 0.0).unwrap();
    assert_eq!(s.chain, c);
}

#[test]
fn plan_settings_default_is_the_papers() {
    let p = PlanSettings::default();
    assert_eq!(
        (p.population, p.generations, p.stall_generations),
        (50, 500, 50)
    );
    assert_eq!(p.stall_tolerance, 1e-6);
    assert_eq!(p.elite_count, None);
    assert_eq!(p.elite(), 3); // ceil(0.05 * 50)
    assert_eq!(p.crossover_fraction, 0.8);
    assert_eq!(p.seed, 1);
    assert_eq!(p.min_abs_torque, 0.02);
    assert_eq!(p.torque_bounds, [-0.1, 0.1]);
    assert_eq!(p.angle_bounds, [-3.1416, 3.1416]);
    assert_eq!(p.radius_bounds, [0.005, 0.05]);
    assert_eq!(p.position_bounds, [[-0.4, 0.4], [-0.4, 0.4]]);
    assert!(p.validate().is_ok());
}

#[test]
fn list_valued_damping_and_stiffness() {
    let s = ok(
        "[chain]\nlinks = 3\nlength = 0.3\ndamping = [1e-3, 2e-3, 3e-3]\n\
                stiffness = [0.1, 0, 0.2]\nrest_angles = 0.05\n",
    );
    assert_eq!(s.chain.damping, vec![1e-3, 2e-3, 3e-3]);
    assert_eq!(s.chain.stiffness, vec![0.1, 0.0, 0.2]);
    assert_eq!(s.chain.rest_angles, vec![0.05; 3]);
}

#[test]
fn integers_are_accepted_where_floats_are_expected() {
    let s = ok("[chain]\nlinks = 2\nlength = 1\ndamping = 0\n[sim]\nduration = 2\n");
    assert_eq!(s.chain.lengths, vec![0.5, 0.5]);
    assert_eq!(s.chain.damping, vec![0.0, 0.0]);
    assert_eq!(s.sim.duration, 2.0);
}

#[test]
fn tapered_rod_chain_and_bent_pose() {
    let s = ok(EVERYTHING);
    assert_eq!(s.n(), 4);
    assert_eq!(s.chain.lengths, vec![0.1, 0.09, 0.08, 0.07]);
    assert_eq!(s.chain.masses, vec![0.012, 0.01, 0.008, 0.006]);
    assert_eq!(s.mass_model, MassModel::Rod);
    for i in 0..4 {
        let (m, l) = (s.chain.masses[i], s.chain.lengths[i]);
        assert_eq!(s.chain.inertias[i], m * l * l / 12.0);
        assert_eq!(s.chain.com_fractions[i], 0.5);
    }
    assert_eq!(s.chain.rest_angles, vec![0.0, 0.1, -0.1, 0.2]);
    assert_eq!(s.chain.thickness, 0.004);
    assert_eq!(s.start.angles, vec![-0.3, -0.2, -0.1, 0.0]);
    assert_eq!(s.start.rates, vec![0.5, 0.0, -0.5, 1.0]);
    assert_eq!(s.contact.friction, f64::INFINITY);
    assert_eq!(s.obstacles.len(), 2);
    assert_eq!(s.obstacles[1].radius, 0.03);
    assert_eq!(s.sim.gravity, [0.0, -9.81]);
    assert_eq!(
        s.sim.solver,
        SolverSettings {
            method: crate::params::Method::Esdirk4,
            rtol: 1e-5,
            atol: 1e-8,
            max_step: 0.01,
            max_steps: 50_000
        }
    );
    assert_eq!(
        s.target,
        Some(Target {
            x: -0.15,
            y: 0.1,
            velocity: Some([1.0, 0.0]),
            orientation: Some([0.0, 2.0]),
            window: Some([0.2, 0.7]),
            direction_weight: None
        })
    );
    assert_eq!(
        s.plan,
        PlanSettings {
            population: 40,
            generations: 300,
            stall_generations: 30,
            stall_tolerance: 1e-8,
            elite_count: Some(4),
            crossover_fraction: 0.7,
            seed: 12345,
            min_abs_torque: 0.01,
            torque_bounds: [-0.2, 0.15],
            angle_bounds: [-1.5, 1.5],
            radius_bounds: [0.01, 0.04],
            position_bounds: [[-0.3, 0.3], [-0.2, 0.35]],
            rtol: Some(1e-4),
            atol: Some(1e-6),
            contact_model: Some(crate::params::ContactModel::Rigid),
            screen: true,
            goal: crate::scenario::DEFAULT_GOAL,
            refine: None,
        }
    );
    assert_eq!(s.plan.elite(), 4);
    // links may be given too, if it agrees.
    let with_links = EVERYTHING.replace("[chain]\n", "[chain]\nlinks = 4\n");
    assert_eq!(ok(&with_links), s);
}

#[test]
fn tip_mass_model() {
    let s = ok("[chain]\nlinks = 2\nlength = 0.2\nmass_model = \"tip\"\n");
    assert_eq!(s.chain.com_fractions, vec![1.0, 1.0]);
    assert_eq!(s.chain.inertias, vec![0.0, 0.0]);
}

#[test]
fn piecewise_torque() {
    let s = ok(&with(
        "[torque]\nkind = \"piecewise\"\ntimes = [0.0, 0.1, 0.2]\nvalues = [0.0, 0.1, 0.05]\n",
    ));
    assert_eq!(
        s.torque,
        Torque::Piecewise {
            times: vec![0.0, 0.1, 0.2],
            values: vec![0.0, 0.1, 0.05]
        }
    );
    assert!((s.torque.at(0.05) - 0.05).abs() < 1e-15);
    assert!((s.torque.at(0.15) - 0.075).abs() < 1e-15);
}

#[test]
fn friction_inf_string_and_float() {
    for f in ["\"inf\"", "inf", "+inf", "\"Infinity\""] {
        let s = ok(&with(&format!("[contact]\nfriction = {f}\n")));
        assert_eq!(s.contact.friction, f64::INFINITY, "{f}");
        assert_eq!(s.contact.stiffness, 5e6);
    }
    assert_eq!(ok(&with("[contact]\nfriction = 0\n")).contact.friction, 0.0);
    assert_eq!(
        ok(&with("[contact]\nfriction = 0.4\n")).contact.friction,
        0.4
    );
}

#[test]
fn round_trip_is_exact() {
    let awkward = "[chain]\nlinks = 3\nlength = 0.1\nmass = 0.1\ndamping = 1e-300\n\
                   [start]\nangle = 0.1\nrates = [1e-20, 0, 3]\n[sim]\nduration = 1e3\n\
                   output_dt = 1e-4\n";
    for text in [DESIGN_EXAMPLE, CHAIN, EVERYTHING, awkward] {
        let s = ok(text);
        let out = s.to_toml_string();
        let back = match parse(&out) {
            Ok(b) => b,
            Err(e) => panic!("canonical form does not parse: {e}\n{out}"),
        };
        assert_eq!(back, s, "round trip changed the scenario:\n{out}");
        // Canonical: writing again gives the same text.
        assert_eq!(back.to_toml_string(), out);
    }
    // A chain whose links cannot be written as a total (0.1/3 does not round-trip) keeps lists.
    let s = ok("[chain]\nlink_lengths = [0.1, 0.1, 0.1]\n");
    assert_eq!(ok(&s.to_toml_string()), s);
    // Programmatic scenarios round-trip too.
    let mut s = ok(EVERYTHING);
    s.plan.seed = i64::MAX as u64;
    s.plan.elite_count = Some(0);
    s.contact.friction = 0.0;
    s.validate().unwrap();
    assert_eq!(ok(&s.to_toml_string()), s);
}

#[test]
fn canonical_form_is_readable() {
    let out = ok(DESIGN_EXAMPLE).to_toml_string();
    for needle in [
        "[chain]",
        "links = 10",
        "length = 0.4",
        "mass_model = \"center\"",
        "[[obstacle]]",
        "kind = \"constant\"",
        "[target]",
        "[plan]",
    ] {
        assert!(out.contains(needle), "`{needle}` not in:\n{out}");
    }
    let inf = ok(&with("[contact]\nfriction = \"inf\"\n")).to_toml_string();
    assert!(inf.contains("friction = inf"), "{inf}");
}

#[test]
fn from_path_reads_files_and_reports_io_errors() {
    let dir = std::env::temp_dir();
    let path = dir.join(format!("trunkrs-scenario-test-{}.toml", std::process::id()));
    std::fs::write(&path, DESIGN_EXAMPLE).unwrap();
    let s = Scenario::from_path(&path);
    std::fs::remove_file(&path).unwrap();
    assert_eq!(s.unwrap(), ok(DESIGN_EXAMPLE));

    let missing = dir.join("trunkrs-scenario-test-does-not-exist.toml");
    match Scenario::from_path(&missing) {
        Err(TrunkError::Io { path, .. }) => assert!(path.ends_with("does-not-exist.toml")),
        other => panic!("expected Io, got {other:?}"),
    }
    // Parse errors from a file name the file.
    let path = dir.join(format!("trunkrs-scenario-bad-{}.toml", std::process::id()));
    std::fs::write(&path, "[chain]\nlenght = 1\n").unwrap();
    let e = Scenario::from_path(&path);
    std::fs::remove_file(&path).unwrap();
    match e {
        Err(TrunkError::Parse { source_name, .. }) => {
            assert!(source_name.ends_with(".toml"))
        }
        other => panic!("expected Parse, got {other:?}"),
    }
}

#[test]
fn validate_catches_programmatic_edits() {
    let base = ok(DESIGN_EXAMPLE);
    assert!(base.validate().is_ok());

    let mut s = base.clone();
    s.obstacles.push(Obstacle {
        x: 0.2,
        y: -0.05,
        radius: 0.03,
    });
    let reason = expect_validate_error(&s, "start.angle", "-0.2618");
    assert!(reason.contains("obstacle[1]"), "{reason}");

    let mut s = base.clone();
    s.mass_model = MassModel::Rod; // inertias not rebuilt
    expect_validate_error(&s, "chain.inertias[0]", "0");

    let mut s = base.clone();
    s.plan.population = 1;
    expect_validate_error(&s, "plan.population", "1");

    let mut s = base.clone();
    s.start.rates.pop();
    expect_validate_error(&s, "start.rates", "a list of 9 values");

    let mut s = base.clone();
    s.plan.seed = u64::MAX;
    expect_validate_error(&s, "plan.seed", &u64::MAX.to_string());

    let mut s = base;
    s.target.as_mut().unwrap().window = Some([0.5, 0.6]);
    expect_validate_error(&s, "target.window", "[0.5, 0.6]");
}

// ---------------------------------------------------------------------------------------------
// Parse errors: syntax, unknown keys, wrong types
// ---------------------------------------------------------------------------------------------

#[test]
fn syntax_error_is_a_parse_error_with_position() {
    expect_parse("[chain\nlinks = 3\n", &["line 1"]);
    expect_parse("[chain]\nlinks = 3\nlength = \n", &["line 3"]);
    expect_parse("[chain]\nlinks = 1\nlinks = 2\nlength = 0.1\n", &["line 3"]);
}

#[test]
fn unknown_key_names_its_path() {
    let m = expect_parse(
        "[chain]\nlinks = 10\nlenght = 0.4\n",
        &[
            "chain.lenght",
            "unknown field",
            "`lenght`",
            "expected one of",
            "`length`",
            "line 3",
        ],
    );
    assert!(m.starts_with("chain.lenght: "), "{m}");
    expect_parse(
        &with("[[obstacle]]\nx = 0\ny = 0.2\nradius = 0.05\n[[obstacle]]\nx = 0\ny = -0.2\nradiuss = 0.05\n"),
        &["obstacle[1].radiuss", "`radiuss`"],
    );
    expect_parse(
        &with("[targt]\nx = 0\ny = 0\n"),
        &["targt", "unknown field"],
    );
    expect_parse(&with("[plan]\npopulaton = 10\n"), &["plan.populaton"]);
    expect_parse(&with("[sim]\ndt = 0.1\n"), &["sim.dt"]);
    expect_parse(&with("[start]\nangle = 0.1\nrate = [0]\n"), &["start.rate"]);
    expect_parse(&with("[torque]\nvalu = 0.1\n"), &["torque.valu"]);
    expect_parse(&with("[contact]\nmu = 0.1\n"), &["contact.mu"]);
    expect_parse(
        &with("[target]\nx = 0\ny = 0\nspeed = [1, 0]\n"),
        &["target.speed"],
    );
    expect_parse(
        "chain = { links = 3, length = 0.3, foo = 1 }\n",
        &["chain.foo"],
    );
    expect_parse(&with("obstacles = []\n"), &["obstacles", "unknown field"]);
    // Dotted keys and inline tables are located too.
    expect_parse(
        "chain.links = 3\nchain.lenght = 0.3\n",
        &["chain.lenght", "line 2"],
    );
    expect_parse(
        &format!(
            "obstacle = [{{ x = 0, y = 0.2, radius = 0.05 }}, {{ x = 0, y = 0.3, r = 1 }}]\n{CHAIN}"
        ),
        &["obstacle[1].r", "unknown field `r`"],
    );
}

#[test]
fn wrong_type_names_path_and_value() {
    expect_parse(
        "[chain]\nlinks = 10\nlength = \"0.4\"\n",
        &["chain.length", "string \"0.4\"", "expected f64"],
    );
    expect_parse(
        "[chain]\nlinks = 3\nlength = 0.3\nlink_masses = [0.01, \"x\", 0.01]\n",
        &["chain.link_masses[1]", "\"x\""],
    );
    expect_parse(
        "[chain]\nlinks = 2.5\nlength = 0.3\n",
        &["chain.links", "2.5"],
    );
    expect_parse(
        "[chain]\nlinks = 2\nlength = 0.3\ndamping = \"high\"\n",
        &["chain.damping", "\"high\"", "a number or a list of numbers"],
    );
    expect_parse(
        "[chain]\nlinks = 2\nlength = 0.3\nstiffness = [0.1, true]\n",
        &["chain.stiffness[1]", "boolean `true`"],
    );
    expect_parse(
        "[chain]\nlinks = 2\nlength = 0.3\nmass_model = \"heavy\"\n",
        &["chain.mass_model", "heavy", "center"],
    );
    expect_parse(
        &with("[torque]\nkind = \"sinus\"\n"),
        &["torque.kind", "sinus", "piecewise"],
    );
    expect_parse(
        &with("[contact]\nfriction = \"sticky\"\n"),
        &["contact.friction", "sticky"],
    );
    expect_parse(
        &with("[sim]\ngravity = [0, 0, -9.81]\n"),
        &["sim.gravity", "3"],
    );
    expect_parse(&with("[plan]\nseed = \"one\"\n"), &["plan.seed", "\"one\""]);
    expect_parse(
        &with("[plan]\nposition_bounds = [[-0.4, 0.4], [-0.4, \"a\"]]\n"),
        &["plan.position_bounds[1][1]", "\"a\""],
    );
    expect_parse(
        &with("[[obstacle]]\nx = 0\ny = 0.2\nradius = [0.05]\n"),
        &["obstacle[0].radius"],
    );
    expect_parse(
        &with("[obstacle]\nx = 0\ny = 0.2\nradius = 0.05\n"),
        &["obstacle", "sequence"],
    );
    expect_parse(&format!("sim = 3\n{CHAIN}"), &["sim", "integer `3`"]);
    // After [chain], a stray key belongs to the chain table.
    expect_parse(&with("sim = 3\n"), &["chain.sim", "unknown field `sim`"]);
}

#[test]
fn missing_required_keys_are_parse_errors() {
    let m = expect_parse("[start]\nangle = 0.1\n", &["missing field `chain`"]);
    assert!(!m.contains("start"), "{m}");
    expect_parse("", &["missing field `chain`"]);
    expect_parse(
        &with("[[obstacle]]\nx = 0\ny = 0.2\nradius = 0.05\n[[obstacle]]\nx = 0\ny = -0.2\n"),
        &["obstacle[1]", "missing field `radius`"],
    );
    expect_parse(
        &with("[target]\nx = 0.1\n"),
        &["target", "missing field `y`"],
    );
}

// ---------------------------------------------------------------------------------------------
// Semantic errors
// ---------------------------------------------------------------------------------------------

#[test]
fn non_positive_lengths() {
    expect_invalid(
        "[chain]\nlinks = 10\nlength = -0.4\n",
        "chain.length",
        "-0.4",
    );
    expect_invalid("[chain]\nlinks = 10\nlength = 0\n", "chain.length", "0");
    expect_invalid(
        "[chain]\nlink_lengths = [0.1, 0.1, 0.0, 0.1]\n",
        "chain.link_lengths[2]",
        "0",
    );
    expect_invalid(
        "[chain]\nlink_lengths = [0.1, -0.1]\n",
        "chain.link_lengths[1]",
        "-0.1",
    );
}

#[test]
fn non_positive_masses() {
    expect_invalid(
        "[chain]\nlinks = 10\nlength = 0.4\nmass = 0\n",
        "chain.mass",
        "0",
    );
    expect_invalid(
        "[chain]\nlinks = 10\nlength = 0.4\nmass = -0.03\n",
        "chain.mass",
        "-0.03",
    );
    expect_invalid(
        "[chain]\nlinks = 4\nlength = 0.4\nlink_masses = [0.01, 0.01, 0.01, -0.01]\n",
        "chain.link_masses[3]",
        "-0.01",
    );
}

#[test]
fn non_positive_radii() {
    let two = |r: &str| {
        with(&format!(
            "[[obstacle]]\nx = 0\ny = 0.2\nradius = 0.05\n[[obstacle]]\nx = -0.3\ny = 0\nradius = {r}\n"
        ))
    };
    expect_invalid(&two("-0.01"), "obstacle[1].radius", "-0.01");
    expect_invalid(&two("0"), "obstacle[1].radius", "0");
}

#[test]
fn negative_damping_stiffness_thickness() {
    expect_invalid(
        &format!("{CHAIN}damping = -1e-3\n"),
        "chain.damping",
        "-0.001",
    );
    expect_invalid(
        "[chain]\nlinks = 3\nlength = 0.3\nstiffness = [0, -1, 0]\n",
        "chain.stiffness[1]",
        "-1",
    );
    expect_invalid(
        &format!("{CHAIN}thickness = -0.001\n"),
        "chain.thickness",
        "-0.001",
    );
}

#[test]
fn nan_and_inf_are_rejected() {
    expect_invalid("[chain]\nlinks = 10\nlength = nan\n", "chain.length", "NaN");
    expect_invalid("[chain]\nlinks = 10\nlength = inf\n", "chain.length", "inf");
    expect_invalid(&format!("{CHAIN}mass = inf\n"), "chain.mass", "inf");
    expect_invalid(
        "[chain]\nlinks = 3\nlength = 0.3\ndamping = [0, 0, nan]\n",
        "chain.damping[2]",
        "NaN",
    );
    expect_invalid(
        &format!("{CHAIN}rest_angles = inf\n"),
        "chain.rest_angles",
        "inf",
    );
    expect_invalid(&with("[start]\nangle = nan\n"), "start.angle", "NaN");
    expect_invalid(
        "[chain]\nlinks = 2\nlength = 0.3\n[start]\nangles = [0, -inf]\n",
        "start.angles[1]",
        "-inf",
    );
    expect_each_invalid(&[
        ("[torque]\nvalue = inf\n", "torque.value", "inf"),
        (
            "[torque]\nkind = \"piecewise\"\ntimes = [0, nan]\nvalues = [0, 1]\n",
            "torque.times[1]",
            "NaN",
        ),
        ("[contact]\nstiffness = inf\n", "contact.stiffness", "inf"),
        ("[contact]\nfriction = nan\n", "contact.friction", "NaN"),
        (
            "[[obstacle]]\nx = nan\ny = 0.2\nradius = 0.05\n",
            "obstacle[0].x",
            "NaN",
        ),
        (
            "[[obstacle]]\nx = 0\ny = 0.2\nradius = inf\n",
            "obstacle[0].radius",
            "inf",
        ),
        ("[sim]\nduration = inf\n", "sim.duration", "inf"),
        ("[sim]\ngravity = [0, nan]\n", "sim.gravity[1]", "NaN"),
        ("[target]\nx = inf\ny = 0\n", "target.x", "inf"),
        (
            "[plan]\ntorque_bounds = [-inf, 0.1]\n",
            "plan.torque_bounds[0]",
            "-inf",
        ),
        (
            "[plan]\nmin_abs_torque = nan\n",
            "plan.min_abs_torque",
            "NaN",
        ),
    ]);
}

#[test]
fn negative_friction_is_rejected() {
    expect_invalid(
        &with("[contact]\nfriction = -1\n"),
        "contact.friction",
        "-1",
    );
}

#[test]
fn fewer_than_one_link() {
    expect_invalid("[chain]\nlinks = 0\nlength = 0.4\n", "chain.links", "0");
    expect_invalid("[chain]\nlinks = -2\nlength = 0.4\n", "chain.links", "-2");
    expect_invalid("[chain]\nlink_lengths = []\n", "chain.link_lengths", "[]");
    expect_invalid(
        "[chain]\nlinks = 1000000000000\nlength = 0.4\n",
        "chain.links",
        "1000000000000",
    );
    expect_invalid("[chain]\nlength = 0.4\n", "chain.links", "missing");
    expect_invalid("[chain]\nlinks = 4\n", "chain.length", "missing");
}

#[test]
fn inconsistent_list_lengths() {
    expect_invalid(
        "[chain]\nlinks = 3\nlink_lengths = [0.1, 0.1, 0.1, 0.1]\n",
        "chain.link_lengths",
        "a list of 4 values",
    );
    expect_invalid(
        "[chain]\nlinks = 4\nlength = 0.4\nlink_masses = [0.01, 0.01, 0.01]\n",
        "chain.link_masses",
        "a list of 3 values",
    );
    expect_invalid(
        "[chain]\nlinks = 4\nlength = 0.4\ndamping = [0.01, 0.01]\n",
        "chain.damping",
        "a list of 2 values",
    );
    expect_invalid(
        "[chain]\nlinks = 2\nlength = 0.4\nstiffness = [0, 0, 0]\n",
        "chain.stiffness",
        "a list of 3 values",
    );
    expect_invalid(
        "[chain]\nlinks = 2\nlength = 0.4\nrest_angles = [0]\n",
        "chain.rest_angles",
        "a list of 1 values",
    );
    expect_each_invalid(&[
        (
            "[start]\nangles = [0.1, 0.2]\n",
            "start.angles",
            "a list of 2 values",
        ),
        (
            "[start]\nrates = [0.0]\n",
            "start.rates",
            "a list of 1 values",
        ),
        (
            "[torque]\nkind = \"piecewise\"\ntimes = [0, 0.1, 0.2]\nvalues = [0, 0.1]\n",
            "torque.values",
            "a list of 2 values",
        ),
    ]);
}

#[test]
fn conflicting_or_misplaced_keys() {
    expect_invalid(
        "[chain]\nlinks = 2\nlength = 0.4\nlink_lengths = [0.2, 0.2]\n",
        "chain.length",
        "0.4",
    );
    expect_invalid(
        "[chain]\nlinks = 2\nlength = 0.4\nmass = 0.1\nlink_masses = [0.05, 0.05]\n",
        "chain.mass",
        "0.1",
    );
    expect_invalid(
        "[chain]\nlinks = 2\nlength = 0.4\n[start]\nangle = 0.1\nangles = [0.1, 0.2]\n",
        "start.angles",
        "[0.1, 0.2]",
    );
    expect_each_invalid(&[
        (
            "[torque]\ntimes = [0, 1]\nvalues = [0, 1]\n",
            "torque.times",
            "[0, 1]",
        ),
        (
            "[torque]\nkind = \"piecewise\"\nvalue = 0.1\ntimes = [0]\nvalues = [0]\n",
            "torque.value",
            "0.1",
        ),
        (
            "[torque]\nkind = \"piecewise\"\ntimes = [0, 1]\n",
            "torque.values",
            "missing",
        ),
        (
            "[torque]\nkind = \"piecewise\"\ntimes = [0, 0.2, 0.1]\nvalues = [0, 1, 2]\n",
            "torque.times[2]",
            "0.1",
        ),
    ]);
}

#[test]
fn start_pose_inside_an_obstacle() {
    // Straight chain at 0.1 rad; obstacle[1] sits on it 0.2 m out.
    let text = "[chain]\nlinks = 10\nlength = 0.4\n[start]\nangle = 0.1\n\
                [[obstacle]]\nx = -0.3\ny = -0.3\nradius = 0.01\n\
                [[obstacle]]\nx = 0.199\ny = 0.02\nradius = 0.03\n";
    let reason = expect_invalid(text, "start.angle", "0.1");
    assert!(reason.contains("obstacle[1]"), "{reason}");
    let msg = parse(text).unwrap_err().to_string();
    assert!(msg.contains("obstacle[1]"), "{msg}");

    // The default start angle too.
    let reason = expect_invalid(
        &with("[[obstacle]]\nx = 0.3\ny = -0.08\nradius = 0.02\n"),
        "start.angle",
        "-0.2618",
    );
    assert!(reason.contains("obstacle[0]"), "{reason}");

    // A bent pose: the third link (angle 1.2) passes through the obstacle.
    let bent = "[chain]\nlinks = 4\nlength = 0.4\n[start]\nangles = [0, 0, 1.2, 1.2]\n\
                [[obstacle]]\nx = 0.24\ny = 0.05\nradius = 0.02\n";
    let reason = expect_invalid(bent, "start.angles", "1.2");
    assert!(
        reason.contains("obstacle[0]") && reason.contains("link 2"),
        "{reason}"
    );

    // Thickness counts: clear by 5 mm without it, inside with 1 cm.
    let clear = "[chain]\nlinks = 10\nlength = 0.4\n[start]\nangle = 0\n\
                 [[obstacle]]\nx = 0.2\ny = 0.055\nradius = 0.05\n";
    ok(clear);
    let thick = clear.replace("length = 0.4\n", "length = 0.4\nthickness = 0.01\n");
    let reason = expect_invalid(&thick, "start.angle", "0");
    assert!(reason.contains("obstacle[0]"), "{reason}");
}

#[test]
fn non_positive_duration() {
    expect_each_invalid(&[
        ("[sim]\nduration = 0\n", "sim.duration", "0"),
        ("[sim]\nduration = -1\n", "sim.duration", "-1"),
    ]);
}

#[test]
fn non_positive_output_dt() {
    expect_each_invalid(&[
        ("[sim]\noutput_dt = 0\n", "sim.output_dt", "0"),
        ("[sim]\noutput_dt = -0.001\n", "sim.output_dt", "-0.001"),
        (
            "[sim]\nduration = 0.1\noutput_dt = 0.2\n",
            "sim.output_dt",
            "0.2",
        ),
    ]);
}

#[test]
fn bad_solver_settings() {
    expect_each_invalid(&[
        ("[sim]\nrtol = 2\n", "sim.rtol", "2"),
        ("[sim]\natol = 0\n", "sim.atol", "0"),
        ("[sim]\nmax_step = -1\n", "sim.max_step", "-1"),
        ("[sim]\nmax_steps = 0\n", "sim.max_steps", "0"),
        ("[sim]\nmax_steps = -5\n", "sim.max_steps", "-5"),
    ]);
}

#[test]
fn bad_screening_tolerances() {
    // plan.rtol / plan.atol follow sim.rtol / sim.atol's rules and name their own key.
    for (text, key, value) in [
        ("[plan]\nrtol = 1\n", "plan.rtol", "1"),
        ("[plan]\nrtol = 0\n", "plan.rtol", "0"),
        ("[plan]\nrtol = -1e-4\n", "plan.rtol", "-0.0001"),
        ("[plan]\nrtol = nan\n", "plan.rtol", "NaN"),
        ("[plan]\natol = 0\n", "plan.atol", "0"),
        ("[plan]\natol = -1e-7\n", "plan.atol", "-0.0000001"),
        ("[plan]\natol = inf\n", "plan.atol", "inf"),
    ] {
        let reason = expect_invalid(&with(text), key, value);
        let sim_key = key.replace("plan.", "sim.");
        let sim_text = text.replace("[plan]", "[sim]");
        assert_eq!(reason, expect_invalid(&with(&sim_text), &sim_key, value));
    }
    expect_parse(&with("[plan]\nrtol = \"loose\"\n"), &["plan.rtol"]);
}

#[test]
fn screening_tolerances_default_to_sim() {
    // With the default screening off, absent tolerances are [sim]'s.
    let s = ok(&with(
        "[sim]\nrtol = 1e-5\natol = 1e-8\n[plan]\nscreen = false\n",
    ));
    assert_eq!((s.plan.rtol, s.plan.atol), (None, None));
    assert!(!s.plan.screens(&s.sim.solver, &s.contact, false));
    assert_eq!(s.plan.screening_solver(&s.sim.solver, false), s.sim.solver);
    // On (the default): rtol 1e-4 and atol 1e-6 unless [sim]'s are looser.
    let s = ok(&with("[sim]\nrtol = 1e-5\natol = 1e-8\n"));
    let screen = s.plan.screening_solver(&s.sim.solver, false);
    assert_eq!((screen.rtol, screen.atol), (1e-4, 1e-6));
    let loose = ok(&with("[sim]\natol = 1e-5\n"));
    assert_eq!(
        loose.plan.screening_solver(&loose.sim.solver, false).atol,
        1e-5
    );
    let s = ok(&with("[sim]\nrtol = 1e-3\n"));
    assert_eq!(s.plan.screening_solver(&s.sim.solver, false).rtol, 1e-3);
    let s = ok(&with(
        "[sim]\nrtol = 1e-5\natol = 1e-8\n[plan]\nrtol = 1e-3\n",
    ));
    let screen = s.plan.screening_solver(&s.sim.solver, false);
    assert_eq!((screen.rtol, screen.atol), (1e-3, 1e-6));
    assert_eq!(screen.max_steps, s.sim.solver.max_steps);
    assert!(s.plan.screens(&s.sim.solver, &s.contact, false));
    // A scene with gates keeps [sim]'s tolerances by default; an explicit plan.rtol still wins.
    assert_eq!(s.plan.screening_solver(&s.sim.solver, true).rtol, 1e-3);
    let d = ok(&with("[sim]\nrtol = 1e-5\n"));
    assert_eq!(d.plan.screening_solver(&d.sim.solver, true), d.sim.solver);
    assert!(!d.plan.screens(&d.sim.solver, &d.contact, true));
    // Absent stays absent in the canonical form, so it keeps following [sim].
    let out = ok(CHAIN).to_toml_string();
    let plan_table = out.split("[plan]").nth(1).unwrap_or_default();
    assert!(
        !plan_table.contains("rtol") && !plan_table.contains("atol"),
        "{out}"
    );
    let out = s.to_toml_string();
    let back = ok(&out);
    assert_eq!(
        (back.plan.rtol, back.plan.atol),
        (Some(1e-3), None),
        "{out}"
    );
}

#[test]
fn bad_screening_contact_model() {
    // plan.contact_model takes the values of contact.model, and a wrong one is the same parse
    // error, naming its own key and the value.
    for (table, key) in [
        ("[plan]\ncontact_model", "plan.contact_model"),
        ("[contact]\nmodel", "contact.model"),
    ] {
        for bad in ["soft", "Rigid", ""] {
            expect_parse(
                &with(&format!("{table} = \"{bad}\"\n")),
                &[key, &format!("`{bad}`")],
            );
        }
        for bad in ["1", "true", "[\"rigid\"]"] {
            expect_parse(&with(&format!("{table} = {bad}\n")), &[key, "string"]);
        }
        let msg = expect_parse(&with(&format!("{table} = \"soft\"\n")), &[key]);
        assert!(msg.contains("penalty") && msg.contains("rigid"), "{msg}");
    }
    // The string doors (Python keywords) share the rule and name their key.
    use crate::params::ContactModel;
    assert_eq!(
        contact_model_named("plan.contact_model", "rigid").ok(),
        Some(ContactModel::Rigid)
    );
    assert_eq!(
        contact_model_named("plan.contact_model", "penalty").ok(),
        Some(ContactModel::Penalty)
    );
    match contact_model_named("plan.contact_model", "Rigid") {
        Err(TrunkError::InvalidInput { key, value, .. }) => {
            assert_eq!(
                (key.as_str(), value.as_str()),
                ("plan.contact_model", "\"Rigid\"")
            );
        }
        other => panic!("expected InvalidInput, got {other:?}"),
    }
}

#[test]
fn screening_contact_model_defaults_to_contact_and_round_trips() {
    use crate::params::ContactModel;
    let s = ok(&with("[contact]\nstiffness = 1e6\n"));
    assert_eq!(s.plan.contact_model, None);
    // Screening on (the default): rigid, except with gates; off: the scenario's.
    assert_eq!(
        s.plan.screening_contact(&s.contact, false).model,
        ContactModel::Rigid
    );
    assert_eq!(s.plan.screening_contact(&s.contact, true), s.contact);
    let off = ok(&with(
        "[contact]\nstiffness = 1e6\n[plan]\nscreen = false\n",
    ));
    assert_eq!(off.plan.screening_contact(&off.contact, false), off.contact);
    let s = ok(&with(
        "[contact]\nstiffness = 1e6\n[plan]\ncontact_model = \"rigid\"\n",
    ));
    assert_eq!(s.plan.contact_model, Some(ContactModel::Rigid));
    assert_eq!(s.contact.model, ContactModel::Penalty);
    let screen = s.plan.screening_contact(&s.contact, true);
    assert_eq!(screen.model, ContactModel::Rigid);
    assert_eq!(
        (screen.stiffness, screen.friction),
        (1e6, s.contact.friction)
    );
    // Written back and read again: kept; absent writes nothing (it keeps following [contact]).
    let out = s.to_toml_string();
    assert!(out.contains("contact_model = \"rigid\""), "{out}");
    assert_eq!(ok(&out), s);
    let out = ok(CHAIN).to_toml_string();
    assert!(!out.contains("contact_model"), "{out}");
    // A penalty screening of a rigid scenario is kept too (not confused with the default).
    let s = ok(&with(
        "[contact]\nmodel = \"rigid\"\n[plan]\ncontact_model = \"penalty\"\n",
    ));
    let back = ok(&s.to_toml_string());
    assert_eq!(back.plan.contact_model, Some(ContactModel::Penalty));
    assert_eq!(back.contact.model, ContactModel::Rigid);
}

#[test]
fn refine_is_a_bool_absent_by_default_and_round_trips() {
    // Absent: None (the planner's default by the target), and written back as absent.
    let s = ok(CHAIN);
    assert_eq!(s.plan.refine, None);
    assert!(!s.to_toml_string().contains("refine"));
    for on in [true, false] {
        let s = ok(&with(&format!("[plan]\nrefine = {on}\n")));
        assert_eq!(s.plan.refine, Some(on));
        let out = s.to_toml_string();
        assert!(out.contains(&format!("refine = {on}")), "{out}");
        assert_eq!(ok(&out), s);
    }
    // Not a bool: a Parse error naming the key and the value.
    for bad in ["\"yes\"", "1", "0.5"] {
        expect_parse(
            &with(&format!("[plan]\nrefine = {bad}\n")),
            &["plan.refine", bad, "expected a boolean"],
        );
    }
}

#[test]
fn bounds_with_lower_not_below_upper() {
    expect_each_invalid(&[
        (
            "[plan]\ntorque_bounds = [0.1, -0.1]\n",
            "plan.torque_bounds",
            "[0.1, -0.1]",
        ),
        (
            "[plan]\nangle_bounds = [1, 1]\n",
            "plan.angle_bounds",
            "[1, 1]",
        ),
        (
            "[plan]\nradius_bounds = [0.05, 0.005]\n",
            "plan.radius_bounds",
            "[0.05, 0.005]",
        ),
        (
            "[plan]\nposition_bounds = [[-0.4, 0.4], [0.4, -0.4]]\n",
            "plan.position_bounds[1]",
            "[0.4, -0.4]",
        ),
    ]);
    let reason = expect_invalid(
        &with("[plan]\nradius_bounds = [0, 0.05]\n"),
        "plan.radius_bounds",
        "[0, 0.05]",
    );
    assert!(reason.contains("> 0"), "{reason}");
}

#[test]
fn population_below_two() {
    expect_each_invalid(&[
        ("[plan]\npopulation = 1\n", "plan.population", "1"),
        ("[plan]\npopulation = -3\n", "plan.population", "-3"),
    ]);
    ok(&with("[plan]\npopulation = 2\n"));
}

#[test]
fn crossover_fraction_outside_unit_interval() {
    expect_each_invalid(&[
        (
            "[plan]\ncrossover_fraction = 1.5\n",
            "plan.crossover_fraction",
            "1.5",
        ),
        (
            "[plan]\ncrossover_fraction = -0.1\n",
            "plan.crossover_fraction",
            "-0.1",
        ),
    ]);
    ok(&with("[plan]\ncrossover_fraction = 0\n"));
    ok(&with("[plan]\ncrossover_fraction = 1\n"));
}

#[test]
fn elite_count_not_below_population() {
    expect_each_invalid(&[
        (
            "[plan]\npopulation = 20\nelite_count = 20\n",
            "plan.elite_count",
            "20",
        ),
        ("[plan]\nelite_count = 60\n", "plan.elite_count", "60"),
        ("[plan]\nelite_count = -1\n", "plan.elite_count", "-1"),
    ]);
    assert_eq!(
        ok(&with("[plan]\nelite_count = 0\n")).plan.elite_count,
        Some(0)
    );
}

#[test]
fn torque_bounds_excluding_every_feasible_torque() {
    let reason = expect_invalid(
        &with("[plan]\ntorque_bounds = [-0.01, 0.01]\nmin_abs_torque = 0.02\n"),
        "plan.torque_bounds",
        "[-0.01, 0.01]",
    );
    assert!(reason.contains("min_abs_torque"), "{reason}");
    // Default min_abs_torque 0.02, bounds within (-0.02, 0.02).
    expect_invalid(
        &with("[plan]\ntorque_bounds = [0.0, 0.015]\n"),
        "plan.torque_bounds",
        "[0, 0.015]",
    );
    // One feasible side is enough.
    ok(&with("[plan]\ntorque_bounds = [0.0, 0.05]\n"));
    ok(&with("[plan]\ntorque_bounds = [-0.05, 0.01]\n"));
    ok(&with(
        "[plan]\ntorque_bounds = [-0.01, 0.01]\nmin_abs_torque = 0\n",
    ));
}

#[test]
fn stall_generations_below_one() {
    expect_invalid(
        &with("[plan]\nstall_generations = 0\n"),
        "plan.stall_generations",
        "0",
    );
}

#[test]
fn generations_below_one() {
    expect_invalid(&with("[plan]\ngenerations = 0\n"), "plan.generations", "0");
}

#[test]
fn other_bad_plan_settings() {
    expect_each_invalid(&[
        ("[plan]\nseed = -1\n", "plan.seed", "-1"),
        (
            "[plan]\nstall_tolerance = -1e-6\n",
            "plan.stall_tolerance",
            "-0.000001",
        ),
        (
            "[plan]\nmin_abs_torque = -0.02\n",
            "plan.min_abs_torque",
            "-0.02",
        ),
    ]);
}

#[test]
fn angle_bounds_where_every_start_pose_hits_an_obstacle() {
    let text = with(
        "[start]\nangle = -1.0\n[[obstacle]]\nx = 0.2\ny = 0.01\nradius = 0.1\n\
         [plan]\nangle_bounds = [0, 0.1]\n",
    );
    let reason = expect_invalid(&text, "plan.angle_bounds", "[0, 0.1]");
    assert!(reason.contains("obstacle"), "{reason}");
    ok(&text.replace("angle_bounds = [0, 0.1]", "angle_bounds = [-1, 0.1]"));
}

#[test]
fn bad_target() {
    expect_each_invalid(&[
        (
            "[target]\nx = 0\ny = 0\nvelocity = [0, 0]\n",
            "target.velocity",
            "[0, 0]",
        ),
        (
            "[target]\nx = 0\ny = 0\norientation = [0.0, -0.0]\n",
            "target.orientation",
            "[0, -0]",
        ),
        (
            "[target]\nx = 0\ny = 0\nvelocity = [nan, 1]\n",
            "target.velocity[0]",
            "NaN",
        ),
        (
            "[target]\nx = 0\ny = 0\nwindow = [0.3, 0.2]\n",
            "target.window",
            "[0.3, 0.2]",
        ),
        (
            "[target]\nx = 0\ny = 0\nwindow = [0.2, 0.2]\n",
            "target.window",
            "[0.2, 0.2]",
        ),
        (
            "[target]\nx = 0\ny = 0\nwindow = [-0.1, 0.2]\n",
            "target.window",
            "[-0.1, 0.2]",
        ),
    ]);
    let reason = expect_invalid(
        &with("[target]\nx = 0\ny = 0\nwindow = [0.6, 0.7]\n"),
        "target.window",
        "[0.6, 0.7]",
    );
    assert!(reason.contains("sim.duration"), "{reason}");
    ok(&with("[target]\nx = 0\ny = 0\nwindow = [0, 0.7]\n"));
}
