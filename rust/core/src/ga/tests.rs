//! End-to-end tests of `minimize` on cheap analytic problems.

use std::ops::ControlFlow;
use std::sync::Mutex;

use super::*;
use crate::error::TrunkError;

fn run<P: Problem>(p: &P, s: &GaSettings) -> GaResult {
    minimize(p, s, &mut |_| ControlFlow::Continue(())).expect("valid settings")
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool")
        .install(f)
}

struct Sphere {
    shift: Vec<f64>,
}
impl Problem for Sphere {
    fn dim(&self) -> usize {
        self.shift.len()
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![-5.0; self.dim()], vec![5.0; self.dim()])
    }
    fn evaluate(&self, x: &[f64]) -> Option<f64> {
        Some(
            x.iter()
                .zip(&self.shift)
                .map(|(a, s)| (a - s).powi(2))
                .sum(),
        )
    }
}

/// Rosenbrock with its minimum moved to (1.3, 0.5).
struct ShiftedRosenbrock;
impl Problem for ShiftedRosenbrock {
    fn dim(&self) -> usize {
        2
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![-3.0, -3.0], vec![3.0, 3.0])
    }
    fn evaluate(&self, x: &[f64]) -> Option<f64> {
        let (a, b) = (x[0] - 0.3, x[1] + 0.5);
        Some(100.0 * (b - a * a).powi(2) + (1.0 - a).powi(2))
    }
}

struct Rastrigin;
impl Problem for Rastrigin {
    fn dim(&self) -> usize {
        2
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![-5.12; 2], vec![5.12; 2])
    }
    fn evaluate(&self, x: &[f64]) -> Option<f64> {
        let tau = std::f64::consts::TAU;
        Some(
            20.0 + x
                .iter()
                .map(|v| v * v - 10.0 * (tau * v).cos())
                .sum::<f64>(),
        )
    }
}

struct Constant;
impl Problem for Constant {
    fn dim(&self) -> usize {
        3
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![0.0; 3], vec![1.0; 3])
    }
    fn evaluate(&self, _x: &[f64]) -> Option<f64> {
        Some(4.0)
    }
}

const BAND: f64 = 0.02;

/// A torque-like variable x0 ∈ [-0.1, 0.1] with the forbidden band |x0| < 0.02 and an angle-like
/// x1 ∈ [-π, π]. The unconstrained optimum (0.005, 0.3) lies inside the band; the constrained
/// one is (0.02, 0.3). Optional repair; optional failures; records every evaluated point.
struct Band {
    repair: bool,
    fail_above: Option<f64>,
    seen: Mutex<Vec<Vec<f64>>>,
}
impl Band {
    fn new(repair: bool, fail_above: Option<f64>) -> Self {
        Band {
            repair,
            fail_above,
            seen: Mutex::new(Vec::new()),
        }
    }
}
impl Problem for Band {
    fn dim(&self) -> usize {
        2
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let pi = std::f64::consts::PI;
        (vec![-0.1, -pi], vec![0.1, pi])
    }
    fn evaluate(&self, x: &[f64]) -> Option<f64> {
        self.seen.lock().unwrap().push(x.to_vec());
        if self.fail_above.is_some_and(|t| x[1] > t) {
            return None;
        }
        // Rippled in x1 so the run is not trivially unimodal.
        Some(
            (x[0] - 0.005).powi(2)
                + 0.01 * (x[1] - 0.3).powi(2) * (1.0 + 0.5 * (5.0 * x[1]).sin().powi(2)),
        )
    }
    fn constraint_violation(&self, x: &[f64]) -> f64 {
        (BAND - x[0].abs()).max(0.0)
    }
    fn repair(&self, x: &mut [f64]) {
        // Mirror out of the band across its nearer edge.
        if self.repair && x[0].abs() < BAND {
            let s = if x[0] < 0.0 { -1.0 } else { 1.0 };
            x[0] = s * (2.0 * BAND - x[0].abs());
        }
    }
}

