//! One simulation: integrate the chain from a start state with the chosen stepper, locate every
//! contact onset, release and regime switch on the dense output, restart the integrator there with the new active set,
//! and sample the trajectory every `output_dt`. Guards turn every failure into a typed error:
//! step budget, step-size underflow, divergence (non-finite or runaway state, an obstacle passed
//! through) and contact chattering.

use crate::dynamics::contact::{Active, Pair, Regime};
use crate::dynamics::model::{Model, Workspace};
use crate::error::{Result, TrunkError};
use crate::integrator::bdf::Bdf;
use crate::integrator::graze::GrazeWatch;
use crate::integrator::phases::ByPhase;
use crate::integrator::radau::Radau;
use crate::integrator::rigid_events;
use crate::integrator::sdirk::Sdirk;
use crate::integrator::stepper::{DenseOutput, Stepper};
use crate::integrator::sweep_bound::{sweep_bound, Sweep};
use crate::integrator::system::{StepFailure, System};
use crate::params::Method;
use crate::params::{Sim, Start};
use crate::stats::SolverStats;
use crate::trajectory::{ContactEvent, EventKind, Trajectory};
use std::collections::{HashMap, VecDeque};

/// More state changes than this for one pair within `CHATTER_WINDOW` is reported as chattering.
/// At the default μ = 10 a link that lifts off a stuck contact can roll over the obstacle as a
/// train of touches of about 1 µs, 10–40 µs apart (docs/integrator.md, "Bouncing at μ = 10").
/// The train is the law's own and resolved: the independent model shows it too, and trunkrs'
/// final tip on it moves by 2–4 µm from the default tolerances to rtol 1e-10. Two Fig. 12
/// motions reach 115 and 127 changes per ms there, and 552 random layouts of
/// examples/movable_b.toml at most 253, so the guard (100 until December 2026) stands at 300.
/// A link touching at the joint beside a contact of its neighbour reached 658 per ms in that
/// sample and, allowed, ran out of steps (150,000 steps for 0.04 s): it stays an error.
pub const CHATTER_EVENTS: usize = 300;
/// Window of the chattering test, s.
pub const CHATTER_WINDOW: f64 = 1e-3;
/// More regime switches than this for one contact within `FLIP_WINDOW` switch that contact to
/// the live law (see `Active::live`).
const FLIP_EVENTS: usize = 6;
/// Window of the regime-flip test, s.
const FLIP_WINDOW: f64 = 1e-3;
/// Angular rates beyond this are treated as divergence, rad/s.
const MAX_RATE: f64 = 1e6;

/// Run one simulation to `sim.duration`.
pub fn simulate(model: &Model, start: &Start, sim: &Sim) -> Result<Trajectory> {
    simulate_with(model, start, sim, &mut |_, _| true)
}

fn check_start(model: &Model, start: &Start) -> Result<()> {
    let n = model.n;
    for (key, v) in [
        ("start.angles", &start.angles),
        ("start.rates", &start.rates),
    ] {
        if v.len() != n {
            return Err(TrunkError::invalid(
                key,
                format!("a list of {} values", v.len()),
                format!("must have one value per link ({n})"),
            ));
        }
        for (i, x) in v.iter().enumerate() {
            if !x.is_finite() {
                return Err(TrunkError::invalid(
                    format!("{key}[{i}]"),
                    x,
                    "must be finite",
                ));
            }
        }
    }
    Ok(())
}

/// The event function of every (link, obstacle) pair at angles `theta`, written into `g`.
fn event_values(model: &Model, theta: &[f64], ws: &mut Workspace, g: &mut [f64]) {
    if model.obstacles.is_empty() {
        return; // no pairs (and no kinematics needed by the callers)
    }
    model.kinematics(theta, ws);
    let k = model.obstacles.len();
    for link in 0..model.n {
        for obstacle in 0..k {
            g[link * k + obstacle] = model.pair_geometry(Pair { link, obstacle }, ws).event;
        }
    }
}

/// Like [`simulate`], calling `observer(t, tip)` at every output sample; when it returns false the
/// simulation stops early and the trajectory ends at that sample.
pub fn simulate_with(
    model: &Model,
    start: &Start,
    sim: &Sim,
    observer: &mut dyn FnMut(f64, [f64; 2]) -> bool,
) -> Result<Trajectory> {
    simulate_cancellable(model, start, sim, observer, &|| false)
}

