//! Selection, crossover, mutation and bound handling. Each operator draws only from the stream
//! it is given, so a child depends on nothing but its key and the previous generation.

use rand_chacha::ChaCha8Rng;

use super::problem::Bounds;
use super::rng::{index, standard_normal, uniform};
use super::settings::Crossover;

/// Tournament selection: draw `size` individuals with replacement and return the one of best
/// rank. `rank[i]` is individual i's position in the feasibility-rule order (0 = best; ranks
/// are distinct, so there are no ties). Works on ranks only, so it needs no fitness scaling and
/// applies Deb's rules directly.
pub(crate) fn tournament(rng: &mut ChaCha8Rng, rank: &[usize], size: usize) -> usize {
    let mut winner = index(rng, rank.len());
    for _ in 1..size {
        let c = index(rng, rank.len());
        if rank[c] < rank[winner] {
            winner = c;
        }
    }
    winner
}

/// One crossover child of `a` and `b` (not yet inside the bounds).
pub(crate) fn crossover(kind: Crossover, a: &[f64], b: &[f64], rng: &mut ChaCha8Rng) -> Vec<f64> {
    match kind {
        Crossover::Scattered => a
            .iter()
            .zip(b)
            .map(|(&x, &y)| if uniform(rng) < 0.5 { x } else { y })
            .collect(),
        Crossover::Blend { alpha } => a
            .iter()
            .zip(b)
            .map(|(&x, &y)| {
                let (lo, hi) = (x.min(y), x.max(y));
                let d = hi - lo;
                let u = uniform(rng);
                (lo - alpha * d) + u * (1.0 + 2.0 * alpha) * d
            })
            .collect(),
    }
}

/// Gaussian mutation: `parent + N(0, sigma_i)` in every coordinate (not yet inside the bounds).
pub(crate) fn mutate(parent: &[f64], sigma: &[f64], rng: &mut ChaCha8Rng) -> Vec<f64> {
    parent
        .iter()
        .zip(sigma)
        .map(|(&x, &s)| x + s * standard_normal(rng))
        .collect()
}

/// Folds a coordinate back into [lo, hi] by reflecting at the bounds (as often as needed), then
/// clamps against rounding. Reflection keeps the step's distribution near a bound instead of
/// piling children onto it as clamping would, so optima on or near a bound stay reachable.
pub(crate) fn reflect(v: f64, lo: f64, hi: f64) -> f64 {
    let w = hi - lo;
    if !v.is_finite() {
        return lo + 0.5 * w;
    }
    if v >= lo && v <= hi {
        return v;
    }
    if w <= 0.0 {
        return lo;
    }
    let mut y = (v - lo).rem_euclid(2.0 * w);
    if y > w {
        y = 2.0 * w - y;
    }
    (lo + y).clamp(lo, hi)
}

/// Puts `x` inside the bounds by reflection.
pub(crate) fn reflect_into(x: &mut [f64], bounds: &Bounds) {
    for (i, v) in x.iter_mut().enumerate() {
        *v = reflect(*v, bounds.lower[i], bounds.upper[i]);
    }
}

/// Hard clamp (after `Problem::repair`, which should already respect the bounds).
pub(crate) fn clamp_into(x: &mut [f64], bounds: &Bounds) {
    for (i, v) in x.iter_mut().enumerate() {
        *v = if v.is_nan() {
            bounds.lower[i] + 0.5 * bounds.width(i)
        } else {
            v.clamp(bounds.lower[i], bounds.upper[i])
        };
    }
}

#[cfg(test)]
mod tests {
    use super::super::rng::{stream, Purpose};
    use super::*;

    #[test]
    fn reflection_folds_into_bounds() {
        assert_eq!(reflect(0.5, 0.0, 1.0), 0.5);
        assert!((reflect(1.25, 0.0, 1.0) - 0.75).abs() < 1e-15);
        assert!((reflect(-0.25, 0.0, 1.0) - 0.25).abs() < 1e-15);
        assert!((reflect(2.25, 0.0, 1.0) - 0.25).abs() < 1e-15); // two folds
        assert!((reflect(-1.75, 0.0, 1.0) - 0.25).abs() < 1e-15);
        assert_eq!(reflect(3.0, 2.0, 2.0), 2.0); // fixed variable
        assert_eq!(reflect(f64::INFINITY, 0.0, 1.0), 0.5);
        assert_eq!(reflect(f64::NAN, -1.0, 1.0), 0.0);
        for k in 0..1000 {
            let v = -50.0 + 0.1 * k as f64;
            let r = reflect(v, -0.1, 0.3);
            assert!((-0.1..=0.3).contains(&r), "{v} -> {r}");
        }
    }

    #[test]
    fn tournament_prefers_better_rank() {
        // rank[i] = i: index 0 is best. Binary tournaments pick the better of two draws, so the
        // best wins ~2/n - 1/n² of the time, the worst only 1/n².
        let rank: Vec<usize> = (0..10).collect();
        let mut wins = [0usize; 10];
        for t in 0..20_000 {
            let mut rng = stream(3, 0, t, Purpose::Selection);
            wins[tournament(&mut rng, &rank, 2)] += 1;
        }
        assert!(wins[0] > 3_400 && wins[0] < 4_200, "{wins:?}");
        assert!(wins[9] < 400, "{wins:?}");
        let mut rng = stream(3, 0, 0, Purpose::Selection);
        assert_eq!(tournament(&mut rng, &rank, 10_000), 0);
    }

    #[test]
    fn blend_spans_widened_interval_and_scattered_copies() {
        let mut rng = stream(5, 1, 2, Purpose::Crossover);
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for _ in 0..5_000 {
            let c = crossover(Crossover::Blend { alpha: 0.5 }, &[1.0], &[2.0], &mut rng)[0];
            lo = lo.min(c);
            hi = hi.max(c);
        }
        assert!(
            (0.5..0.52).contains(&lo) && (2.48..=2.5).contains(&hi),
            "{lo} {hi}"
        );
        let c = crossover(Crossover::Scattered, &[1.0; 8], &[2.0; 8], &mut rng);
        assert!(c.iter().all(|&v| v == 1.0 || v == 2.0));
        assert!(c.contains(&1.0) || c.contains(&2.0));
    }
}
