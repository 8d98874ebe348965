//! Where an environment's normal draws come from: a seeded generator, or a recording replayed
//! draw by draw (so that a port reproduces the original's steps whatever the original's RNG).

use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::error::{EnvError, Result};

/// A source of normal draws, called as the originals call numpy's `np_random.normal(loc, scale)`.
pub trait NormalSource {
    /// The next draw from `N(mean, std^2)`.
    ///
    /// # Errors
    /// [`EnvError::NoiseExhausted`] when a recording has no draws left.
    fn normal(&mut self, mean: f64, std: f64) -> Result<f64>;
}

/// Draws from a seeded ChaCha12 generator (rand's `ChaCha12Rng`) (the default source).
#[derive(Debug, Clone)]
pub struct SeededNormal {
    rng: ChaCha12Rng,
}

impl SeededNormal {
    /// A source seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha12Rng::seed_from_u64(seed),
        }
    }
}

impl SeededNormal {
    /// The stream the draws come from, as it stands (for a training state).
    pub fn stream(&self) -> &ChaCha12Rng {
        &self.rng
    }

    /// Puts back a stream taken with [`stream`](Self::stream).
    pub fn set_stream(&mut self, rng: ChaCha12Rng) {
        self.rng = rng;
    }
}

impl NormalSource for SeededNormal {
    fn normal(&mut self, mean: f64, std: f64) -> Result<f64> {
        // numpy's `normal(loc, scale)` is `loc + scale * standard_normal()`.
        let z: f64 = StandardNormal.sample(&mut self.rng);
        Ok(mean + std * z)
    }
}

/// Replays recorded draws in order, ignoring `mean` and `std`: a recording holds the original's
/// `normal(loc, scale)` results as drawn, already scaled.
#[derive(Debug, Clone, Default)]
pub struct Recorded {
    draws: Vec<f64>,
    next: usize,
}

impl Recorded {
    /// Replays `draws`.
    pub fn new(draws: Vec<f64>) -> Self {
        Self { draws, next: 0 }
    }

    /// Appends more draws (a recording stores them step by step).
    pub fn extend(&mut self, draws: impl IntoIterator<Item = f64>) {
        self.draws.extend(draws);
    }

    /// Draws not used yet.
    pub fn remaining(&self) -> usize {
        self.draws.len() - self.next
    }

    /// Draws used so far.
    pub fn used(&self) -> usize {
        self.next
    }
}

impl NormalSource for Recorded {
    fn normal(&mut self, _mean: f64, _std: f64) -> Result<f64> {
        let x = *self
            .draws
            .get(self.next)
            .ok_or(EnvError::NoiseExhausted { used: self.next })?;
        self.next += 1;
        Ok(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recorded_replays_in_order_then_errors() {
        let mut r = Recorded::new(vec![0.5, -1.0]);
        assert_eq!(r.normal(0.0, 0.1).unwrap(), 0.5);
        assert_eq!(r.normal(3.0, 2.0).unwrap(), -1.0);
        assert_eq!(
            r.normal(0.0, 1.0),
            Err(EnvError::NoiseExhausted { used: 2 })
        );
    }

    #[test]
    fn seeded_is_reproducible_and_has_the_asked_moments() {
        let mut c = SeededNormal::new(4);
        let zs: Vec<f64> = (0..20_000).map(|_| c.normal(2.0, 0.5).unwrap()).collect();
        let m = zs.iter().sum::<f64>() / zs.len() as f64;
        assert!((m - 2.0).abs() < 0.015, "{m}");
        let mut a = SeededNormal::new(3);
        let mut b = SeededNormal::new(3);
        let xs: Vec<f64> = (0..20_000).map(|_| a.normal(0.0, 1.0).unwrap()).collect();
        let ys: Vec<f64> = (0..20_000).map(|_| b.normal(0.0, 1.0).unwrap()).collect();
        assert_eq!(xs, ys);
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        // 20,000 draws: the mean's standard error is 0.007, the variance's 0.01.
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
    }
}
