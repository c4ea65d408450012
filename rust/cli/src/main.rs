//! `trunk-plan`: the standalone planner and simulator of trunkrs (no Python needed).
//!
//! ```text
//! trunk-plan simulate SCENARIO --out traj.csv [--torque T] [--angle A]
//! trunk-plan plan SCENARIO [--json] [--threads N] [--seed S] [--generations G] [--population P]
//! trunk-plan plan-obstacles SCENARIO [--json] [--threads N] [...]
//! trunk-plan plan SCENARIO --plan-rtol 1e-4   # screen at a looser tolerance, verify at [sim]'s
//! trunk-plan plan SCENARIO --plan-contact-model rigid   # screen rigid, verify with [contact]'s
//! trunk-plan map SCENARIO [--grid 41x41] [--threads N] --out map.json
//! ```
//!
//! Progress goes to stderr (unless `--quiet`); results to stdout (a summary, or the plan result
//! as JSON with `--json`). Output files are checked writable before any work and written
//! atomically. Ctrl-C (or SIGTERM) stops the run within a fraction of a second; `plan` then
//! prints the best plan so far. Exit statuses are those of [`exit`]: 0 ok, 2 invalid input,
//! 3 solver failure, 130 interrupted.

mod exit;
mod output;
mod signals;

use std::io::{IsTerminal, Write};
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::{Args, Parser, Subcommand};
use exit::Failure;
use trunkrs_core::batch::{simulate_scenario, Control, Variant};
use trunkrs_core::ga::{GenerationReport, StopReason};
use trunkrs_core::params::ContactModel;
use trunkrs_core::plan::{self, PlanKind, PlanOptions};
use trunkrs_core::scenario::limits::{DEFAULT_MAX_EVALUATIONS, DEFAULT_MAX_GRID_POINTS};
use trunkrs_core::scenario::{contact_model_named, Scenario, TargetOverrides};

#[derive(Parser)]
#[command(
    name = "trunk-plan",
    version,
    about = "Simulate and plan flexible underactuated multilink manipulators (trunkrs)",
    after_help = "Exit status: 0 ok, 1 internal error, 2 invalid input (nothing was run), \
                  3 solver failure, 130 interrupted (Ctrl-C/SIGTERM; plan prints the best so \
                  far). Caps: --max-points (map), --max-evaluations (plan); see docs/cli.md and \
                  docs/limits.md."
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
        #[arg(long, allow_negative_numbers = true)]
        threads: Option<usize>,
        /// Output JSON file (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Largest grid (angles × torques) accepted; raise it explicitly for bigger maps.
        #[arg(long, default_value_t = DEFAULT_MAX_GRID_POINTS, allow_negative_numbers = true)]
        max_points: usize,
        /// No progress lines on stderr.
        #[arg(long, short)]
        quiet: bool,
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
    #[arg(long, allow_negative_numbers = true)]
    threads: Option<usize>,
    /// Override plan.seed.
    #[arg(long, allow_negative_numbers = true)]
    seed: Option<u64>,
    /// Override plan.generations.
    #[arg(long, allow_negative_numbers = true)]
    generations: Option<usize>,
    /// Override plan.population.
    #[arg(long, allow_negative_numbers = true)]
    population: Option<usize>,
    /// Largest population × (generations + 1) accepted; raise it explicitly for longer runs.
    #[arg(long, default_value_t = DEFAULT_MAX_EVALUATIONS, allow_negative_numbers = true)]
    max_evaluations: usize,
    /// No per-generation progress on stderr.
    #[arg(long, short)]
    quiet: bool,
    /// Replace target.x and target.y, m: X,Y.
    #[arg(long, value_parser = parse_pair, allow_hyphen_values = true, value_name = "X,Y")]
    target: Option<[f64; 2]>,
    /// Replace target.velocity (a direction): VX,VY.
    #[arg(long, value_parser = parse_pair, allow_hyphen_values = true, value_name = "VX,VY")]
    velocity: Option<[f64; 2]>,
    /// Replace target.orientation (direction of the last link): OX,OY.
    #[arg(long, value_parser = parse_pair, allow_hyphen_values = true, value_name = "OX,OY")]
    orientation: Option<[f64; 2]>,
    /// Replace target.window, s: T0,T1.
    #[arg(long, value_parser = parse_pair, allow_hyphen_values = true, value_name = "T0,T1")]
    window: Option<[f64; 2]>,
    /// Replace target.direction_weight, m per unit of 1 − cos(angle).
    #[arg(long)]
    direction_weight: Option<f64>,
    /// Override plan.rtol: relative tolerance of the GA's screening simulations (the best
    /// point is verified at sim.rtol).
    #[arg(long, allow_negative_numbers = true, value_name = "R")]
    plan_rtol: Option<f64>,
    /// Override plan.atol: absolute tolerance of the GA's screening simulations.
    #[arg(long, allow_negative_numbers = true, value_name = "A")]
    plan_atol: Option<f64>,
    /// Override plan.contact_model: contact model of the GA's screening simulations, penalty
    /// or rigid (the best point is verified with contact.model).
    #[arg(long, value_parser = parse_contact_model, value_name = "penalty|rigid")]
    plan_contact_model: Option<ContactModel>,
    /// Override plan.goal, m: stop once the best plan, verified with the scenario's own model
    /// and tolerances, passes within this (default 1e-4, 0.1 mm; 0: the paper's stall rule
    /// only).
    #[arg(long, allow_negative_numbers = true, value_name = "M")]
    goal: Option<f64>,
    /// The GA simulates as [sim] and [contact] say (plan.screen = false), without the default
    /// screening (rtol 1e-4, rigid contact).
    #[arg(long)]
    no_screen: bool,
    /// Refine the best point locally near the goal (plan.refine = true), also for a target
    /// with direction terms. Default (neither flag): plan.refine, absent on with a goal and a
    /// target without direction terms.
    #[arg(long, conflicts_with = "no_refine")]
    refine: bool,
    /// The GA alone near the goal (plan.refine = false): no local refinement.
    #[arg(long)]
    no_refine: bool,
}