fn quick() -> GaSettings {
    GaSettings {
        max_generations: 120,
        stall_generations: 30,
        ..GaSettings::default()
    }
}

#[test]
fn same_seed_is_bit_identical_across_thread_counts() {
    let s = GaSettings {
        seed: 42,
        ..quick()
    };
    let reference = in_pool(1, || run(&Band::new(true, Some(2.0)), &s));
    let reference_json = serde_json::to_string(&reference).unwrap();
    assert!(
        reference.failed_evaluations > 0,
        "exercise the failure path too"
    );
    for threads in [2, 4, 16] {
        let r = in_pool(threads, || run(&Band::new(true, Some(2.0)), &s));
        assert_eq!(r, reference, "{threads} threads");
        assert_eq!(serde_json::to_string(&r).unwrap(), reference_json);
    }
    // Also with the multimodal Rastrigin, which has a longer, branchier history.
    let a = in_pool(1, || run(&Rastrigin, &s));
    let b = in_pool(2, || run(&Rastrigin, &s));
    assert_eq!(a, b);
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
}

#[test]
fn different_seeds_give_different_runs() {
    let a = run(&Rastrigin, &GaSettings { seed: 1, ..quick() });
    let b = run(&Rastrigin, &GaSettings { seed: 2, ..quick() });
    assert_eq!(a.seed, 1);
    assert_eq!(b.seed, 2);
    assert_ne!(a.history, b.history);
    assert_ne!(a.best_x, b.best_x);
}

#[test]
fn every_evaluated_point_is_in_bounds_and_feasible() {
    for repair in [true, false] {
        let p = Band::new(repair, None);
        let r = run(&p, &quick());
        let seen = p.seen.lock().unwrap();
        let (lo, hi) = p.bounds();
        assert_eq!(seen.len(), r.evaluations);
        for x in seen.iter() {
            for j in 0..2 {
                assert!(x[j] >= lo[j] && x[j] <= hi[j], "out of bounds: {x:?}");
            }
            assert!(x[0].abs() >= BAND, "inside the forbidden band: {x:?}");
        }
    }
    // Blend crossover and mutation overshoot a tight box often; reflection must catch all.
    let p = Band::new(true, None);
    let s = GaSettings {
        crossover: Crossover::Blend { alpha: 2.0 },
        mutation_scale: 3.0,
        mutation_shrink: 0.0,
        ..quick()
    };
    run(&p, &s);
    let seen = p.seen.lock().unwrap();
    assert!(seen
        .iter()
        .all(|x| x[0].abs() >= BAND && x[0].abs() <= 0.1 && x[1].abs() <= std::f64::consts::PI));
}

#[test]
fn band_constraint_converges_to_its_edge() {
    for repair in [true, false] {
        for seed in [1, 2, 3] {
            let p = Band::new(repair, None);
            let r = run(
                &p,
                &GaSettings {
                    seed,
                    ..GaSettings::default()
                },
            );
            assert_eq!(r.best_violation, 0.0);
            assert!(
                (r.best_x[0] - BAND).abs() < 1e-5 && (r.best_x[1] - 0.3).abs() < 5e-3,
                "repair {repair}, seed {seed}: {:?}",
                r.best_x
            );
        }
    }
}

#[test]
fn constant_cost_stalls_after_exactly_stall_generations() {
    for sg in [1, 7, 50] {
        let s = GaSettings {
            stall_generations: sg,
            ..GaSettings::default()
        };
        let r = run(&Constant, &s);
        assert_eq!(r.stop_reason, StopReason::Stall);
        assert_eq!(r.generations, sg);
        assert_eq!(r.history.len(), sg + 1);
        // 50 initial evaluations, then 47 per generation (3 elites are not re-evaluated).
        assert_eq!(r.evaluations, 50 + sg * 47);
        assert_eq!(r.settings.elite_count, Some(3));
    }
    // A tolerance no improvement can beat makes an improving problem stall the same way.
    let s = GaSettings {
        stall_tolerance: 1e9,
        stall_generations: 10,
        ..GaSettings::default()
    };
    let r = run(
        &Sphere {
            shift: vec![0.5; 2],
        },
        &s,
    );
    assert_eq!((r.stop_reason, r.generations), (StopReason::Stall, 10));
}