/// Like [`simulate_with`], also asking `cancelled()` before every integrator step: when it
/// returns true the run stops at once and the trajectory ends at the last output sample reached
/// (so a coarse `output_dt` does not delay a cancel).
pub fn simulate_cancellable(
    model: &Model,
    start: &Start,
    sim: &Sim,
    observer: &mut dyn FnMut(f64, [f64; 2]) -> bool,
    cancelled: &dyn Fn() -> bool,
) -> Result<Trajectory> {
    match sim.solver.method {
        Method::Sdirk4 => run(model, start, sim, observer, cancelled, Sdirk::new),
        Method::Radau5 => run(model, start, sim, observer, cancelled, Radau::new),
        Method::Bdf => run(model, start, sim, observer, cancelled, Bdf::new),
        Method::Auto => run(model, start, sim, observer, cancelled, ByPhase::new),
        Method::Esdirk4 => run(
            model,
            start,
            sim,
            observer,
            cancelled,
            |s, t, y, r, a, m, h| {
                Sdirk::new(s, t, y, r, a, m, h).with_tableau(crate::integrator::sdirk::esdirk4())
            },
        ),
    }
}

type Make<S> = fn(&mut System, f64, Vec<f64>, f64, Vec<f64>, f64, f64) -> S;

fn run<S: Stepper>(
    model: &Model,
    start: &Start,
    sim: &Sim,
    observer: &mut dyn FnMut(f64, [f64; 2]) -> bool,
    cancelled: &dyn Fn() -> bool,
    make: Make<S>,
) -> Result<Trajectory> {
    sim.validate()?;
    check_start(model, start)?;
    let mut run = Run::start(model, start, sim, observer)?;
    let mut stop = !run.sample_start();
    while !stop && run.t < sim.duration {
        stop = run.segment(make, cancelled)?;
    }
    let mut traj = run.traj;
    traj.stats = run.stats;
    run.graze.report(&mut traj.stats);
    Ok(traj)
}

/// What one simulation carries from segment to segment. A segment runs one stepper from the
/// start or a restart to the next located event, torque breakpoint or the end.
struct Run<'a> {
    model: &'a Model,
    sim: &'a Sim,
    observer: &'a mut dyn FnMut(f64, [f64; 2]) -> bool,
    /// Output sample times, and the index of the next one to emit.
    grid: Vec<f64>,
    next_out: usize,
    /// Times inside the run at which the torque has a kink or jump.
    breakpoints: Vec<f64>,
    traj: Trajectory,
    /// The workspace, the state, the active set and the time at the start of the next segment.
    ws: Workspace,
    y: Vec<f64>,
    active: Vec<Active>,
    t: f64,
    stats: SolverStats,
    /// The first step of the next segment (0: the stepper's estimate), and whether that segment
    /// starts at a restart.
    h_next: f64,
    restart_pending: bool,
    /// Event times per pair (the chattering guard) and regime switches per pair (the live law).
    history: HashMap<Pair, VecDeque<f64>>,
    flips: HashMap<Pair, VecDeque<f64>>,
    graze: GrazeWatch,
    /// First step after a contact onset, s.
    onset_step: f64,
    /// Scratch: event values of every pair, a state, the rigid mode test's.
    gbuf: Vec<f64>,
    ybuf: Vec<f64>,
    fbuf: Vec<f64>,
}