/// `--plan-contact-model`: the values of `contact.model`, refused with the core's message.
fn parse_contact_model(s: &str) -> Result<ContactModel, String> {
    contact_model_named("plan.contact_model", s).map_err(|e| e.to_string())
}

/// `A,B` as two numbers.
fn parse_pair(s: &str) -> Result<[f64; 2], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [a, b] => match (a.parse::<f64>(), b.parse::<f64>()) {
            (Ok(a), Ok(b)) => Ok([a, b]),
            _ => Err(format!("expected two numbers A,B, got {s:?}")),
        },
        _ => Err(format!("expected two numbers A,B, got {s:?}")),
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
    let control = Control::new();
    signals::install(&control, name);
    match run(cli.command, &control) {
        Ok(()) => ExitCode::from(exit::OK),
        // A signal that ended the input early (a pipe closed by the same Ctrl-C) is still an
        // interruption, whatever the parser then said.
        Err(f) if f.code != exit::INTERRUPTED && signals::received().is_some() => {
            eprintln!(
                "trunk-plan {name}: interrupted ({} received; {})",
                signals::received().unwrap_or("signal"),
                f.message
            );
            ExitCode::from(exit::INTERRUPTED)
        }
        Err(f) if f.code == exit::INTERRUPTED => {
            eprintln!("trunk-plan {name}: interrupted ({})", f.message);
            ExitCode::from(f.code)
        }
        Err(f) => {
            eprintln!("trunk-plan {name}: error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

/// The failure of a run stopped by a signal.
fn interrupted(what: &str) -> Failure {
    Failure {
        message: format!(
            "{} received; {what}",
            signals::received().unwrap_or("signal")
        ),
        code: exit::INTERRUPTED,
    }
}

/// A line on stderr every few seconds (every half second on a terminal, overwriting itself)
/// with the work done so far, until `stop` is dropped.
fn progress_thread(
    label: &'static str,
    total: usize,
    control: &Control,
    quiet: bool,
) -> Option<std::sync::mpsc::Sender<()>> {
    if quiet {
        return None;
    }
    let (tx, rx) = std::sync::mpsc::channel::<()>();
    let control = control.clone();
    let tty = std::io::stderr().is_terminal();
    let every = Duration::from_millis(if tty { 500 } else { 3000 });
    let start = Instant::now();
    std::thread::spawn(move || {
        while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = rx.recv_timeout(every) {
            let done = control.done();
            let elapsed = start.elapsed().as_secs_f64();
            let eta = if done > 0 {
                format!(
                    ", about {:.0} s left",
                    elapsed * (total - done.min(total)) as f64 / done as f64
                )
            } else {
                String::new()
            };
            let line = format!(
                "{label}: {done}/{total} ({:.0} %) in {elapsed:.0} s{eta}",
                100.0 * done as f64 / total.max(1) as f64
            );
            let mut err = std::io::stderr().lock();
            let _ = if tty {
                write!(err, "\r{line}   ")
            } else {
                writeln!(err, "{line}")
            };
        }
        if tty {
            let _ = writeln!(std::io::stderr().lock());
        }
    });
    Some(tx)
}

fn run(command: Command, control: &Control) -> Result<(), Failure> {
    match command {
        Command::Simulate {
            scenario,
            out,
            torque,
            angle,
        } => {
            output::check_writable("--out", &out, &[("scenario", &scenario)])?;
            let sc = Scenario::from_path(&scenario)?;
            signals::input_read();
            // The overrides go through the scenario's validation (start pose, finite values).
            let sc = Variant {
                torque,
                angle,
                obstacles: None,
            }
            .apply(&sc)?;
            let start = Instant::now();
            let traj = simulate_scenario(&sc, control)?;
            if control.is_cancelled() {
                let t = traj.t.last().copied().unwrap_or(0.0);
                return Err(interrupted(&format!(
                    "stopped at t = {t:.4} s of {} s; nothing written",
                    sc.sim.duration
                )));
            }
            output::write_atomic(&out, traj.to_csv_string().as_bytes())?;
            eprintln!(
                "trunk-plan simulate: {} samples, {} contact events, {} steps in {:.3} s; {} -> {}",
                traj.len(),
                traj.events.len(),
                traj.stats.steps,
                start.elapsed().as_secs_f64(),
                [traj.contact_summary(), traj.graze_summary()]
                    .into_iter()
                    .filter(|s| !s.is_empty())
                    .collect::<Vec<_>>()
                    .join("; "),
                out.display()
            );
            Ok(())
        }
        Command::Plan(args) => run_plan(args, PlanKind::TorqueAngle, control),
        Command::PlanObstacles(args) => run_plan(args, PlanKind::Obstacles, control),
        Command::Map {
            scenario,
            grid,
            threads,
            out,
            max_points,
            quiet,
        } => {
            if let Some(path) = &out {
                output::check_writable("--out", path, &[("scenario", &scenario)])?;
            }
            check_threads(threads)?;
            let sc = Scenario::from_path(&scenario)?;
            signals::input_read();
            let (na, nt) = parse_grid(&grid)?;
            let total = na.checked_mul(nt);
            trunkrs_core::scenario::limits::check_cap("--grid", total, max_points, "--max-points")?;
            let total = total.unwrap_or(usize::MAX);
            let p = &sc.plan;
            let angles = plan::linspace(p.angle_bounds[0], p.angle_bounds[1], na);
            let torques = plan::linspace(p.torque_bounds[0], p.torque_bounds[1], nt);
            let start = Instant::now();
            let ticker = progress_thread("trunk-plan map", total, control, quiet);
            let map = plan::in_pool(threads, || {
                plan::cost_map_with(&sc, &angles, &torques, max_points, control)
            })??;
            drop(ticker);
            if control.is_cancelled() {
                return Err(interrupted(&format!(
                    "{} of {total} grid points computed; nothing written",
                    total - map.interrupted
                )));
            }
            eprintln!(
                "trunk-plan map: {}x{} grid ({} blocked, {} failed) in {:.2} s",
                na,
                nt,
                map.blocked,
                map.failed,
                start.elapsed().as_secs_f64()
            );
            let text = serde_json::to_string(&map).map_err(|e| Failure::internal(e.to_string()))?;
            match out {
                Some(path) => output::write_atomic(&path, text.as_bytes())?,
                None => print_stdout(&format!("{text}\n"))?,
            }
            Ok(())
        }
    }
}

fn parse_grid(s: &str) -> Result<(usize, usize), Failure> {
    let bad = || {
        Failure::input(format!(
            "invalid value for `--grid`: {s} (expected ANGLESxTORQUES, e.g. 41x41)"
        ))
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

/// Seconds between plan progress lines when stderr is not a terminal.
const LOG_INTERVAL: Duration = Duration::from_secs(5);

fn run_plan(args: PlanArgs, kind: PlanKind, control: &Control) -> Result<(), Failure> {
    check_threads(args.threads)?;
    let sc = Scenario::from_path(&args.scenario)?;
    signals::input_read();
    let sc = sc.with_target(&TargetOverrides {
        position: args.target,
        velocity: args.velocity,
        orientation: args.orientation,
        window: args.window,
        direction_weight: args.direction_weight,
    })?;
    let options = PlanOptions {
        kind,
        seed: args.seed,
        generations: args.generations,
        population: args.population,
        max_evaluations: Some(args.max_evaluations),
        rtol: args.plan_rtol,
        atol: args.plan_atol,
        contact_model: args.plan_contact_model,
        goal: args.goal,
        screen: args.no_screen.then_some(false),
        refine: match (args.refine, args.no_refine) {
            (true, _) => Some(true),
            (_, true) => Some(false),
            _ => None,
        },
        ..PlanOptions::default()
    };
    // Validate the settings (and the budget cap) before the first simulation.
    plan::effective_settings(&sc.plan, &options)?;
    let quiet = args.quiet;
    let start = Instant::now();
    // On a terminal a line per generation; otherwise (a log) one every few seconds.
    let every = if std::io::stderr().is_terminal() {
        Duration::ZERO
    } else {
        LOG_INTERVAL
    };
    let mut last_line: Option<Instant> = None;
    let observer = |r: &GenerationReport| {
        let due = last_line.is_none_or(|t| t.elapsed() >= every);
        if !quiet && due {
            last_line = Some(Instant::now());
            let rate = r.evaluations as f64 / start.elapsed().as_secs_f64().max(1e-9);
            let mut err = std::io::stderr().lock();
            let _ = writeln!(err, "{}", progress_line(r, rate));
        }
        ControlFlow::Continue(())
    };
    let result = plan::in_pool(args.threads, || {
        let hooks = plan::Hooks::default().observer(observer).control(control);
        plan::plan(&sc, &options, hooks)
    })??;
    let was_interrupted = result.stop_reason == StopReason::Interrupted;
    if was_interrupted {
        eprintln!(
            "trunk-plan: interrupted after {} generations; the best plan so far follows",
            result.generations
        );
    }
    let wall = start.elapsed().as_secs_f64();
    if args.json {
        // The result's own field order, plus the run's wall time and threads (serde_json's
        // `Value` would sort the keys).
        let body =
            serde_json::to_string_pretty(&result).map_err(|e| Failure::internal(e.to_string()))?;
        let threads = args
            .threads
            .map_or_else(|| "null".to_string(), |k| k.to_string());
        let head = body
            .trim_end()
            .strip_suffix('}')
            .unwrap_or(&body)
            .trim_end();
        let text = format!("{head},\n  \"wall_time_s\": {wall},\n  \"threads\": {threads}\n}}");
        print_stdout(&format!("{text}\n"))?;
    } else {
        print_stdout(&format!("{}\n", result.summary(Some(&sc), wall)))?;
    }
    if was_interrupted {
        return Err(interrupted("printed the best plan so far"));
    }
    Ok(())
}

/// `--threads`: 1 to the cap of docs/limits.md (a huge count took minutes to start).
fn check_threads(threads: Option<usize>) -> Result<(), Failure> {
    Ok(trunkrs_core::scenario::limits::check_threads(
        "--threads",
        threads,
    )?)
}

/// Write `text` to stdout; a closed stdout (`| head`) is an error naming it, not a panic.
fn print_stdout(text: &str) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| {
            Failure::input(if e.kind() == std::io::ErrorKind::BrokenPipe {
                "stdout was closed before the result was written (broken pipe)".to_string()
            } else {
                format!("cannot write to stdout: {e}")
            })
        })
}
