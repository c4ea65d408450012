//! Counter-based random streams: every random number is drawn from a stream keyed by
//! (seed, generation, individual index, purpose), never from a shared generator. Which thread
//! handles an individual, and in what order, therefore cannot change any draw.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What a stream is used for, so that one individual's draws for different jobs never overlap.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub(crate) enum Purpose {
    Init = 1,
    Selection = 2,
    Crossover = 3,
    Mutation = 4,
}

/// The stream for one (seed, generation, index, purpose). The four words are the 256-bit
/// ChaCha key itself rather than a 64-bit hash of them, so distinct keys can never collide;
/// ChaCha is a PRF, so structured keys still give independent-looking streams.
pub(crate) fn stream(seed: u64, generation: usize, index: usize, purpose: Purpose) -> ChaCha8Rng {
    let words = [seed, generation as u64, index as u64, purpose as u64];
    let mut key = [0u8; 32];
    for (chunk, w) in key.chunks_exact_mut(8).zip(words) {
        chunk.copy_from_slice(&w.to_le_bytes());
    }
    ChaCha8Rng::from_seed(key)
}

/// Uniform on [0, 1).
pub(crate) fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    rng.random::<f64>()
}

/// Standard normal by Box–Muller (one value per call; rand 0.9 ships no normal sampler and
/// rand_distr is not a dependency).
pub(crate) fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = 1.0 - uniform(rng); // (0, 1], so ln is finite
    let u2 = uniform(rng);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Uniform index in 0..n (n ≥ 1).
pub(crate) fn index(rng: &mut ChaCha8Rng, n: usize) -> usize {
    rng.random_range(0..n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn first(seed: u64, g: usize, i: usize, p: Purpose) -> u64 {
        stream(seed, g, i, p).random::<u64>()
    }

    #[test]
    fn same_key_same_stream_and_keys_are_distinct() {
        assert_eq!(
            first(7, 3, 4, Purpose::Mutation),
            first(7, 3, 4, Purpose::Mutation)
        );
        let base = first(7, 3, 4, Purpose::Mutation);
        assert_ne!(base, first(8, 3, 4, Purpose::Mutation));
        assert_ne!(base, first(7, 4, 4, Purpose::Mutation));
        assert_ne!(base, first(7, 3, 5, Purpose::Mutation));
        assert_ne!(base, first(7, 3, 4, Purpose::Crossover));
        // Swapped counters must not alias either.
        assert_ne!(
            first(7, 3, 4, Purpose::Selection),
            first(7, 4, 3, Purpose::Selection)
        );
    }

    #[test]
    fn normal_has_unit_moments() {
        let mut rng = stream(1, 0, 0, Purpose::Mutation);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| standard_normal(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var - 1.0).abs() < 0.05, "var {var}");
    }
}
