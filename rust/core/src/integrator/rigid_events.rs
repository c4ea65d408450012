//! Events of the rigid contact model (docs/model.md "Rigid contact"): the switching tests the
//! simulation loop evaluates on the dense output, and the restart at a located event — plastic
//! impact of new contacts, then the choice of every contact's mode.

use crate::dynamics::contact::{mu_for, Active, Pair};
use crate::dynamics::model::{Model, Workspace};
use crate::dynamics::rigid::{
    self, solve_modes, Mode, Problem, FORCE_SLACK, MAX_SELECT, ONSET_DEPTH, STICK_SPEED,
};
use crate::error::{Result, TrunkError};

/// Tolerance of the sign tests on contact-point velocities (m/s) and accelerations (m/s²) in a
/// mode selection: roundoff of the Delassus solve.
const VALUE_SLACK: f64 = 1e-9;

/// Does inactive pair `pair` come into contact at this state: deeper than [`ONSET_DEPTH`] by its
/// event function and moving inward faster than [`STICK_SPEED`], or deeper than
/// [`CREEP_DEPTH`] and not moving out? (`event` is the pair's event function value.) A pair that has just taken
/// an impact and separated sits at the onset depth with a roundoff-sized normal speed; the
/// speed bound keeps it from being detected again at once, the depth bound from creeping in.
pub fn is_onset(model: &Model, pair: Pair, event: f64, omega: &[f64], ws: &Workspace) -> bool {
    if event <= ONSET_DEPTH {
        return false;
    }
    let vn = model.contact_point(pair, omega, ws).vn;
    // A pair moving apart is never an onset, however deep (a contact just released can carry
    // the drift of its constraint, about the integration tolerance).
    vn < -STICK_SPEED || (event > CREEP_DEPTH && vn < STICK_SPEED)
}

/// Depth at which an inactive pair counts as in contact whatever its normal speed, m.
pub const CREEP_DEPTH: f64 = 1e3 * ONSET_DEPTH;

/// Does any active contact leave its mode at state `y`, time `t`? Evaluates the right-hand side
/// (the contact forces of the frozen modes).
pub fn mode_changed(
    model: &Model,
    t: f64,
    y: &[f64],
    active: &[Active],
    ws: &mut Workspace,
    f: &mut Vec<f64>,
) -> bool {
    if active.is_empty() {
        return false;
    }
    f.resize(y.len(), 0.0);
    model.rhs(t, y, active, f, ws);
    if f.iter().any(|v| !v.is_finite()) {
        return true;
    }
    let (mu, cap) = (model.law.friction, model.law.slip_cap);
    let m = active.len();
    active.iter().enumerate().any(|(c, a)| {
        let [fn_, ft] = ws.rigid_forces[c];
        let vt = ws.rigid.points[c].vt;
        let caps = rigid::slip_friction(&ws.rigid.w, 2 * m, c, mu, cap);
        fn_ < -FORCE_SLACK
            || match Mode::of(a.regime) {
                // The friction force −μ σ F_n t of a slip σ = −sgn F_t.
                Mode::Stick => mu.is_finite() && ft.abs() > mu_for(caps, -ft) * fn_ + FORCE_SLACK,
                Mode::Slip(d) => {
                    mu > 0.0
                        && (f64::from(d) * vt < -0.5 * STICK_SPEED
                            || jams(
                                &ws.rigid.w,
                                c,
                                m,
                                d,
                                mu_for(caps, f64::from(d)),
                                0.5 * jam_fraction(cap),
                            ))
                }
                Mode::Off => false,
            }
    })
}

/// What a restart decided.
#[derive(Debug, Default)]
pub struct Restart {
    /// The new active set, in pair order.
    pub active: Vec<Active>,
    pub onsets: Vec<Pair>,
    pub releases: Vec<Pair>,
    /// Active contacts that stayed on with another mode.
    pub switches: usize,
}

