//! Hard Move (Li et al., "HyAR", ICLR 2022), ported from the HyAR code's particle environment
//! (`multiagent/environment.py`, scenario `simple_move_4_direction_v1.py`, the multi-agent
//! particle world's `core.py` physics) with actions formed as its Hard Move scripts form them.
//!
//! A point agent in the plane must reach a target within 0.2. It has `n` actuators pointing in
//! directions evenly spaced on the circle; a discrete action `k` in `0..2^n` switches on the
//! actuators of `k`'s bits (most significant bit = direction 0, the +x axis) and its parameter
//! in `[-1, 1]` scales the summed push. The push is normalised by the longest sum over all
//! patterns, so the force is at most 2. Reward: minus the squared distance to the target, plus
//! 20 inside it; an episode ends on success (reward > 4) or after 30 steps. Every action has its
//! own parameter, so the action space is `2^n` discrete actions with one parameter each: 16 at
//! n = 4, 1024 at n = 10.

use std::f64::consts::PI;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;

use crate::error::{EnvError, Result};

/// Simulation step, s.
const DT: f64 = 0.1;
/// Velocity damping per step: `v <- v * (1 - DAMPING)`.
const DAMPING: f64 = 0.25;
const MASS: f64 = 1.0;
const FORCE_SCALE: f64 = 2.0;
const TARGET_DISTANCE: f64 = 0.2;
const SUCCESS_BONUS: f64 = 20.0;
/// A step is a success when its reward exceeds this.
pub const SUCCESS_REWARD: f64 = 4.0;
/// Steps after which an episode is truncated.
pub const MAX_STEPS: usize = 30;
/// Observation width: velocity, then the target minus the position.
pub const OBS_DIM: usize = 4;
/// The largest number of actuators accepted (`2^16` discrete actions).
pub const MAX_ACTUATORS: usize = 16;

/// The original's actuator directions: `n` angles `j * 2 pi / n`, cosine and sine rounded to 3
/// decimals (`np.around(..., 3)`).
fn directions(n: usize) -> Vec<[f64; 2]> {
    let step = (2.0 * PI) / n as f64;
    (0..n)
        .map(|j| {
            let a = j as f64 * step;
            let r3 = |v: f64| (v * 1000.0).round_ties_even() / 1000.0;
            [r3(a.cos()), r3(a.sin())]
        })
        .collect()
}

/// `sum_j v[j]` in the order of numpy's `dot` (OpenBLAS: two interleaved accumulators over
/// blocks of four, then the tail), so the table is the original's to the last bit.
fn blas_sum(v: &[f64]) -> f64 {
    let n1 = v.len() & !3;
    let (mut t1, mut t2) = (0.0, 0.0);
    for i in (0..n1).step_by(4) {
        t1 = (t1 + v[i]) + v[i + 2];
        t2 = (t2 + v[i + 1]) + v[i + 3];
    }
    let mut s = 0.0;
    for x in &v[n1..] {
        s += x;
    }
    (t1 + t2) + s
}