impl<'a> Run<'a> {
    /// The run at t = 0: output grid, torque breakpoints, the start state and its active set.
    fn start(
        model: &'a Model,
        start: &Start,
        sim: &'a Sim,
        observer: &'a mut dyn FnMut(f64, [f64; 2]) -> bool,
    ) -> Result<Self> {
        let n = model.n;
        let n_pairs = n * model.obstacles.len();
        let t_end = sim.duration;
        let grid = output_grid(sim);
        let breakpoints: Vec<f64> = model
            .torque
            .breakpoints()
            .into_iter()
            .filter(|&b| b > 0.0 && b < t_end)
            .collect();
        let mut ws = model.workspace();
        let traj = Trajectory {
            n,
            t: Vec::with_capacity(grid.len()),
            theta: Vec::with_capacity(grid.len() * n),
            omega: Vec::with_capacity(grid.len() * n),
            tip: Vec::with_capacity(grid.len()),
            n_contacts: Vec::with_capacity(grid.len()),
            max_depth: Vec::with_capacity(grid.len()),
            energy: Vec::with_capacity(grid.len()),
            events: Vec::new(),
            stats: SolverStats::default(),
        };
        let mut g = vec![0.0; n_pairs];
        event_values(model, &start.angles, &mut ws, &mut g);
        let (y, active) = initial_state(model, start, &g, &ws)?;
        let graze = GrazeWatch::new(model, sim.solver.rtol, sim.solver.atol, &g);
        // First step after a contact onset: a tenth of the contact damper's relaxation time on
        // the lightest link.
        let onset_step = if model.law.damping > 0.0 {
            let m_min = model.masses.iter().copied().fold(f64::INFINITY, f64::min);
            0.1 * m_min / model.law.damping
        } else {
            f64::INFINITY
        };
        Ok(Run {
            model,
            sim,
            observer,
            grid,
            next_out: 0,
            breakpoints,
            traj,
            ws,
            y,
            active,
            t: 0.0,
            stats: SolverStats::default(),
            h_next: 0.0,
            restart_pending: false,
            history: HashMap::new(),
            flips: HashMap::new(),
            graze,
            onset_step,
            gbuf: vec![0.0; n_pairs],
            ybuf: Vec::new(),
            fbuf: Vec::new(),
        })
    }

    /// Emit the sample at t = 0; false when the observer stops the run there.
    fn sample_start(&mut self) -> bool {
        let go = sample(
            self.model,
            &mut *self.observer,
            &mut self.traj,
            self.grid[0],
            &self.y,
            &self.active,
            &mut self.ws,
        );
        self.next_out = 1;
        go
    }

    /// The end of the next segment: the first torque breakpoint after `t`, or the run's end.
    fn segment_bound(&self) -> f64 {
        self.breakpoints
            .iter()
            .copied()
            .find(|&b| b > self.t * (1.0 + 1e-14) + 1e-300)
            .unwrap_or(self.sim.duration)
    }

    /// Absolute tolerances of the state with the current active set: `atol` on angles and
    /// rates, `atol · 1e-3` on the slips.
    fn atol(&self) -> Vec<f64> {
        let n = self.model.n;
        let atol = self.sim.solver.atol;
        let mut out = vec![atol; 2 * n + self.active.len()];
        for a in out.iter_mut().skip(2 * n) {
            *a = atol * 1e-3; // slip ξ is in metres and tiny: k ξ is the tangential force
        }
        out
    }