/// Restart at a located event: `y` holds (θ, ω) at time `t` and gets the post-impact rates;
/// `events` are the event-function values of all pairs at θ (pair index `link·K + obstacle`).
/// The phases: the pairs in contact, the removal of their gaps' drift, the plastic impact of the
/// new ones, and the choice of every contact's mode.
pub fn restart(
    model: &Model,
    t: f64,
    y: &mut [f64],
    active: &[Active],
    events: &[f64],
    ws: &mut Workspace,
) -> Result<Restart> {
    let n = model.n;
    model.kinematics(&y[..n], ws);
    let (pairs, fresh) = pairs_in_contact(model, t, &y[n..2 * n], active, events, ws)?;
    let previous: Vec<Option<Mode>> = pairs
        .iter()
        .map(|p| {
            active
                .iter()
                .find(|a| a.pair == *p)
                .map(|a| Mode::of(a.regime))
        })
        .collect();
    let mut prob = Problem::default();
    let mut free = vec![0.0; n];
    if !pairs.is_empty() {
        remove_gap_drift(model, t, y, &pairs, &mut prob, ws, &mut free);
    }
    // Pairs that took an impulse (an impact is an event even when the contact ends at once).
    let struck = if fresh.is_empty() {
        vec![false; pairs.len()]
    } else {
        plastic_impact(model, t, y, &pairs, &mut prob, ws, &mut free)
    };
    let (modes, jammed) = choose_modes(model, t, y, &pairs, &previous, &mut prob, ws, &mut free)?;
    Ok(new_active_set(&pairs, &previous, &modes, &struck, jammed))
}

/// The pairs in contact at a restart, in pair order: the active ones and the onsets among the
/// inactive ones (returned also on their own). Needs the kinematics of θ in `ws`.
fn pairs_in_contact(
    model: &Model,
    t: f64,
    omega: &[f64],
    active: &[Active],
    events: &[f64],
    ws: &Workspace,
) -> Result<(Vec<Pair>, Vec<Pair>)> {
    let k_obs = model.obstacles.len().max(1);
    let mut pairs: Vec<Pair> = active.iter().map(|a| a.pair).collect();
    let mut fresh = Vec::new();
    for (p, &e) in events.iter().enumerate() {
        let pair = Pair {
            link: p / k_obs,
            obstacle: p % k_obs,
        };
        if !pairs.contains(&pair) && is_onset(model, pair, e, omega, ws) {
            fresh.push(pair);
        }
    }
    pairs.extend(&fresh);
    pairs.sort();
    if pairs.len() > MAX_SELECT {
        return Err(TrunkError::Diverged {
            t,
            what: format!(
                "{} simultaneous rigid contacts (at most {MAX_SELECT} are supported)",
                pairs.len()
            ),
        });
    }
    Ok((pairs, fresh))
}

/// The contacts that were on carry the drift of their stabilised constraint, of the order of
/// the integration tolerance, and a new contact is found a little inside the obstacle: remove
/// both by one Gauss–Newton step along M⁻¹ Jᵀ on the angles. A new contact that the restart
/// releases at once must leave from the surface: left inside, integration noise in its normal
/// speed found it again as an onset, and it chattered (Radau at rtol 1e-2 on a chain wrapping
/// round an obstacle, 100 onset/release pairs in 40 ns).
fn remove_gap_drift(
    model: &Model,
    t: f64,
    y: &mut [f64],
    pairs: &[Pair],
    prob: &mut Problem,
    ws: &mut Workspace,
    free: &mut [f64],
) {
    let n = model.n;
    prob.build(model, t, y, pairs, ws, free);
    let gaps: Vec<[f64; 2]> = prob.points.iter().map(|p| [p.gap, 0.0]).collect();
    let normal_rows = vec![Mode::Slip(1); pairs.len()];
    // Normal rows only (solved frictionless): dp[c][1] = 0.
    project_out(prob, n, &gaps, &normal_rows, &mut y[..n]);
}

/// The frictionless projection that takes the contact values `v` to zero in the modes `rows`:
/// its correction, the responses to the solved impulses, is added to `x` (angles or rates).
fn project_out(prob: &Problem, n: usize, v: &[[f64; 2]], rows: &[Mode], x: &mut [f64]) {
    let zero = vec![[0.0, 0.0]; v.len()];
    let (mut dp, mut after) = (Vec::new(), Vec::new());
    if solve_modes(&prob.w, v, &zero, rows, 0.0, 0.0, &mut dp, &mut after) {
        prob.add_responses(n, &dp, x);
    }
}

/// Plastic impact of the new contacts, the limit of the penalty law's (dynamics::impact), on
/// the rates in `y`; returns which pairs took an impulse.
fn plastic_impact(
    model: &Model,
    t: f64,
    y: &mut [f64],
    pairs: &[Pair],
    prob: &mut Problem,
    ws: &mut Workspace,
    free: &mut [f64],
) -> Vec<bool> {
    let n = model.n;
    prob.build(model, t, y, pairs, ws, free);
    let v: Vec<[f64; 2]> = prob.points.iter().map(|p| [p.vn, p.vt]).collect();
    let (impulse, _, _) = crate::dynamics::impact::impulse(&prob.w, &v, model.law.friction);
    prob.add_responses(n, &impulse, &mut y[n..2 * n]);
    impulse.iter().map(|p| p[0] > 0.0).collect()
}

