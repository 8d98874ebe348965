//! `pasac::Environment` for both benchmarks (feature `pasac`): float32 observations, the
//! chosen action's parameter read from the agent's flat parameter vector.

use pasac::{Bound, Environment, HybridAction, HybridActionSpace, StepOutcome};

use crate::error::{EnvError, Result};
use crate::hard_move::{self, HardMove};
use crate::platform::{self, Platform, PlatformAction};

fn write(src: &[f64], dst: &mut [f32]) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d = *s as f32;
    }
}

/// The chosen action's parameter in a per-action space.
fn param(space: &HybridActionSpace, action: &HybridAction) -> Result<f64> {
    let k = action.discrete;
    if k >= space.num_discrete() {
        return Err(EnvError::UnknownAction {
            index: k,
            count: space.num_discrete(),
        });
    }
    let p = action.continuous[space.param_range(k)][0];
    Ok(f64::from(p))
}

/// Platform's action space for PASAC: run, hop, leap, each with its own parameter in the
/// original's bounds.
pub fn platform_space() -> HybridActionSpace {
    let per_action = (0..3)
        .map(|k| {
            vec![Bound::new(
                platform::PARAMETER_MIN[k] as f32,
                platform::PARAMETER_MAX[k] as f32,
            )]
        })
        .collect();
    HybridActionSpace::new(3, Vec::new(), per_action).expect("Platform's bounds are valid")
}

/// Hard Move's action space for PASAC: `2^n` patterns, each with a parameter in `[-1, 1]`, and
/// as each action's code ([`HybridActionSpace::with_action_codes`]) its actuator pattern: `n`
/// values, 1 where actuator `j` fires (bit `n - 1 - j` of the action index, as
/// [`HardMove::step`] reads it), else 0. Only `critic_input = "executed-code"` and
/// `param_heads = "coded"` read the codes.
pub fn hard_move_space(n: usize) -> Result<HybridActionSpace> {
    if !(1..=hard_move::MAX_ACTUATORS).contains(&n) {
        return Err(EnvError::Invalid {
            field: "n_actuators",
            reason: format!("must lie in 1..={}, got {n}", hard_move::MAX_ACTUATORS),
        });
    }
    let k = 1usize << n;
    let codes = (0..k)
        .map(|a| (0..n).map(|j| ((a >> (n - 1 - j)) & 1) as f32).collect())
        .collect();
    HybridActionSpace::new(k, Vec::new(), vec![vec![Bound::new(-1.0, 1.0)]; k])
        .and_then(|s| s.with_action_codes(codes))
        .map_err(|e| EnvError::Invalid {
            field: "action space",
            reason: e.to_string(),
        })
}

/// Platform as PASAC trains on it.
#[derive(Debug, Clone)]
pub struct PlatformEnv {
    env: Platform,
    space: HybridActionSpace,
}

impl PlatformEnv {
    /// Platform with its draws seeded by `seed` and episodes truncated after `max_steps`
    /// actions (`None`: run to the terminal).
    pub fn new(seed: u64, max_steps: Option<usize>) -> Self {
        Self {
            env: Platform::new(seed).with_max_steps(max_steps),
            space: platform_space(),
        }
    }
}

impl PlatformEnv {
    /// The stream of the dynamics' normal draws, as it stands (for a training state).
    pub fn stream(&mut self) -> rand_chacha::ChaCha12Rng {
        self.env.noise_mut().stream().clone()
    }

    /// Puts back a stream taken with [`stream`](Self::stream).
    pub fn set_stream(&mut self, rng: rand_chacha::ChaCha12Rng) {
        self.env.noise_mut().set_stream(rng);
    }
}

impl Environment for PlatformEnv {
    type Error = EnvError;

    fn obs_dim(&self) -> usize {
        platform::OBS_DIM
    }

    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<()> {
        write(&self.env.reset(seed), obs);
        Ok(())
    }

    fn step(&mut self, action: &HybridAction, next_obs: &mut [f32]) -> Result<StepOutcome> {
        let p = param(&self.space, action)?;
        let s = self
            .env
            .step(PlatformAction::from_index(action.discrete)?, p)?;
        write(&s.obs, next_obs);
        Ok(StepOutcome {
            reward: s.reward as f32,
            terminated: s.terminal,
            truncated: s.truncated,
        })
    }
}