    /// One segment with a stepper made by `make`: steps, switch tests, samples and the grazing
    /// watch until a located switch (restart), the segment's bound, or a stop. True when the run
    /// stops (cancelled or the observer said so).
    fn segment<S: Stepper>(&mut self, make: Make<S>, cancelled: &dyn Fn() -> bool) -> Result<bool> {
        let model = self.model;
        let solver = self.sim.solver;
        let max_step = if solver.max_step > 0.0 {
            solver.max_step
        } else {
            self.sim.duration
        };
        let bound = self.segment_bound();
        let atol = self.atol();
        let mut sys = System {
            model,
            active: self.active.clone(),
            ws: std::mem::take(&mut self.ws),
            stats: self.stats,
        };
        let y0 = std::mem::take(&mut self.y);
        let mut stepper = make(
            &mut sys,
            self.t,
            y0,
            solver.rtol,
            atol,
            max_step,
            self.h_next,
        );
        // The conservative-advancement bound of the next step, from the state it starts at; it
        // is updated after every step from the step end's event tests, which leave that state's
        // kinematics in the workspace.
        model.kinematics(&stepper.y()[..model.n], &mut sys.ws);
        let mut sweep = sweep_bound(model, stepper.y(), &self.active, &sys.ws);
        if self.restart_pending {
            // The first step the stepper takes, whether given or estimated.
            sys.stats.restart(stepper.next_step());
            self.restart_pending = false;
        }
        loop {
            if cancelled() {
                self.stats = sys.stats;
                return Ok(true);
            }
            self.advance(&mut stepper, &mut sys, &sweep, bound)?;
            let dense = stepper.dense().expect("a step was taken");
            let (t_old, t_new) = (dense.t_old(), stepper.t());
            let flip_at = self.switch_within(dense, t_new, stepper.y(), &sweep, &mut sys.ws);
            if flip_at.is_none() {
                // The test at the step end left the kinematics of `stepper.y()` in the workspace.
                sweep = sweep_bound(model, stepper.y(), &self.active, &sys.ws);
            }
            let seg_end = match flip_at {
                None => t_new,
                Some((a, b)) => locate(
                    model,
                    dense,
                    &self.active,
                    a,
                    b,
                    &mut sys.ws,
                    &mut self.gbuf,
                    &mut self.ybuf,
                    &mut self.fbuf,
                ),
            };
            if !self.active.is_empty() {
                let stuck = all_stuck(model, &self.active, stepper.y(), &mut sys.ws);
                sys.stats.contact_time(seg_end - t_old, stuck);
            }
            if flip_at.is_none() {
                // `gbuf` holds the step end's event values (the test at c = 1).
                let (active, gbuf) = (&self.active, &self.gbuf);
                self.graze.step(
                    model,
                    dense,
                    t_new,
                    active,
                    gbuf,
                    &mut sys.ws,
                    &mut self.ybuf,
                );
            }
            if !self.emit_samples(dense, t_new, seg_end, stepper.y(), &mut sys.ws) {
                self.stats = sys.stats;
                return Ok(true);
            }
            if flip_at.is_some() {
                let h_ctrl = stepper.next_step();
                self.restart_at(dense, stepper.y().len(), h_ctrl, seg_end, &mut sys)?;
                self.stats = sys.stats;
                self.ws = sys.ws;
                return Ok(false);
            }
            if stepper.t() >= bound {
                self.t = stepper.t();
                self.h_next = stepper.next_step();
                self.y = stepper.take_y();
                self.stats = sys.stats;
                self.ws = sys.ws;
                return Ok(false);
            }
        }
    }

    /// One accepted step of `stepper`, bounded by conservative advancement (`sweep`) and the
    /// segment's `bound`, with the step budget, step-size underflow and divergence guards.
    fn advance<S: Stepper>(
        &self,
        stepper: &mut S,
        sys: &mut System,
        sweep: &Sweep,
        bound: f64,
    ) -> Result<()> {
        let max_steps = self.sim.solver.max_steps;
        if sys.stats.steps + sys.stats.rejected_steps >= max_steps {
            return Err(TrunkError::StepBudget {
                max_steps,
                t: stepper.t(),
            });
        }
        // Conservative advancement: the onset tests must not be able to miss a contact.
        let step_bound = if stepper.t() + sweep.step < bound {
            if stepper.next_step() > sweep.step {
                sys.stats.sweep_limited += 1;
            }
            stepper.t() + sweep.step
        } else {
            bound
        };
        if let Err(StepFailure::TooSmall { h }) = stepper.step(sys, step_bound) {
            return Err(TrunkError::StepSizeUnderflow { t: stepper.t(), h });
        }
        check_state(self.model, stepper.y(), stepper.t())
    }

    /// Does any pair change state inside the step just taken (ending at `t_new` in `y_end`), checked at
    /// three points of the dense output, or any active contact change regime by its end? The
    /// sub-interval [a, b] holding the first switch. Regimes are tested at the step end only:
    /// mid-step, `c v_n` on the interpolant is amplified noise, and testing it there produced
    /// pairs of false switches and restarts. Leaves the step end's event values in `gbuf` and
    /// its kinematics in `ws` when there is none.
    fn switch_within(
        &mut self,
        dense: &impl DenseOutput,
        t_new: f64,
        y_end: &[f64],
        sweep: &Sweep,
        ws: &mut Workspace,
    ) -> Option<(f64, f64)> {
        let model = self.model;
        if model.obstacles.is_empty() {
            return None; // no pairs, so no contacts to begin, end or switch
        }
        let t_old = dense.t_old();
        let mut a = t_old;
        self.ybuf.resize(y_end.len(), 0.0);
        // Far from every obstacle no contact can begin inside the step, and with no penalty
        // contact active none can end geometrically either: only the step end is tested.
        // Measured on 184 random Fig. 4 motions (rigid, rtol 1e-4): 4 % fewer instructions.
        let thirds =
            3.0 * (t_new - t_old) >= sweep.reach || (!self.active.is_empty() && !model.law.rigid());
        for c in [1.0 / 3.0, 2.0 / 3.0, 1.0] {
            if c < 1.0 && !thirds {
                continue;
            }
            let b = t_old + c * (t_new - t_old);
            let check = if c < 1.0 {
                dense.eval(b, &mut self.ybuf);
                Check::Geometry
            } else {
                self.ybuf.copy_from_slice(y_end);
                Check::All
            };
            let (g, f) = (&mut self.gbuf, &mut self.fbuf);
            if any_switch(model, b, &self.ybuf, &self.active, ws, g, f, check) {
                // A rigid mode change (release, stick ↔ slip) is tested at the step end only,
                // so it may lie anywhere in the step: it is located from the step's start, not
                // from the last third (where the thirds found no onset). The penalty law's
                // regimes keep the last third: mid-step their tests are noise (above).
                let from = if c == 1.0 && model.law.rigid() {
                    t_old
                } else {
                    a
                };
                return Some((from, b));
            }
            a = b;
        }
        None
    }