/// The normalised push of every pattern `k` (`get_action_motions`).
fn motions(n: usize) -> Vec<[f64; 2]> {
    let dirs = directions(n);
    let mut vx = vec![0.0; n];
    let mut vy = vec![0.0; n];
    let raw: Vec<[f64; 2]> = (0..1usize << n)
        .map(|k| {
            for (j, d) in dirs.iter().enumerate() {
                let bit = ((k >> (n - 1 - j)) & 1) as f64;
                vx[j] = bit * d[0];
                vy[j] = bit * d[1];
            }
            [blas_sum(&vx), blas_sum(&vy)]
        })
        .collect();
    let max = raw
        .iter()
        .map(|r| (r[0] * r[0] + r[1] * r[1]).sqrt())
        .fold(0.0, f64::max);
    raw.iter().map(|r| [r[0] / max, r[1] / max]).collect()
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HardMoveStep {
    /// `[vel_x, vel_y, target_x - x, target_y - y]` after the step.
    pub obs: [f64; OBS_DIM],
    /// `-d^2`, plus 20 within the target.
    pub reward: f64,
    /// The agent is within the target (reward > 4): the episode ends.
    pub success: bool,
    /// The 30th step ended without success (time limit).
    pub truncated: bool,
}

/// The Hard Move domain with `n` actuators.
#[derive(Debug, Clone)]
pub struct HardMove {
    n: usize,
    motions: Vec<[f64; 2]>,
    pos: [f64; 2],
    vel: [f64; 2],
    target: [f64; 2],
    steps: usize,
    running: bool,
    rng: ChaCha12Rng,
}

impl HardMove {
    /// The domain with `n` actuators (`2^n` discrete actions), resets drawn from `seed`; call
    /// [`reset`](Self::reset) to start.
    ///
    /// # Errors
    /// [`EnvError::Invalid`] unless `1 <= n <= 16`.
    pub fn new(n: usize, seed: u64) -> Result<Self> {
        if !(1..=MAX_ACTUATORS).contains(&n) {
            return Err(EnvError::Invalid {
                field: "n_actuators",
                reason: format!("must lie in 1..={MAX_ACTUATORS}, got {n}"),
            });
        }
        Ok(Self {
            n,
            motions: motions(n),
            pos: [0.0; 2],
            vel: [0.0; 2],
            target: [0.0; 2],
            steps: 0,
            running: false,
            rng: ChaCha12Rng::seed_from_u64(seed),
        })
    }

    /// Number of actuators.
    pub fn actuators(&self) -> usize {
        self.n
    }

    /// Number of discrete actions, `2^n`.
    pub fn num_actions(&self) -> usize {
        self.motions.len()
    }

    /// The normalised push of pattern `k` (before the parameter and the factor 2).
    pub fn motion(&self, k: usize) -> Option<[f64; 2]> {
        self.motions.get(k).copied()
    }

    /// Starts an episode at positions drawn uniformly in `[-1, 1)^2` (agent x, agent y, target
    /// x, target y, as the original draws them); `Some(seed)` reseeds the draws first.
    pub fn reset(&mut self, seed: Option<u64>) -> [f64; OBS_DIM] {
        if let Some(s) = seed {
            self.rng = ChaCha12Rng::seed_from_u64(s);
        }
        let mut u = || -1.0 + 2.0 * self.rng.random::<f64>();
        let agent = [u(), u()];
        let target = [u(), u()];
        self.reset_to(agent, target)
    }

    /// The stream the resets draw from, as it stands (for a training state).
    pub fn stream(&self) -> &ChaCha12Rng {
        &self.rng
    }

    /// Puts back a stream taken with [`stream`](Self::stream).
    pub fn set_stream(&mut self, rng: ChaCha12Rng) {
        self.rng = rng;
    }

    /// Starts an episode with the agent at rest at `agent` and the target at `target`.
    pub fn reset_to(&mut self, agent: [f64; 2], target: [f64; 2]) -> [f64; OBS_DIM] {
        self.pos = agent;
        self.vel = [0.0; 2];
        self.target = target;
        self.steps = 0;
        self.running = true;
        self.observation()
    }

    /// `[vel_x, vel_y, target_x - x, target_y - y]`.
    pub fn observation(&self) -> [f64; OBS_DIM] {
        [
            self.vel[0],
            self.vel[1],
            self.target[0] - self.pos[0],
            self.target[1] - self.pos[1],
        ]
    }

    /// The agent's position.
    pub fn agent_pos(&self) -> [f64; 2] {
        self.pos
    }

    /// The agent's velocity.
    pub fn agent_vel(&self) -> [f64; 2] {
        self.vel
    }

    /// The target's position.
    pub fn target_pos(&self) -> [f64; 2] {
        self.target
    }

    /// Applies pattern `k` with parameter `param` (meant for `[-1, 1]`; the original does not
    /// clip it, and neither does the port) for one step.
    ///
    /// # Errors
    /// [`EnvError::UnknownAction`] for `k >= 2^n`, [`EnvError::NonFiniteParameter`],
    /// [`EnvError::EpisodeOver`] after success or the 30th step.
    pub fn step(&mut self, k: usize, param: f64) -> Result<HardMoveStep> {
        let m = *self.motions.get(k).ok_or(EnvError::UnknownAction {
            index: k,
            count: self.motions.len(),
        })?;
        if !param.is_finite() {
            return Err(EnvError::NonFiniteParameter {
                index: k,
                value: param,
            });
        }
        if !self.running {
            return Err(EnvError::EpisodeOver);
        }
        let force = [(m[0] * param) * FORCE_SCALE, (m[1] * param) * FORCE_SCALE];
        for ((v, p), f) in self.vel.iter_mut().zip(self.pos.iter_mut()).zip(force) {
            *v *= 1.0 - DAMPING;
            *v += (f / MASS) * DT;
            *p += *v * DT;
        }
        let dx = self.pos[0] - self.target[0];
        let dy = self.pos[1] - self.target[1];
        let mut d2 = dx * dx + dy * dy;
        if d2 <= TARGET_DISTANCE * TARGET_DISTANCE {
            d2 -= SUCCESS_BONUS;
        }
        let reward = -d2;
        let success = reward > SUCCESS_REWARD;
        self.steps += 1;
        let truncated = !success && self.steps >= MAX_STEPS;
        self.running = !(success || truncated);
        Ok(HardMoveStep {
            obs: self.observation(),
            reward,
            success,
            truncated,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_actuators_point_along_the_axes_most_significant_bit_first() {
        let env = HardMove::new(4, 0).unwrap();
        // k = 0b1000: direction 0 (+x) alone; the longest pattern (two adjacent axes) has norm
        // sqrt(2), so a single axis is 1/sqrt(2).
        let m = env.motion(0b1000).unwrap();
        assert!((m[0] - 1.0 / 2f64.sqrt()).abs() < 1e-15 && m[1] == 0.0);
        // k = 0b0001: direction 3, -y.
        let m = env.motion(0b0001).unwrap();
        assert!(m[0] == 0.0 && (m[1] + 1.0 / 2f64.sqrt()).abs() < 1e-15);
        // Opposite actuators cancel.
        assert_eq!(env.motion(0b1010).unwrap(), [0.0, 0.0]);
        assert_eq!(env.num_actions(), 16);
    }

    #[test]
    fn one_step_by_hand() {
        let mut env = HardMove::new(4, 0).unwrap();
        env.reset_to([0.0, 0.0], [0.5, 0.0]);
        // Full push along +x: force 2/sqrt(2); v = 0.1 * force; x = 0.1 * v.
        let s = env.step(0b1000, 1.0).unwrap();
        let f = 2.0 / 2f64.sqrt();
        assert!((s.obs[0] - 0.1 * f).abs() < 1e-15);
        assert!((env.agent_pos()[0] - 0.01 * f).abs() < 1e-15);
        let d = 0.5 - 0.01 * f;
        assert!((s.reward + d * d).abs() < 1e-15 && !s.success);
    }

    #[test]
    fn success_inside_the_target_and_the_time_limit() {
        let mut env = HardMove::new(6, 1).unwrap();
        env.reset_to([0.0, 0.0], [0.1, 0.0]);
        let s = env.step(0, 0.0).unwrap();
        assert!(s.success && (s.reward - (20.0 - 0.01)).abs() < 1e-12);
        assert_eq!(env.step(0, 0.0), Err(EnvError::EpisodeOver));
        env.reset_to([0.0, 0.0], [0.9, 0.9]);
        for t in 0..MAX_STEPS {
            let s = env.step(0, 0.0).unwrap();
            assert_eq!(s.truncated, t + 1 == MAX_STEPS);
        }
        assert!(HardMove::new(0, 0).is_err() && HardMove::new(17, 0).is_err());
        assert!(matches!(
            env.step(64, 0.0),
            Err(EnvError::UnknownAction {
                index: 64,
                count: 64
            })
        ));
    }

    #[test]
    fn resets_are_uniform_in_the_square_and_seeded() {
        let mut a = HardMove::new(4, 9).unwrap();
        let mut b = HardMove::new(4, 9).unwrap();
        for _ in 0..100 {
            let (oa, ob) = (a.reset(None), b.reset(None));
            assert_eq!(oa, ob);
            assert!(
                a.agent_pos()
                    .iter()
                    .chain(&a.target_pos())
                    .all(|x| (-1.0..1.0).contains(x))
            );
        }
    }
}
