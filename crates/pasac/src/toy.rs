//! A small hybrid-action task with a known optimum, for tests, examples and smoke runs.

use rand::{Rng, SeedableRng, rngs::StdRng};

use crate::env::{Environment, StepOutcome};
use crate::space::{Bound, HybridAction, HybridActionSpace};

/// Two-step 1-D reach: the agent starts at `x0 ~ U(-1.6, 1.6)` and has two moves to reach 0.
///
/// - Observation `[x, t]`, `t` in {0, 1} the step index.
/// - Action: discrete direction (0 = left, 1 = right) with one shared continuous magnitude
///   `m` in [0, 1]; `x <- x -/+ m`.
/// - Reward 0 after the first move, `1 - |x|` after the second, which ends the episode
///   (terminal). The reward arrives only at the end, so the first move is learned through the
///   bootstrapped value of the second.
///
/// Optimal return: exactly 1 for every start (`|x0| <= 1.6 < 2`: two moves of at most 1 reach
/// 0, with interior magnitudes, e.g. `|x0| / 2` twice). A uniformly random policy scores about
/// 0.1 on average.
#[derive(Debug, Clone)]
pub struct TwoStepReach {
    x: f32,
    t: u32,
    rng: StdRng,
}

impl TwoStepReach {
    /// The optimal expected return.
    pub const OPTIMAL_RETURN: f32 = 1.0;

    /// A task whose start positions are drawn from a generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            x: 0.0,
            t: 0,
            rng: StdRng::seed_from_u64(seed),
        }
    }

    /// The action space: 2 discrete directions, one shared magnitude in [0, 1].
    pub fn action_space() -> HybridActionSpace {
        HybridActionSpace::new(2, vec![Bound::new(0.0, 1.0)], vec![]).expect("valid constant space")
    }
}

impl Environment for TwoStepReach {
    type Error = std::convert::Infallible;

    fn obs_dim(&self) -> usize {
        2
    }

    /// `Some(seed)` reseeds the start positions' generator; `None` draws the next one.
    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), Self::Error> {
        if let Some(seed) = seed {
            self.rng = StdRng::seed_from_u64(seed);
        }
        self.x = self.rng.random_range(-1.6..1.6);
        self.t = 0;
        obs.copy_from_slice(&[self.x, 0.0]);
        Ok(())
    }

    fn step(
        &mut self,
        action: &HybridAction,
        next_obs: &mut [f32],
    ) -> Result<StepOutcome, Self::Error> {
        let m = action.continuous[0].clamp(0.0, 1.0);
        self.x += if action.discrete == 1 { m } else { -m };
        self.t += 1;
        next_obs.copy_from_slice(&[self.x, self.t as f32]);
        let done = self.t >= 2;
        Ok(StepOutcome {
            reward: if done { 1.0 - self.x.abs() } else { 0.0 },
            terminated: done,
            truncated: false,
        })
    }
}
