//! The impact of the rigid contact model: the limit of the penalty law's impact as its spring
//! and damper grow together (docs/model.md "Rigid contact").
//!
//! During a penalty impact the dampers dominate: with c → ∞ (and k/c fixed) the spring forces
//! k d and k ξ stay bounded while c v does not, and the impact takes a time of order m / c. In
//! the impact's own time s = c t the contact-point velocities v (normal and tangential, per
//! contact) then follow the piecewise-linear ODE
//!
//!   dv/ds = W f(v),   f_n = max(0, −v_n),   f_t = −clip(v_t, −μ f_n, μ f_n),
//!
//! with W the contact points' inverse inertia (Delassus matrix); the impulse is P = ∫ f ds. The
//! impact is plastic (v_n → 0, no rebound) and frictional in the same way as the penalty law:
//! a contact slips while its tangential damper would exceed μ times the normal one, sticks
//! otherwise, and a contact whose point moves away takes no impulse. A closed-form rule (e.g.
//! friction opposing the post-impact slip) differs from this limit whenever the slip stops or
//! reverses during the impact; measured on random motions of a two-obstacle scene, by up to
//! several millimetres at the tip.
//!
//! The right side is linear on each regime (every contact separated, sticking or slipping one
//! way), so the ODE is solved exactly there: the augmented state (v, P) advances by matrix
//! exponentials over steps that double while the regime holds, and a regime change inside a
//! step is located by bisection (the right side is continuous across it). An explicit
//! integrator would need steps below 1 / |W| for stability and far below it for accuracy (a
//! classical Runge–Kutta at the stability limit moved the tip of a two-obstacle run by 0.1 mm),
//! while the impact lasts many times 1 / λ_min(W).

use nalgebra::{DMatrix, DVector};

/// The impact is over when no contact approaches faster than this fraction of the largest
/// pre-impact contact speed (or than this many m/s when all are slower than 1 mm/s × 1e-3).
pub const END_SPEED: f64 = 1e-12;
/// Upper bound on the steps of one impact: doubling steps and bisection levels.
pub const MAX_STEPS: usize = 20_000;

/// Regime code of one contact at velocity `v`: 0 separated, 1 stick, 2 slip +t, 3 slip −t.
#[inline]
fn regime(v: [f64; 2], mu: f64) -> u8 {
    let fn_ = -v[0];
    if fn_ <= 0.0 {
        0
    } else if mu.is_infinite() || (mu > 0.0 && v[1].abs() <= mu * fn_) {
        1
    } else if v[1] >= 0.0 {
        2
    } else {
        3
    }
}

/// f = D v for one contact in `regime` (2 × 2, row-major).
#[inline]
fn force_matrix(regime: u8, mu: f64) -> [f64; 4] {
    match regime {
        0 => [0.0; 4],
        1 => [-1.0, 0.0, 0.0, -1.0],
        // f_n = −v_n, f_t = −μ σ f_n = μ σ v_n.
        2 => [-1.0, 0.0, if mu > 0.0 { mu } else { 0.0 }, 0.0],
        _ => [-1.0, 0.0, if mu > 0.0 { -mu } else { 0.0 }, 0.0],
    }
}

/// The augmented generator of (v, P) for regimes `r`: d/ds [v; P] = [[W D, 0], [D, 0]] [v; P].
fn generator(w: &[f64], r: &[u8], mu: f64) -> DMatrix<f64> {
    let m = r.len();
    let dim = 2 * m;
    let k = 2 * dim;
    let mut d = vec![0.0; dim * dim];
    for (c, &rc) in r.iter().enumerate() {
        let dc = force_matrix(rc, mu);
        for e in 0..2 {
            for f in 0..2 {
                d[(2 * c + e) * dim + 2 * c + f] = dc[e * 2 + f];
            }
        }
    }
    let mut b = DMatrix::zeros(k, k);
    for i in 0..dim {
        for j in 0..dim {
            b[(i, j)] = (0..dim).map(|l| w[i * dim + l] * d[l * dim + j]).sum();
            b[(dim + i, j)] = d[i * dim + j];
        }
    }
    b
}

