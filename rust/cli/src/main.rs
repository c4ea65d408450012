//! `trunk-plan`: the standalone planner and simulator of trunkrs (no Python needed).
//!
//! ```text
//! trunk-plan simulate SCENARIO --out traj.csv [--torque T] [--angle A]
//! trunk-plan plan SCENARIO [--json] [--threads N] [--seed S] [--generations G] [--population P]
//! trunk-plan plan-obstacles SCENARIO [--json] [--threads N] [...]
//! trunk-plan map SCENARIO [--grid 41x41] [--threads N] --out map.json
//! ```
//!
//! Progress goes to stderr (one line per generation, unless `--quiet`); results to stdout (a
//! summary, or the plan result as JSON with `--json`). Errors print the core's message and exit
//! with status 2 (bad input) or 1 (anything else).

use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand};
use trunkrs_core::batch::{simulate_variant, Variant};
use trunkrs_core::ga::GenerationReport;
use trunkrs_core::plan::{self, PlanOptions, PlanResult};
use trunkrs_core::scenario::Scenario;
use trunkrs_core::TrunkError;

#[derive(Parser)]
#[command(
    name = "trunk-plan",
    version,
    about = "Simulate and plan flexible underactuated multilink manipulators (trunkrs)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate a scenario and write the trajectory CSV.
    Simulate {
        /// Scenario TOML file.
        scenario: PathBuf,
        /// Output CSV (t, theta_1..N, omega_1..N, tip_x, tip_y, n_contacts).
        #[arg(long)]
        out: PathBuf,
        /// Constant base torque, N·m (default: the scenario's torque).
        #[arg(long, allow_negative_numbers = true)]
        torque: Option<f64>,
        /// Straight start angle, rad (default: the scenario's start).
        #[arg(long, allow_negative_numbers = true)]
        angle: Option<f64>,
    },
    /// Plan the constant base torque and start angle that bring the tip to the target.
    Plan(PlanArgs),
    /// Plan the positions and radii of the scenario's obstacles (fixed torque and start).
    PlanObstacles(PlanArgs),
    /// Cost landscape over (start angle, torque) within the [plan] bounds, as JSON.
    Map {
        /// Scenario TOML file.
        scenario: PathBuf,
        /// Grid as ANGLESxTORQUES.
        #[arg(long, default_value = "41x41")]
        grid: String,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Output JSON file (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Args)]
struct PlanArgs {
    /// Scenario TOML file (with a [target] table).
    scenario: PathBuf,
    /// Print the plan result as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Worker threads (default: all cores). The result does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Override plan.seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Override plan.generations.
    #[arg(long)]
    generations: Option<usize>,
    /// Override plan.population.
    #[arg(long)]
    population: Option<usize>,
    /// No per-generation progress on stderr.
    #[arg(long, short)]
    quiet: bool,
}

/// A failure with its exit status.
struct Failure {
    message: String,
    code: u8,
}

impl From<TrunkError> for Failure {
    fn from(e: TrunkError) -> Self {
        let code = match e {
            TrunkError::InvalidInput { .. } | TrunkError::Parse { .. } | TrunkError::Io { .. } => 2,
            _ => 1,
        };
        Failure {
            message: e.to_string(),
            code,
        }
    }
}