    /// Emit the samples in (t_old, `seg_end`] of the step just taken (ending at `t_new` in
    /// `y_end`); false
    /// when the observer stops the run.
    fn emit_samples(
        &mut self,
        dense: &impl DenseOutput,
        t_new: f64,
        seg_end: f64,
        y_end: &[f64],
        ws: &mut Workspace,
    ) -> bool {
        let grid = &self.grid;
        if self.next_out >= grid.len() || grid[self.next_out] > seg_end {
            return true;
        }
        self.ybuf.resize(y_end.len(), 0.0);
        while self.next_out < self.grid.len() && self.grid[self.next_out] <= seg_end {
            let ts = self.grid[self.next_out];
            if ts >= t_new {
                self.ybuf.copy_from_slice(y_end);
            } else {
                dense.eval(ts, &mut self.ybuf);
            }
            self.next_out += 1;
            let observer = &mut *self.observer;
            if !sample(
                self.model,
                observer,
                &mut self.traj,
                ts,
                &self.ybuf,
                &self.active,
                ws,
            ) {
                return false;
            }
        }
        true
    }

    /// Restart at the located switch `seg_end` of the step whose dense output is `dense` (state
    /// length `dim`, the controller's next step `h_ctrl`): the new active set and regimes, the
    /// events and their guards, and the first step of the next segment.
    fn restart_at(
        &mut self,
        dense: &impl DenseOutput,
        dim: usize,
        h_ctrl: f64,
        seg_end: f64,
        sys: &mut System,
    ) -> Result<()> {
        let model = self.model;
        let mut ystar = vec![0.0; dim];
        dense.eval(seg_end, &mut ystar);
        event_values(model, &ystar[..model.n], &mut sys.ws, &mut self.gbuf);
        self.graze.restart(&self.gbuf);
        if model.law.rigid() {
            self.restart_rigid(&ystar, h_ctrl, seg_end, sys)?;
        } else {
            self.restart_penalty(&ystar, h_ctrl, dense.t_old(), seg_end, sys)?;
        }
        self.t = seg_end;
        self.restart_pending = true;
        Ok(())
    }

    /// The rigid model's restart at `seg_end` from the state `ystar` there (rigid_events.rs:
    /// impacts, releases, stick ↔ slip).
    fn restart_rigid(
        &mut self,
        ystar: &[f64],
        h_ctrl: f64,
        seg_end: f64,
        sys: &mut System,
    ) -> Result<()> {
        let model = self.model;
        let n = model.n;
        let mut state = ystar[..2 * n].to_vec();
        let r = rigid_events::restart(
            model,
            seg_end,
            &mut state,
            &self.active,
            &self.gbuf,
            &mut sys.ws,
        )?;
        model.kinematics(&state[..n], &mut sys.ws);
        sys.stats.regime_switches += r.switches;
        for (pairs, kind) in [
            (&r.onsets, EventKind::Onset),
            (&r.releases, EventKind::Release),
        ] {
            for &pair in pairs {
                self.record_event(sys, pair, seg_end, kind)?;
            }
        }
        self.y = state;
        self.y.extend(std::iter::repeat_n(0.0, r.active.len()));
        self.active = r.active;
        // An impact makes the rates jump and excites the chain's fast modes: the controller's
        // step then fails 3-4 times in a row (measured on Fig. 4 motions). The starting-step
        // heuristic sees the jump in f instead.
        self.h_next = if r.onsets.is_empty() && r.switches == 0 {
            h_ctrl
        } else {
            0.0
        };
        Ok(())
    }