/// Velocities at rest up to drift or roundoff (normal speed, and slip speed, below
/// STICK_SPEED) are set to exactly zero by a frictionless projection: the mode chosen next then
/// follows the forces, not the sign of that residue, and is not left again at once.
fn zero_rest_velocities(
    model: &Model,
    t: f64,
    y: &mut [f64],
    pairs: &[Pair],
    prob: &mut Problem,
    ws: &mut Workspace,
    free: &mut [f64],
) {
    let n = model.n;
    prob.build(model, t, y, pairs, ws, free);
    let rows: Vec<Mode> = prob
        .points
        .iter()
        .map(|p| {
            if p.vn.abs() > STICK_SPEED {
                Mode::Off
            } else if p.vt.abs() <= STICK_SPEED {
                Mode::Stick
            } else {
                Mode::Slip(1)
            }
        })
        .collect();
    if rows.iter().any(|r| *r != Mode::Off) {
        let v: Vec<[f64; 2]> = prob.points.iter().map(|p| [p.vn, p.vt]).collect();
        project_out(prob, n, &v, &rows, &mut y[n..2 * n]);
    }
}

/// The modes at the acceleration level on the (post-impact) state in `y`, or `None` when no
/// combination is consistent; `previous` modes are tried first where still allowed.
#[allow(clippy::too_many_arguments)]
fn modes_at_rest_state(
    model: &Model,
    t: f64,
    y: &[f64],
    pairs: &[Pair],
    previous: &[Option<Mode>],
    prob: &mut Problem,
    ws: &mut Workspace,
    free: &mut [f64],
) -> Option<Vec<Mode>> {
    let mu = model.law.friction;
    prob.build(model, t, y, pairs, ws, free);
    let mut a = Vec::new();
    prob.project(model, &ws.sin, &ws.cos, free, &mut a);
    for (c, p) in prob.points.iter().enumerate() {
        a[c][0] += p.bias[0];
        a[c][1] += p.bias[1];
    }
    let target: Vec<[f64; 2]> = prob.points.iter().map(rigid::target).collect();
    let allowed: Vec<Vec<Mode>> = prob
        .points
        .iter()
        .map(|p| motion_modes(p.vn, p.vt, mu))
        .collect();
    let points = &prob.points;
    let target_n: Vec<f64> = target.iter().map(|t| t[0]).collect();
    let prefer: Vec<Mode> = previous
        .iter()
        .zip(&allowed)
        .map(|(prev, al)| match prev {
            Some(m) if al.contains(m) => *m,
            _ => al[0],
        })
        .collect();
    select(
        &prob.w,
        &a,
        &target,
        &allowed,
        &prefer,
        (mu, model.law.slip_cap),
        |c, mode, _, value| {
            let p = &points[c];
            match mode {
                // Leaving at rest needs the free motion to open the gap at least as fast as
                // the (stabilised) constraint would: at F_n = 0 both modes agree.
                Mode::Off => p.vn > STICK_SPEED || value[0] >= target_n[c] - slack(target_n[c]),
                // A slip chosen from rest must accelerate the way it slips, relative to the
                // (stabilised) sticking motion: at the cap both modes agree.
                Mode::Slip(_) if mu > 0.0 && p.vt.abs() <= STICK_SPEED => {
                    slips_on(mode, [value[0], value[1] - target[c][1]])
                }
                _ => true,
            }
        },
    )
    .map(|(modes, _, _)| modes)
}

/// No mode is consistent: a slip whose friction drives the point into the obstacle or nearly so
/// (W_nn − μ σ W_nt ≤ JAM · W_nn, Painlevé's case). The penalty law's normal force then grows
/// until the slip stops ("impact without collision"); its rigid limit is the impulse with
/// P_t = −μ σ P_n that brings the slip speed of those contacts to zero, added to the rates in
/// `y`. Uses the problem `prob` of the last mode selection.
fn jam_impulse(model: &Model, t: f64, y: &mut [f64], prob: &Problem) -> Result<()> {
    let n = model.n;
    let mu = model.law.friction;
    let m = prob.points.len();
    let dim = 2 * m;
    let set: Vec<(usize, f64)> = prob
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.vn.abs() <= STICK_SPEED && p.vt.abs() > 0.0)
        .map(|(c, p)| (c, p.vt.signum()))
        .collect();
    let k = set.len();
    let mut mat = vec![0.0; k * k];
    let mut rhs = vec![0.0; k];
    for (r, &(c, _)) in set.iter().enumerate() {
        rhs[r] = -prob.points[c].vt;
        for (col, &(d, sd)) in set.iter().enumerate() {
            let row = (2 * c + 1) * dim;
            mat[r * k + col] = prob.w[row + 2 * d] - mu * sd * prob.w[row + 2 * d + 1];
        }
    }
    if k == 0 || !rigid::solve_small(&mut mat, &mut rhs, k) || rhs.iter().any(|p| *p < 0.0) {
        return Err(no_mode(t, "contact forces"));
    }
    let mut impulse = vec![[0.0, 0.0]; m];
    for (r, &(c, sd)) in set.iter().enumerate() {
        impulse[c] = [rhs[r], -mu * sd * rhs[r]];
    }
    prob.add_responses(n, &impulse, &mut y[n..2 * n]);
    Ok(())
}