#[test]
fn stall_count_in_reports_matches_the_stop() {
    let mut counts = Vec::new();
    let s = GaSettings {
        stall_generations: 20,
        ..GaSettings::default()
    };
    let r = minimize(
        &Sphere {
            shift: vec![1.0; 3],
        },
        &s,
        &mut |rep| {
            counts.push(rep.stall_count);
            ControlFlow::Continue(())
        },
    )
    .unwrap();
    assert_eq!(r.stop_reason, StopReason::Stall);
    assert_eq!(*counts.last().unwrap(), 20);
    assert!(counts[..counts.len() - 1].iter().all(|&c| c < 20));
    assert!(r.generations > 20, "the sphere improves for a while first");
}

#[test]
fn generation_cap_holds() {
    let s = GaSettings {
        max_generations: 7,
        ..GaSettings::default()
    };
    let r = run(
        &Sphere {
            shift: vec![0.0; 4],
        },
        &s,
    );
    assert_eq!(r.stop_reason, StopReason::Generations);
    assert_eq!(r.generations, 7);
    assert_eq!(r.history.len(), 8);
    assert_eq!(r.evaluations, 50 + 7 * 47);
    let r = run(
        &Sphere {
            shift: vec![0.0; 4],
        },
        &GaSettings {
            max_generations: 0,
            ..GaSettings::default()
        },
    );
    assert_eq!((r.generations, r.evaluations), (0, 50));
    assert_eq!(r.stop_reason, StopReason::Generations);
}

#[test]
fn finds_known_optima() {
    let r = run(
        &Sphere {
            shift: vec![0.7, -1.2, 2.5],
        },
        &GaSettings::default(),
    );
    let err = r
        .best_x
        .iter()
        .zip([0.7, -1.2, 2.5])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-5, "sphere {:?}", r.best_x);

    let r = run(&ShiftedRosenbrock, &GaSettings::default());
    assert!(
        (r.best_x[0] - 1.3).abs() < 5e-3 && (r.best_x[1] - 0.5).abs() < 1e-2,
        "rosenbrock {:?} cost {:?}",
        r.best_x,
        r.best_cost
    );

    for seed in 1..=5 {
        let r = run(
            &Rastrigin,
            &GaSettings {
                seed,
                ..GaSettings::default()
            },
        );
        assert!(
            r.best_x.iter().all(|v| v.abs() < 1e-6),
            "rastrigin seed {seed}: {:?} cost {:?}",
            r.best_x,
            r.best_cost
        );
    }
}

#[test]
fn failed_evaluations_are_counted_and_do_not_abort() {
    // Fails for x1 > 0: half the box.
    let p = Band::new(true, Some(0.0));
    let r = run(&p, &quick());
    assert!(r.failed_evaluations > 10);
    assert!(r.failed_evaluations < r.evaluations);
    assert_eq!(r.best_violation, 0.0);
    assert!(r.best_x[1] <= 0.0);
    let fails = p.seen.lock().unwrap().iter().filter(|x| x[1] > 0.0).count();
    assert_eq!(fails, r.failed_evaluations);

    // Everything fails: the run still ends normally, with nothing feasible.
    let p = Band::new(true, Some(-10.0));
    let r = run(
        &p,
        &GaSettings {
            stall_generations: 5,
            ..quick()
        },
    );
    assert_eq!(r.failed_evaluations, r.evaluations);
    assert_eq!(r.best_cost, None);
    assert_eq!(r.best_violation, FAILED_VIOLATION);
    assert_eq!(r.stop_reason, StopReason::Stall);
    assert!(r
        .history
        .iter()
        .all(|h| h.best_cost.is_none() && h.mean_cost.is_none()));
    let json = serde_json::to_string(&r).unwrap();
    assert!(json.contains("\"best_cost\":null"));
}