    /// Record a contact onset or release of `pair` at time `t` (the graze watch, the counter,
    /// the trajectory's event, and the chattering guard, which turns too many events of one pair
    /// into an error).
    fn record_event(
        &mut self,
        sys: &mut System,
        pair: Pair,
        t: f64,
        kind: EventKind,
    ) -> Result<()> {
        let model = self.model;
        self.graze.event(model, pair, t, kind == EventKind::Onset);
        if kind == EventKind::Onset {
            sys.stats.onsets += 1;
        } else {
            sys.stats.releases += 1;
        }
        self.traj.events.push(ContactEvent {
            t,
            link: pair.link,
            s: model.pair_geometry(pair, &sys.ws).s,
            obstacle: pair.obstacle,
            kind,
        });
        let events = count_recent(&mut self.history, pair, t, CHATTER_WINDOW);
        if events > CHATTER_EVENTS {
            return Err(TrunkError::Chattering {
                t,
                link: pair.link,
                obstacle: pair.obstacle,
                events,
                window: CHATTER_WINDOW,
            });
        }
        Ok(())
    }

    /// The penalty model's restart at `seg_end` from the state `ystar` there: every pair's
    /// contact status from its event value, regimes of the contacts kept or begun, slips carried
    /// over, the live law for contacts whose regime flips too often (`t_old`: the step's start).
    fn restart_penalty(
        &mut self,
        ystar: &[f64],
        h_ctrl: f64,
        t_old: f64,
        seg_end: f64,
        sys: &mut System,
    ) -> Result<()> {
        let model = self.model;
        let n = model.n;
        let k_obs = model.obstacles.len();
        let mut new_active = Vec::new();
        let mut new_xi = Vec::new();
        let mut any_onset = false;
        for p in 0..n * k_obs {
            let pair = Pair {
                link: p / k_obs,
                obstacle: p % k_obs,
            };
            let was = self.active.iter().position(|q| q.pair == pair);
            let now = self.gbuf[p] > 0.0;
            if now {
                let xi = was.map_or(0.0, |w| ystar[2 * n + w]);
                let (geo, _, _, v) = model.switching(pair, ystar, xi, &sys.ws);
                let regime = model.regime_at(pair, &geo, v, xi, &sys.ws);
                let active = &self.active;
                let mut live = was.is_some_and(|w| active[w].live);
                if was.is_some_and(|w| !active[w].live && active[w].regime != regime) {
                    sys.stats.regime_switches += 1;
                    if count_recent(&mut self.flips, pair, seg_end, FLIP_WINDOW) > FLIP_EVENTS {
                        live = true;
                        sys.stats.live_contacts += 1;
                    }
                }
                new_active.push(Active { pair, regime, live });
                new_xi.push(xi);
            }
            if now != was.is_some() {
                any_onset |= now;
                let kind = if now {
                    EventKind::Onset
                } else {
                    EventKind::Release
                };
                self.record_event(sys, pair, seg_end, kind)?;
            }
        }
        self.y = ystar[..2 * n].to_vec();
        self.y.extend(new_xi);
        self.active = new_active;
        // Restart with the controller's step: the force is continuous across releases and
        // regime switches. At an onset the normal damper's force jumps to c |v_n|. The depth the
        // contact keeps after that transient, about m |v_n| / c (1e-8 m), decides whether it
        // later releases, and it lies below any absolute tolerance on the angles: the first step
        // resolves the damper's relaxation time m / c instead (measured: without this cap
        // ESDIRK4 released the Fig. 1 contact spuriously, moving the tip by 0.2-1.4 mm).
        self.h_next = if any_onset {
            h_ctrl.min(seg_end - t_old).min(self.onset_step).max(1e-12)
        } else {
            h_ctrl
        };
        Ok(())
    }
}

/// The output sample times: every `output_dt` from 0, clamped to the duration, which is always
/// the last.
fn output_grid(sim: &Sim) -> Vec<f64> {
    let t_end = sim.duration;
    let n_grid = (t_end / sim.output_dt * (1.0 + 1e-12)).floor() as usize;
    // k·dt may round past the end (0.35 / 0.001 · 0.001 > 0.35): clamp, or the last sample is lost.
    let mut grid: Vec<f64> = (0..=n_grid)
        .map(|k| (k as f64 * sim.output_dt).min(t_end))
        .collect();
    if *grid.last().expect("grid has t = 0") < t_end * (1.0 - 1e-12) {
        grid.push(t_end);
    }
    grid
}