/// Bisection depth of a regime switch: the bracket shrinks to h / 2^30 ≈ 1e-9 h.
const BISECTIONS: usize = 30;

/// `exp(b h / 2^j) − I` for j = 1 … BISECTIONS. The smallest comes from its Taylor series
/// (argument norm at most 1e-2, six terms: truncation below 1e-18 relative; the series starts
/// deeper than level BISECTIONS only when `b h` is larger than 1e-2 · 2^BISECTIONS) and each
/// larger one from the next smaller by `X ← 2X + X²`, i.e. squaring `I + X` without ever
/// forming I + X: the deviations from I keep their relative precision, which squaring I + X
/// would lose.
fn halves(b: &DMatrix<f64>, h: f64) -> Vec<DMatrix<f64>> {
    let norm = b.abs().row_sum().max() * h / 2f64.powi(BISECTIONS as i32);
    let extra = if norm > 1e-2 {
        (norm / 1e-2).log2().ceil() as usize
    } else {
        0
    };
    let depth = BISECTIONS + extra;
    let a = b * (h / 2f64.powi(depth as i32));
    let mut x = a.clone();
    let mut term = a.clone();
    for k in 2..=6 {
        term = &term * &a / k as f64;
        x += &term;
    }
    let mut out = Vec::with_capacity(BISECTIONS);
    for j in (1..=depth).rev() {
        if j <= BISECTIONS {
            out.push(x.clone());
        }
        if j > 1 {
            x = &x * 2.0 + &x * &x;
        }
    }
    out.reverse();
    out
}

fn regimes_of(x: &DVector<f64>, m: usize, mu: f64) -> Vec<u8> {
    (0..m)
        .map(|c| regime([x[2 * c], x[2 * c + 1]], mu))
        .collect()
}