/// Every contact's mode after the impact: rest velocities zeroed, then the first consistent
/// selection; if there is none, one jam impulse and a second try. Returns the modes and
/// whether a jam impulse was applied.
#[allow(clippy::too_many_arguments)]
fn choose_modes(
    model: &Model,
    t: f64,
    y: &mut [f64],
    pairs: &[Pair],
    previous: &[Option<Mode>],
    prob: &mut Problem,
    ws: &mut Workspace,
    free: &mut [f64],
) -> Result<(Vec<Mode>, bool)> {
    let mut jammed = false;
    loop {
        zero_rest_velocities(model, t, y, pairs, prob, ws, free);
        match modes_at_rest_state(model, t, y, pairs, previous, prob, ws, free) {
            Some(modes) => return Ok((modes, jammed)),
            // With uncapped friction nothing can slip: a stuck contact that would have to pull,
            // and whose release would drive the point in, has no rigid motion at all.
            None if !model.law.friction.is_finite() => return Err(no_mode_uncapped(t)),
            None if !jammed => {
                jammed = true;
                jam_impulse(model, t, y, prob)?;
            }
            None => return Err(no_mode(t, "contact forces")),
        }
    }
}

/// The restart's outcome from the pairs' previous and chosen modes: onsets, releases, switches
/// (a jam impulse counts as one) and the new active set.
fn new_active_set(
    pairs: &[Pair],
    previous: &[Option<Mode>],
    modes: &[Mode],
    struck: &[bool],
    jammed: bool,
) -> Restart {
    let mut out = Restart {
        switches: usize::from(jammed),
        ..Restart::default()
    };
    for (c, &pair) in pairs.iter().enumerate() {
        match (previous[c], modes[c].regime()) {
            (None, Some(regime)) => {
                out.onsets.push(pair);
                out.active.push(Active {
                    pair,
                    regime,
                    live: false,
                });
            }
            (Some(_), None) => out.releases.push(pair),
            (Some(old), Some(regime)) => {
                if old != modes[c] {
                    out.switches += 1;
                }
                out.active.push(Active {
                    pair,
                    regime,
                    live: false,
                });
            }
            (None, None) => {
                if struck[c] {
                    out.onsets.push(pair);
                    out.releases.push(pair);
                }
            }
        }
    }
    out
}

/// Roundoff allowance of a sign test on a value of size `v`.
#[inline]
fn slack(v: f64) -> f64 {
    VALUE_SLACK * (1.0 + v.abs())
}

/// A slip whose effective normal mobility `W_nn − μ σ W_nt` falls below this fraction of
/// `W_nn` is treated as jammed (Painlevé's case, see `restart`): its normal force grows without
/// bound as the mobility goes to zero, which no step size can follow.
const JAM: f64 = 0.05;

/// The jam fraction with the slip cap `slip_cap` (`contact::capped_friction`, 0 = off): a capped
/// slip keeps `W_nn − μ_σ σ W_nt ≥ (1 − f) W_nn`, and is not jammed above half of that (at f =
/// 0.99 the [`JAM`] fraction alone stopped the Fig. 1 scene at 0.397 s with no consistent mode).
#[inline]
fn jam_fraction(slip_cap: f64) -> f64 {
    if slip_cap > 0.0 {
        JAM.min(0.5 * (1.0 - slip_cap))
    } else {
        JAM
    }
}

/// Is slip `d` of contact `c` (of `m`) jammed, by the fraction `frac` of `W_nn`?
fn jams(w: &[f64], c: usize, m: usize, d: i8, mu: f64, frac: f64) -> bool {
    if !(mu > 0.0 && mu.is_finite()) {
        return false;
    }
    let dim = 2 * m;
    let wnn = w[2 * c * dim + 2 * c];
    let wnt = w[2 * c * dim + 2 * c + 1];
    wnn - mu * f64::from(d) * wnt <= frac * wnn
}