/// The start state (angles, rates and a zero slip per contact) and its active set: pairs already
/// touching (event values `g`, kinematics of the start in `ws`; a validated scenario has none).
fn initial_state(
    model: &Model,
    start: &Start,
    g: &[f64],
    ws: &Workspace,
) -> Result<(Vec<f64>, Vec<Active>)> {
    let k_obs = model.obstacles.len();
    let mut y: Vec<f64> = start.angles.iter().chain(&start.rates).copied().collect();
    let mut active: Vec<Active> = Vec::new();
    for p in (0..g.len()).filter(|&p| g[p] > 0.0) {
        let pair = Pair {
            link: p / k_obs,
            obstacle: p % k_obs,
        };
        if model.law.rigid() {
            // The penalty law pushes a penetrating start out; a rigid constraint cannot start
            // violated (the scenario loader refuses such starts for both models).
            return Err(TrunkError::invalid(
                "start.angles",
                format!("link {} inside obstacle[{}]", pair.link, pair.obstacle),
                "the rigid contact model needs a start pose outside every obstacle",
            ));
        }
        let (geo, _, _, v) = model.switching(pair, &y, 0.0, ws);
        let regime = model.regime_at(pair, &geo, v, 0.0, ws);
        active.push(Active {
            pair,
            regime,
            live: false,
        });
    }
    y.extend(std::iter::repeat_n(0.0, active.len()));
    Ok((y, active))
}

/// Record the sample at `ts` of `state` and tell `observer`; false when it stops the run.
fn sample(
    model: &Model,
    observer: &mut dyn FnMut(f64, [f64; 2]) -> bool,
    traj: &mut Trajectory,
    ts: f64,
    state: &[f64],
    active: &[Active],
    ws: &mut Workspace,
) -> bool {
    record_sample(model, traj, ts, state, active, ws);
    observer(ts, *traj.tip.last().expect("just pushed"))
}

/// Record an event of `pair` at time `t` and return how many it had within the last `window` s
/// (the chattering guard and the regime-flip test share it).
fn count_recent(log: &mut HashMap<Pair, VecDeque<f64>>, pair: Pair, t: f64, window: f64) -> usize {
    let h = log.entry(pair).or_default();
    h.push_back(t);
    while h.front().is_some_and(|&t0| t0 < t - window) {
        h.pop_front();
    }
    h.len()
}

/// What `any_switch` tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Check {
    /// Contact onsets and releases only.
    Geometry,
    /// Onsets, releases and regime switches.
    All,
}

/// Does any pair's contact status, or any active contact's regime, disagree with the state `y`?
#[allow(clippy::too_many_arguments)]
fn any_switch(
    model: &Model,
    t: f64,
    y: &[f64],
    active: &[Active],
    ws: &mut Workspace,
    g: &mut [f64],
    fbuf: &mut Vec<f64>,
    check: Check,
) -> bool {
    let n = model.n;
    let k_obs = model.obstacles.len();
    event_values(model, &y[..n], ws, g);
    if model.law.rigid() {
        // Rigid contacts end by their force, not their geometry (the gap is held at zero).
        let onset = g.iter().enumerate().any(|(p, &v)| {
            let pair = Pair {
                link: p / k_obs,
                obstacle: p % k_obs,
            };
            v > crate::dynamics::rigid::ONSET_DEPTH
                && !active.iter().any(|a| a.pair == pair)
                && rigid_events::is_onset(model, pair, v, &y[n..2 * n], ws)
        });
        if onset || check == Check::Geometry {
            return onset;
        }
        return rigid_events::mode_changed(model, t, y, active, ws, fbuf);
    }
    let geometric = g.iter().enumerate().any(|(p, &v)| {
        let pair = Pair {
            link: p / k_obs,
            obstacle: p % k_obs,
        };
        (v > 0.0) != active.iter().any(|a| a.pair == pair)
    });
    if geometric || check == Check::Geometry {
        return geometric;
    }
    // `event_values` left the kinematics of θ in `ws`.
    active.iter().enumerate().any(|(c, a)| {
        if a.live {
            return false;
        }
        let (_, gn, gt, _) = model.switching(a.pair, y, y[2 * n + c], ws);
        regime_changed(model, a.regime, gn, gt)
    })
}