#[test]
fn target_cost_and_observer_stop_the_run() {
    let s = GaSettings {
        target_cost: Some(1e-2),
        ..GaSettings::default()
    };
    let r = run(
        &Sphere {
            shift: vec![0.3; 2],
        },
        &s,
    );
    assert_eq!(r.stop_reason, StopReason::TargetReached);
    assert!(r.best_cost.unwrap() <= 1e-2);
    assert!(r.history[..r.generations]
        .iter()
        .all(|h| h.best_cost.unwrap() > 1e-2));

    let mut seen = Vec::new();
    let r = minimize(&Rastrigin, &GaSettings::default(), &mut |rep| {
        seen.push((rep.generation, rep.evaluations));
        if rep.generation == 3 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })
    .unwrap();
    assert_eq!(r.stop_reason, StopReason::Observer);
    assert_eq!(r.generations, 3);
    assert_eq!(seen, vec![(0, 50), (1, 97), (2, 144), (3, 191)]);
}

#[test]
fn initial_population_is_used_and_history_is_monotone() {
    let s = GaSettings {
        initial_population: Some(vec![vec![0.0, 0.0]]),
        max_generations: 5,
        ..GaSettings::default()
    };
    let r = run(&Rastrigin, &s);
    assert_eq!(r.history[0].best_cost, Some(0.0));
    assert_eq!(r.best_x, vec![0.0, 0.0]);
    let r = run(&Rastrigin, &quick());
    for w in r.history.windows(2) {
        assert!(w[1].best_cost.unwrap() <= w[0].best_cost.unwrap());
    }
    let json = serde_json::to_value(&r).unwrap();
    assert_eq!(json["version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(json["stop_reason"], "stall");
    assert_eq!(json["settings"]["population"], 50);
}

#[test]
fn scattered_crossover_also_works() {
    let s = GaSettings {
        crossover: Crossover::Scattered,
        ..GaSettings::default()
    };
    let r = run(
        &Sphere {
            shift: vec![0.7, -1.2],
        },
        &s,
    );
    assert!(r.best_cost.unwrap() < 1e-3, "{:?}", r.best_cost);
}

fn key_of(e: TrunkError) -> String {
    match e {
        TrunkError::InvalidInput { key, .. } => key,
        other => panic!("expected InvalidInput, got {other:?}"),
    }
}

/// The key the error of a run of the 2-d sphere with settings `s` names.
fn settings_error(s: GaSettings) -> String {
    let p = Sphere {
        shift: vec![0.0; 2],
    };
    key_of(minimize(&p, &s, &mut |_| ControlFlow::Continue(())).unwrap_err())
}

#[test]
fn bad_settings_name_the_field() {
    let d = GaSettings::default;
    let nan = f64::NAN;
    let cases = [
        (
            GaSettings {
                population: 1,
                ..d()
            },
            "population",
        ),
        (
            GaSettings {
                elite_count: Some(50),
                ..d()
            },
            "elite_count",
        ),
        (
            GaSettings {
                crossover_fraction: 1.5,
                ..d()
            },
            "crossover_fraction",
        ),
        (
            GaSettings {
                crossover_fraction: nan,
                ..d()
            },
            "crossover_fraction",
        ),
        (
            GaSettings {
                stall_generations: 0,
                ..d()
            },
            "stall_generations",
        ),
        (
            GaSettings {
                stall_tolerance: -1.0,
                ..d()
            },
            "stall_tolerance",
        ),
        (
            GaSettings {
                stall_tolerance: nan,
                ..d()
            },
            "stall_tolerance",
        ),
        (
            GaSettings {
                tournament_size: 0,
                ..d()
            },
            "tournament_size",
        ),
        (
            GaSettings {
                mutation_scale: 0.0,
                ..d()
            },
            "mutation_scale",
        ),
        (
            GaSettings {
                mutation_shrink: 2.0,
                ..d()
            },
            "mutation_shrink",
        ),
        (
            GaSettings {
                target_cost: Some(nan),
                ..d()
            },
            "target_cost",
        ),
        (
            GaSettings {
                crossover: Crossover::Blend { alpha: -0.1 },
                ..d()
            },
            "crossover.alpha",
        ),
    ];
    for (settings, key) in cases {
        assert_eq!(settings_error(settings), key);
    }
}

#[test]
fn a_bad_initial_population_names_the_row_and_column() {
    let given = |rows: Vec<Vec<f64>>| GaSettings {
        initial_population: Some(rows),
        ..GaSettings::default()
    };
    assert_eq!(
        settings_error(given(vec![vec![0.0]])),
        "initial_population[0]"
    );
    assert_eq!(
        settings_error(given(vec![vec![0.0, 0.0], vec![0.0, 9.0]])),
        "initial_population[1][1]"
    );
    // More rows than the population (50).
    assert_eq!(
        settings_error(given(vec![vec![0.0, 0.0]; 51])),
        "initial_population"
    );
}

#[test]
fn population_two_is_the_smallest_valid_run() {
    // Population 2 with the default elite count (1).
    let p = Sphere {
        shift: vec![0.0; 2],
    };
    let s = GaSettings {
        population: 2,
        max_generations: 3,
        ..GaSettings::default()
    };
    assert!(minimize(&p, &s, &mut |_| ControlFlow::Continue(())).is_ok());
}

struct BadBounds(Vec<f64>, Vec<f64>);
impl Problem for BadBounds {
    fn dim(&self) -> usize {
        2
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (self.0.clone(), self.1.clone())
    }
    fn evaluate(&self, _x: &[f64]) -> Option<f64> {
        Some(0.0)
    }
}

struct NoVariables;
impl Problem for NoVariables {
    fn dim(&self) -> usize {
        0
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![], vec![])
    }
    fn evaluate(&self, _x: &[f64]) -> Option<f64> {
        Some(0.0)
    }
}

#[test]
fn bad_bounds_name_the_field() {
    let s = GaSettings::default();
    let err =
        |p: &dyn Problem| key_of(minimize(p, &s, &mut |_| ControlFlow::Continue(())).unwrap_err());
    assert_eq!(err(&NoVariables), "bounds");
    assert_eq!(err(&BadBounds(vec![0.0, 1.0], vec![1.0, 0.5])), "bounds[1]");
    assert_eq!(err(&BadBounds(vec![0.0], vec![1.0, 1.0])), "bounds.lower");
    assert_eq!(
        err(&BadBounds(vec![0.0, f64::NAN], vec![1.0, 1.0])),
        "bounds.lower[1]"
    );
    assert_eq!(
        err(&BadBounds(vec![0.0, 0.0], vec![f64::INFINITY, 1.0])),
        "bounds.upper[0]"
    );
    // Equal bounds fix a variable; that is allowed and respected.
    let r = run(&BadBounds(vec![0.0, 0.25], vec![1.0, 0.25]), &quick());
    assert_eq!(r.best_x[1], 0.25);
}

#[test]
fn full_budget_rastrigin_run() {
    // The paper's budget with the stall rule out of the way: 50 initial evaluations plus 47 per
    // generation for 500 generations. Run with --nocapture to see the wall time.
    let s = GaSettings {
        stall_generations: 10_000,
        ..GaSettings::default()
    };
    let t = std::time::Instant::now();
    let r = run(&Rastrigin, &s);
    eprintln!("2-D Rastrigin, 50 x 500: {:?}", t.elapsed());
    assert_eq!(r.stop_reason, StopReason::Generations);
    assert_eq!((r.generations, r.evaluations), (500, 50 + 500 * 47));
    assert!(r.best_cost.unwrap() < 1e-12);
}

#[test]
fn settings_deserialise_with_defaults_and_reject_unknown_keys() {
    let s: GaSettings = serde_json::from_str(
        r#"{"population": 20, "generations": 40, "crossover": {"kind": "scattered"}}"#,
    )
    .unwrap();
    assert_eq!(
        s,
        GaSettings {
            population: 20,
            max_generations: 40,
            crossover: Crossover::Scattered,
            ..GaSettings::default()
        }
    );
    let round: GaSettings =
        serde_json::from_str(&serde_json::to_string(&GaSettings::default()).unwrap()).unwrap();
    assert_eq!(round, GaSettings::default());
    let err = serde_json::from_str::<GaSettings>(r#"{"populaton": 20}"#).unwrap_err();
    assert!(err.to_string().contains("populaton"), "{err}");
}

#[test]
fn observer_runs_on_the_calling_thread() {
    in_pool(2, || {
        let caller = std::thread::current().id();
        let mut calls = 0;
        minimize(&Rastrigin, &quick(), &mut |_| {
            assert_eq!(std::thread::current().id(), caller);
            calls += 1;
            ControlFlow::Continue(())
        })
        .map(|r| assert_eq!(calls, r.generations + 1))
        .unwrap();
    });
}

/// A distance to a line of the plane, `|x0 + 0.3·x1 − 0.2|` (a V-shaped valley, zero on the
/// line), with a slightly curved valley and every evaluated point recorded.
struct Valley {
    seen: Mutex<Vec<Vec<f64>>>,
}
impl Problem for Valley {
    fn dim(&self) -> usize {
        2
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![-1.0, -1.0], vec![1.0, 1.0])
    }
    fn evaluate(&self, x: &[f64]) -> Option<f64> {
        self.seen.lock().unwrap().push(x.to_vec());
        Some((x[0] + 0.3 * x[1] + 0.1 * x[1] * x[1] - 0.2).abs())
    }
}

#[test]
fn the_refinement_reaches_the_goal_in_fewer_evaluations_and_is_reproducible() {
    let goal = 1e-6;
    let settings = |refine| GaSettings {
        population: 20,
        goal: Some(goal),
        refine,
        ..quick()
    };
    let valley = || Valley {
        seen: Mutex::new(Vec::new()),
    };
    let plain = run(&valley(), &settings(false));
    let p = valley();
    let refined = in_pool(1, || run(&p, &settings(true)));
    assert_eq!(refined.stop_reason, StopReason::Goal);
    assert!(refined.best_cost.unwrap() <= 0.5 * goal, "{refined:?}");
    assert!(refined.refinements > 0 && refined.refinements < 20);
    assert_eq!(plain.refinements, 0);
    assert!(
        refined.evaluations < plain.evaluations,
        "{} against {}",
        refined.evaluations,
        plain.evaluations
    );
    // Every evaluation is counted, and every evaluated point is inside the bounds.
    let seen = p.seen.lock().unwrap();
    assert_eq!(seen.len(), refined.evaluations + refined.verifications);
    assert!(seen.iter().flatten().all(|v| (-1.0..=1.0).contains(v)));
    // The same result for any thread count.
    for threads in [2, 3] {
        assert_eq!(
            in_pool(threads, || run(&valley(), &settings(true))),
            refined
        );
    }
    // Without a goal there is no refinement: the GA alone.
    let no_goal = GaSettings {
        goal: None,
        ..settings(true)
    };
    let a = run(&valley(), &no_goal);
    let b = run(
        &valley(),
        &GaSettings {
            refine: false,
            ..no_goal.clone()
        },
    );
    assert_eq!(a.refinements, 0);
    assert_eq!(a.history, b.history);
}