/// A slip must move (after an impact) or accelerate (from rest) the way it slips.
fn slips_on(mode: Mode, value: [f64; 2]) -> bool {
    match mode {
        Mode::Slip(d) => f64::from(d) * value[1] >= -slack(value[1]),
        _ => true,
    }
}

fn no_mode_uncapped(t: f64) -> TrunkError {
    TrunkError::Diverged {
        t,
        what: "with contact.friction = inf a stuck rigid contact would have to pull, and its \
               release would drive the point into the obstacle: no rigid motion exists; use a \
               finite friction"
            .to_string(),
    }
}

fn no_mode(t: f64, what: &str) -> TrunkError {
    TrunkError::Diverged {
        t,
        what: format!(
            "no consistent rigid-contact mode for the {what} (a Painlevé-type inconsistency); \
             the penalty model (contact.model = \"penalty\") has a solution"
        ),
    }
}

/// Modes a contact may take at the acceleration level with normal and slip velocities `vn`,
/// `vt` (a contact whose point moves away is off).
fn motion_modes(vn: f64, vt: f64, mu: f64) -> Vec<Mode> {
    let mut m = Vec::with_capacity(4);
    if vn > STICK_SPEED {
        m.push(Mode::Off);
        return m;
    }
    if vt.abs() > STICK_SPEED && mu.is_finite() {
        m.push(Mode::Slip(if vt < 0.0 { -1 } else { 1 }));
    } else {
        if mu > 0.0 {
            m.push(Mode::Stick);
        }
        if mu == 0.0 {
            m.push(Mode::Slip(1));
        } else if mu.is_finite() {
            m.push(Mode::Slip(1));
            m.push(Mode::Slip(-1));
        }
    }
    m.push(Mode::Off);
    m
}

type Selection = (Vec<Mode>, Vec<[f64; 2]>, Vec<[f64; 2]>);

/// The first consistent assignment of modes: `prefer` first, then every combination of the
/// `allowed` modes with fewer contacts off first. Consistent: `F_n ≥ 0` on, `|F_t| ≤ μ F_n`
/// sticking, and `extra(contact, mode, force, value)` per contact (the off test is the caller's).
/// `(mu, slip_cap)`: the friction and the slip cap (`contact::capped_friction`; 0 = off).
fn select(
    w: &[f64],
    a: &[[f64; 2]],
    target: &[[f64; 2]],
    allowed: &[Vec<Mode>],
    prefer: &[Mode],
    (mu, slip_cap): (f64, f64),
    extra: impl Fn(usize, Mode, [f64; 2], [f64; 2]) -> bool,
) -> Option<Selection> {
    let m = allowed.len();
    let mut combos: Vec<Vec<Mode>> = vec![prefer.to_vec()];
    let mut idx = vec![0usize; m];
    let mut all = Vec::new();
    loop {
        all.push(
            idx.iter()
                .zip(allowed)
                .map(|(&i, al)| al[i])
                .collect::<Vec<_>>(),
        );
        let mut c = 0;
        while c < m {
            idx[c] += 1;
            if idx[c] < allowed[c].len() {
                break;
            }
            idx[c] = 0;
            c += 1;
        }
        if c == m {
            break;
        }
    }
    all.sort_by_key(|modes| modes.iter().filter(|&&md| md == Mode::Off).count());
    combos.extend(all);
    let (mut forces, mut values) = (Vec::new(), Vec::new());
    for modes in combos {
        if !solve_modes(w, a, target, &modes, mu, slip_cap, &mut forces, &mut values) {
            continue;
        }
        let ok = modes.iter().enumerate().all(|(c, &md)| {
            let (f, v) = (forces[c], values[c]);
            let caps = rigid::slip_friction(w, 2 * m, c, mu, slip_cap);
            let base = match md {
                Mode::Off => true,
                Mode::Stick => {
                    f[0] >= -0.5 * FORCE_SLACK
                        && (!mu.is_finite()
                            || f[1].abs() <= mu_for(caps, -f[1]) * f[0] + 0.5 * FORCE_SLACK)
                }
                Mode::Slip(d) => {
                    let mu_d = mu_for(caps, f64::from(d));
                    f[0] >= -0.5 * FORCE_SLACK && !jams(w, c, m, d, mu_d, jam_fraction(slip_cap))
                }
            };
            base && extra(c, md, f, v)
        });
        if ok {
            return Some((modes, forces, values));
        }
    }
    None
}