/// Does every active contact stick at the step that ends in state `y`? A frozen regime is the
/// step's own; a live contact's is read at `y` (this overwrites the kinematics in `ws`).
fn all_stuck(model: &Model, active: &[Active], y: &[f64], ws: &mut Workspace) -> bool {
    let n = model.n;
    if active.iter().any(|a| a.live) {
        model.kinematics(&y[..n], ws);
    }
    active.iter().enumerate().all(|(c, a)| {
        if !a.live {
            return a.regime.stick;
        }
        let (geo, _, _, v) = model.switching(a.pair, y, y[2 * n + c], ws);
        model.regime_at(a.pair, &geo, v, y[2 * n + c], ws).stick
    })
}

fn regime_changed(model: &Model, r: Regime, gn: f64, gt: f64) -> bool {
    let stick_now = model.law.friction > 0.0 && gt >= 0.0;
    (gn > 0.0) != r.normal
        || (model.law.friction > 0.0 && !model.law.friction.is_infinite() && stick_now != r.stick)
}

/// Earliest time in (a, b] at which some pair or regime switches; returns the right end of the
/// final bracket, so that the state there already is on the new side.
#[allow(clippy::too_many_arguments)]
fn locate(
    model: &Model,
    dense: &impl DenseOutput,
    active: &[Active],
    a0: f64,
    b0: f64,
    ws: &mut Workspace,
    g: &mut [f64],
    y: &mut [f64],
    fbuf: &mut Vec<f64>,
) -> f64 {
    let (mut a, mut b) = (a0, b0);
    // Bisection on "something has switched by time t": robust for several simultaneous events.
    for _ in 0..200 {
        if b - a <= 1e-14 * b.abs().max(1e-3) {
            break;
        }
        let m = 0.5 * (a + b);
        dense.eval(m, y);
        if any_switch(model, m, y, active, ws, g, fbuf, Check::All) {
            b = m;
        } else {
            a = m;
        }
    }
    b
}

fn check_state(model: &Model, y: &[f64], t: f64) -> Result<()> {
    let n = model.n;
    // The common case in one pass without early exits; the loops below name the culprit.
    let fine = y.iter().fold(true, |ok, v| ok & v.is_finite())
        && y[n..2 * n]
            .iter()
            .fold(true, |ok, w| ok & (w.abs() <= MAX_RATE));
    if fine {
        return Ok(());
    }
    for (i, v) in y.iter().enumerate() {
        if !v.is_finite() {
            return Err(TrunkError::Diverged {
                t,
                what: format!("state component {i} is {v}"),
            });
        }
    }
    if let Some((i, w)) = y[n..2 * n]
        .iter()
        .enumerate()
        .find(|(_, w)| w.abs() > MAX_RATE)
    {
        return Err(TrunkError::Diverged {
            t,
            what: format!("link {i} spins at {w:.3e} rad/s"),
        });
    }
    Ok(())
}

fn record_sample(
    model: &Model,
    traj: &mut Trajectory,
    t: f64,
    y: &[f64],
    active: &[Active],
    ws: &mut Workspace,
) {
    let n = model.n;
    let theta = &y[..n];
    let omega = &y[n..2 * n];
    // `kinetic_energy` leaves the kinematics of θ in `ws`.
    let mut e = model.kinetic_energy(theta, omega, ws) + model.joint_spring_energy(theta);
    let k = model.law.stiffness;
    let mut max_depth: f64 = 0.0;
    for (c, a) in active.iter().enumerate() {
        let d = model.pair_geometry(a.pair, ws).depth;
        max_depth = max_depth.max(d);
        if !model.law.rigid() {
            let xi = y[2 * n + c];
            e += 0.5 * k * (d.max(0.0).powi(2) + xi * xi);
        }
    }
    traj.t.push(t);
    traj.theta.extend_from_slice(theta);
    traj.omega.extend_from_slice(omega);
    traj.tip.push(ws.joints[n]);
    traj.n_contacts.push(active.len());
    traj.max_depth.push(max_depth);
    traj.energy.push(e);
}