fn io_failure(path: &Path, e: std::io::Error) -> Failure {
    Failure {
        message: format!("{}: {e}", path.display()),
        code: 1,
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let name = match &cli.command {
        Command::Simulate { .. } => "simulate",
        Command::Plan(_) => "plan",
        Command::PlanObstacles(_) => "plan-obstacles",
        Command::Map { .. } => "map",
    };
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("trunk-plan {name}: error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

fn run(command: Command) -> Result<(), Failure> {
    match command {
        Command::Simulate {
            scenario,
            out,
            torque,
            angle,
        } => {
            let sc = Scenario::from_path(&scenario)?;
            let variant = Variant {
                torque,
                angle,
                obstacles: None,
            };
            let start = Instant::now();
            let traj = simulate_variant(&sc, &variant)?;
            traj.write_csv(&out)?;
            eprintln!(
                "trunk-plan simulate: {} samples, {} contact events, {} steps in {:.3} s -> {}",
                traj.len(),
                traj.events.len(),
                traj.stats.steps,
                start.elapsed().as_secs_f64(),
                out.display()
            );
            Ok(())
        }
        Command::Plan(args) => run_plan(args, false),
        Command::PlanObstacles(args) => run_plan(args, true),
        Command::Map {
            scenario,
            grid,
            threads,
            out,
        } => {
            let sc = Scenario::from_path(&scenario)?;
            let (na, nt) = parse_grid(&grid)?;
            let p = &sc.plan;
            let angles = plan::linspace(p.angle_bounds[0], p.angle_bounds[1], na);
            let torques = plan::linspace(p.torque_bounds[0], p.torque_bounds[1], nt);
            let start = Instant::now();
            let map = plan::in_pool(threads, || plan::cost_map(&sc, &angles, &torques))??;
            eprintln!(
                "trunk-plan map: {}x{} grid ({} blocked, {} failed) in {:.2} s",
                na,
                nt,
                map.blocked,
                map.failed,
                start.elapsed().as_secs_f64()
            );
            let text = serde_json::to_string(&map).map_err(|e| Failure {
                message: e.to_string(),
                code: 1,
            })?;
            match out {
                Some(path) => std::fs::write(&path, text).map_err(|e| io_failure(&path, e))?,
                None => {
                    let _ = writeln!(std::io::stdout().lock(), "{text}");
                }
            }
            Ok(())
        }
    }
}

fn parse_grid(s: &str) -> Result<(usize, usize), Failure> {
    let bad = || Failure {
        message: format!("invalid value for `--grid`: {s} (expected ANGLESxTORQUES, e.g. 41x41)"),
        code: 2,
    };
    let (a, t) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let a: usize = a.trim().parse().map_err(|_| bad())?;
    let t: usize = t.trim().parse().map_err(|_| bad())?;
    if a == 0 || t == 0 {
        return Err(bad());
    }
    Ok((a, t))
}

fn progress_line(r: &GenerationReport, evals_per_s: f64) -> String {
    let best = r
        .best_cost
        .map_or_else(|| "none feasible".to_string(), |c| format!("{c:.6}"));
    let mean = r
        .mean_cost
        .map_or_else(|| "-".to_string(), |c| format!("{c:.6}"));
    format!(
        "gen {:>4}  best {best}  mean {mean}  evals {:>6} ({} failed)  stall {:>3}  {:.1} evals/s",
        r.generation, r.evaluations, r.failed_evaluations, r.stall_count, evals_per_s
    )
}

fn run_plan(args: PlanArgs, obstacles: bool) -> Result<(), Failure> {
    let sc = Scenario::from_path(&args.scenario)?;
    let options = PlanOptions {
        seed: args.seed,
        generations: args.generations,
        population: args.population,
        ..PlanOptions::default()
    };
    let quiet = args.quiet;
    let start = Instant::now();
    let mut observer = |r: &GenerationReport| {
        if !quiet {
            let rate = r.evaluations as f64 / start.elapsed().as_secs_f64().max(1e-9);
            let mut err = std::io::stderr().lock();
            let _ = writeln!(err, "{}", progress_line(r, rate));
        }
        ControlFlow::Continue(())
    };
    let result = plan::in_pool(args.threads, || {
        if obstacles {
            plan::plan_obstacles(&sc, &options, &mut observer)
        } else {
            plan::plan(&sc, &options, &mut observer)
        }
    })??;
    let wall = start.elapsed().as_secs_f64();
    if args.json {
        // The result's own field order, plus the run's wall time and threads (serde_json's
        // `Value` would sort the keys).
        let body = serde_json::to_string_pretty(&result).map_err(|e| Failure {
            message: e.to_string(),
            code: 1,
        })?;
        let threads = args
            .threads
            .map_or_else(|| "null".to_string(), |k| k.to_string());
        let head = body
            .trim_end()
            .strip_suffix('}')
            .unwrap_or(&body)
            .trim_end();
        let text = format!("{head},\n  \"wall_time_s\": {wall},\n  \"threads\": {threads}\n}}");
        // A closed stdout (e.g. `| head`) is not an error worth a panic.
        let _ = writeln!(std::io::stdout().lock(), "{text}");
    } else {
        print_summary(&result, wall);
    }
    Ok(())
}

fn print_summary(r: &PlanResult, wall: f64) {
    println!("stop reason: {:?}", r.stop_reason);
    for v in &r.variables {
        println!(
            "{:<20} = {:.6}   (bounds [{}, {}])",
            v.name, v.value, v.lower, v.upper
        );
    }
    match r.closest {
        Some(c) => {
            println!(
                "closest approach: {:.3} mm at t = {:.4} s, tip ({:.4}, {:.4}) m; cost {:.6} m",
                c.distance * 1e3,
                c.t,
                c.tip[0],
                c.tip[1],
                c.cost
            );
            if let Some(a) = c.velocity_angle {
                println!("velocity direction error: {:.2} deg", a.to_degrees());
            }
            if let Some(a) = c.orientation_angle {
                println!("orientation error: {:.2} deg", a.to_degrees());
            }
        }
        None => println!("no feasible plan found (violation {:.3e})", r.violation),
    }
    println!(
        "{} generations, {} simulations ({} failed), seed {}, {:.2} s wall",
        r.generations, r.evaluations, r.failed_evaluations, r.seed, wall
    );
}