/// Hard Move as PASAC trains on it: success is terminal, the 30-step limit a truncation.
#[derive(Debug, Clone)]
pub struct HardMoveEnv {
    env: HardMove,
    space: HybridActionSpace,
    last: Option<hard_move::HardMoveStep>,
}

impl HardMoveEnv {
    /// Hard Move with `n` actuators, resets drawn from `seed`.
    ///
    /// # Errors
    /// [`EnvError::Invalid`] unless `1 <= n <= 16`.
    pub fn new(n: usize, seed: u64) -> Result<Self> {
        Ok(Self {
            env: HardMove::new(n, seed)?,
            space: hard_move_space(n)?,
            last: None,
        })
    }

    /// The stream the resets draw from, as it stands (for a training state).
    pub fn stream(&mut self) -> rand_chacha::ChaCha12Rng {
        self.env.stream().clone()
    }

    /// Puts back a stream taken with [`stream`](Self::stream).
    pub fn set_stream(&mut self, rng: rand_chacha::ChaCha12Rng) {
        self.env.set_stream(rng);
    }

    /// Whether the last step reached the target.
    pub fn last_success(&self) -> bool {
        self.last.is_some_and(|s| s.success)
    }
}

impl Environment for HardMoveEnv {
    type Error = EnvError;

    fn obs_dim(&self) -> usize {
        hard_move::OBS_DIM
    }

    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<()> {
        self.last = None;
        write(&self.env.reset(seed), obs);
        Ok(())
    }

    fn step(&mut self, action: &HybridAction, next_obs: &mut [f32]) -> Result<StepOutcome> {
        let p = param(&self.space, action)?;
        let s = self.env.step(action.discrete, p)?;
        self.last = Some(s);
        write(&s.obs, next_obs);
        Ok(StepOutcome {
            reward: s.reward as f32,
            terminated: s.success,
            truncated: s.truncated,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chosen_actions_parameter_drives_the_step() {
        let mut env = HardMoveEnv::new(4, 0).unwrap();
        let space = hard_move_space(4).unwrap();
        let mut obs = [0.0f32; 4];
        env.reset(Some(1), &mut obs).unwrap();
        let mut a = HybridAction::zeros(&space);
        a.discrete = 0b1000;
        a.continuous[space.param_range(0b1000)][0] = 1.0;
        let mut next = [0.0f32; 4];
        env.step(&a, &mut next).unwrap();
        // Pushing along +x from rest: the x velocity is positive, the y velocity zero.
        assert!(next[0] > 0.0 && next[1] == 0.0);
        a.discrete = 16;
        assert!(env.step(&a, &mut next).is_err());
        assert_eq!(platform_space().num_continuous(), 3);
    }

    #[test]
    fn hard_move_codes_are_the_actuators_each_action_fires() {
        // The push of action k is the sum of the directions j * 2 pi / n of the actuators it
        // fires, over the longest such sum (the module docs); rebuild it from the codes alone.
        let n = 6;
        let space = hard_move_space(n).unwrap();
        let env = HardMove::new(n, 0).unwrap();
        let codes = space.action_codes().unwrap();
        assert_eq!(codes.len(), 64);
        assert_eq!(codes[0b100000], vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let raw: Vec<[f64; 2]> = codes
            .iter()
            .map(|c| {
                let mut m = [0.0, 0.0];
                for (j, &b) in c.iter().enumerate() {
                    let a = j as f64 * std::f64::consts::TAU / n as f64;
                    m[0] += f64::from(b) * a.cos();
                    m[1] += f64::from(b) * a.sin();
                }
                m
            })
            .collect();
        let longest = raw.iter().map(|m| m[0].hypot(m[1])).fold(0.0, f64::max);
        for (k, m) in raw.iter().enumerate() {
            let want = env.motion(k).unwrap();
            // The original rounds each direction to 3 decimals.
            assert!(
                (m[0] / longest - want[0]).abs() < 2e-3 && (m[1] / longest - want[1]).abs() < 2e-3,
                "action {k}: {m:?} vs {want:?}"
            );
        }
    }
}