/// Impulses (P_n, P_t) per contact, N·s, of the impact of contact points with pre-impact
/// velocities `v0` (normal, tangential; m/s) and Delassus matrix `w` (2m × 2m, row-major, per
/// contact (n, t)); friction `mu`. Also returns the post-impact velocities and the number of
/// steps (doubling steps and bisection levels).
pub fn impulse(w: &[f64], v0: &[[f64; 2]], mu: f64) -> (Vec<[f64; 2]>, Vec<[f64; 2]>, usize) {
    let m = v0.len();
    let dim = 2 * m;
    let k = 2 * dim;
    let wnorm = (0..dim)
        .map(|i| (0..dim).map(|j| w[i * dim + j].abs()).sum::<f64>())
        .fold(0.0f64, f64::max);
    let mut x = DVector::zeros(k);
    for c in 0..m {
        x[2 * c] = v0[c][0];
        x[2 * c + 1] = v0[c][1];
    }
    let scale = v0
        .iter()
        .map(|v| v[0].abs().max(v[1].abs()))
        .fold(0.0f64, f64::max);
    let end = END_SPEED * scale.max(1e-6);
    let approaching = |x: &DVector<f64>| (0..m).any(|c| -x[2 * c] > end);
    let mut steps = 0;
    if wnorm > 0.0 && wnorm.is_finite() {
        let h0 = 0.01 / wnorm;
        let mut h = h0;
        let mut r = regimes_of(&x, m, mu);
        // exp(B h) of the current regime and step, squared for the doubled step: while the
        // regime holds, the steps are the squaring phase of scaling and squaring (from a norm
        // of 0.01), and one exponential per regime serves them all.
        let mut step_exp: Option<DMatrix<f64>> = None;
        while approaching(&x) && steps < MAX_STEPS {
            let b = generator(w, &r, mu);
            let e = step_exp.take().unwrap_or_else(|| (&b * h).exp());
            let trial = &e * &x;
            steps += 1;
            if regimes_of(&trial, m, mu) == r {
                x = trial;
                h *= 2.0;
                step_exp = Some(&e * &e);
                continue;
            }
            // The regime changes inside (0, h]: bisect for the switch (to h / 2^BISECTIONS),
            // then go on past it. Level j of the bisection advances by h / 2^j from the
            // bracket's left end; `halves` yields those propagators.
            // The bracket [lo, hi] and its states; the right end is always on the new side,
            // also when MAX_STEPS stops the bisection early.
            let (mut lo, mut hi) = (0.0, h);
            let (mut x_lo, mut x_hi) = (x.clone(), trial);
            for (j, e_j) in halves(&b, h).iter().enumerate() {
                if steps >= MAX_STEPS {
                    break;
                }
                let mid = lo + h / 2f64.powi(j as i32 + 1);
                let xm = &x_lo + e_j * &x_lo;
                steps += 1;
                if regimes_of(&xm, m, mu) == r {
                    lo = mid;
                    x_lo = xm;
                } else {
                    hi = mid;
                    x_hi = xm;
                }
            }
            x = x_hi;
            r = regimes_of(&x, m, mu);
            h = h0.max(hi);
        }
    }
    let p = (0..m)
        .map(|c| [x[dim + 2 * c], x[dim + 2 * c + 1]])
        .collect();
    let v = (0..m).map(|c| [x[2 * c], x[2 * c + 1]]).collect();
    (p, v, steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bisection_propagators_match_the_matrix_exponential() {
        // A two-contact slip/stick generator at a large step (norm ≈ 300, as late in an impact).
        let w = [
            3.0, 0.4, 0.2, 0.1, 0.4, 1.0, 0.3, 0.0, 0.2, 0.3, 2.0, 0.5, 0.1, 0.0, 0.5, 0.7,
        ];
        let b = generator(&w, &[2, 1], 0.8);
        let h = 60.0;
        // Compared as propagators I + X against nalgebra's exponential (which cannot resolve
        // X itself below 1e-16 at the deep levels).
        let eye = DMatrix::<f64>::identity(8, 8);
        for (j, x) in halves(&b, h).iter().enumerate() {
            let want = (&b * (h / 2f64.powi(j as i32 + 1))).exp();
            let err = (&eye + x - &want).abs().max() / want.abs().max();
            assert!(err < 1e-12, "level {}: error {err:e}", j + 1);
        }
        assert_eq!(halves(&b, h).len(), BISECTIONS);
    }

    #[test]
    fn frictionless_single_contact_stops_the_normal_velocity_only() {
        // W = diag(2, 1): the normal impulse is v_n⁻ / W_nn, the slip is untouched.
        let (p, v, _) = impulse(&[2.0, 0.0, 0.0, 1.0], &[[-1.0, 0.5]], 0.0);
        assert!((p[0][0] - 0.5).abs() < 1e-8, "{p:?}");
        assert_eq!(p[0][1], 0.0);
        assert!(v[0][0].abs() < 1e-9 && (v[0][1] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn sticking_impact_of_decoupled_directions_matches_the_exponential_solution() {
        // W = diag(a, b), |v_t| ≤ μ |v_n| throughout when b ≥ a: v = v⁻ exp(−W s), P = v⁻ / W.
        let (p, v, _) = impulse(&[1.0, 0.0, 0.0, 3.0], &[[-1.0, 0.2]], 1.0);
        assert!(
            (p[0][0] - 1.0).abs() < 1e-8 && (p[0][1] + 0.2 / 3.0).abs() < 1e-8,
            "{p:?}"
        );
        assert!(v[0][1].abs() < 1e-9);
    }

    #[test]
    fn sliding_impact_takes_mu_times_the_normal_impulse() {
        // Heavy tangential direction (small W_tt): the slip outlasts the impact; P_t = −μ P_n.
        let (p, v, _) = impulse(&[4.0, 0.0, 0.0, 0.01], &[[-1.0, 1.0]], 0.5);
        assert!((p[0][0] - 0.25).abs() < 1e-8);
        assert!((p[0][1] + 0.5 * p[0][0]).abs() < 1e-8, "{p:?}");
        assert!((v[0][1] - (1.0 - 0.01 * 0.125)).abs() < 1e-8);
    }

    #[test]
    fn a_separating_contact_takes_no_impulse() {
        let (p, _, _) = impulse(
            &[
                1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            ],
            &[[-1.0, 0.0], [0.5, 0.0]],
            1.0,
        );
        assert_eq!(p[1], [0.0, 0.0]);
    }
}
