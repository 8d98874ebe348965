//! An environment interface and a training loop with callbacks, for environments that fit it.
//! The agent's own [`act`](crate::Agent::act) / [`observe`](crate::Agent::observe) /
//! [`update`](crate::Agent::update) steps remain available for loops that do not.

use std::ops::ControlFlow;

use crate::agent::{Agent, UpdateStats};
use crate::replay::Transition;
use crate::space::HybridAction;

/// What one environment step returned besides the next observation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// Reward of the step.
    pub reward: f32,
    /// The episode reached a terminal state (no bootstrap).
    pub terminated: bool,
    /// The episode was cut off, e.g. by a time limit (bootstrapped).
    pub truncated: bool,
}

/// An episodic environment with flat `f32` observations and hybrid actions.
pub trait Environment {
    /// Observation width.
    fn obs_dim(&self) -> usize;
    /// Starts an episode, writing its first observation into `obs` (`obs_dim` long).
    fn reset(&mut self, obs: &mut [f32]);
    /// Applies `action`, writing the next observation into `next_obs`.
    fn step(&mut self, action: &HybridAction, next_obs: &mut [f32]) -> StepOutcome;
}

/// Progress reported to the [`train`] callback.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrainEvent<'a> {
    /// A gradient step was taken.
    Update(&'a UpdateStats),
    /// An episode finished (terminated or truncated).
    EpisodeEnd {
        /// Episodes finished so far, this one included.
        episode: u64,
        /// Undiscounted return of the episode.
        episode_return: f32,
        /// Steps in the episode.
        length: u64,
        /// The agent's environment steps so far.
        env_steps: u64,
    },
}

/// Totals of a [`train`] call.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrainSummary {
    /// Environment steps taken in this call.
    pub env_steps: u64,
    /// Gradient steps taken in this call.
    pub updates: u64,
    /// Episodes finished in this call.
    pub episodes: u64,
}

/// Runs `steps` environment steps of Algorithm 1: act (stochastic policy, uniform during the
/// warm-up), step, observe, then [`gradient_steps`](crate::PasacConfig::gradient_steps) updates
/// once the agent is [`ready`](Agent::ready). Episodes restart on termination or truncation. The
/// callback sees every update and every episode end; returning `ControlFlow::Break(())` stops
/// early.
///
/// # Panics
/// If the environment's observation width is not the agent's.
pub fn train<E: Environment>(
    agent: &mut Agent,
    env: &mut E,
    steps: u64,
    mut callback: impl FnMut(TrainEvent<'_>) -> ControlFlow<()>,
) -> TrainSummary {
    let n = env.obs_dim();
    assert_eq!(
        n,
        agent.obs_dim(),
        "environment and agent observation widths differ"
    );
    let (mut obs, mut next) = (vec![0.0; n], vec![0.0; n]);
    let mut action = HybridAction::zeros(agent.action_space());
    let mut summary = TrainSummary::default();
    let (mut ep_return, mut ep_len) = (0.0f32, 0u64);
    env.reset(&mut obs);
    'outer: while summary.env_steps < steps {
        agent.act_into(&obs, &mut action);
        let out = env.step(&action, &mut next);
        agent.observe(Transition {
            obs: &obs,
            action: &action,
            reward: out.reward,
            next_obs: &next,
            terminated: out.terminated,
            truncated: out.truncated,
        });
        summary.env_steps += 1;
        ep_return += out.reward;
        ep_len += 1;
        let mut stop = false;
        for _ in 0..agent.config().gradient_steps {
            match agent.update() {
                Some(stats) => {
                    summary.updates += 1;
                    stop |= callback(TrainEvent::Update(&stats)).is_break();
                }
                None => break,
            }
        }
        if out.terminated || out.truncated {
            summary.episodes += 1;
            stop |= callback(TrainEvent::EpisodeEnd {
                episode: summary.episodes,
                episode_return: ep_return,
                length: ep_len,
                env_steps: agent.env_steps(),
            })
            .is_break();
            ep_return = 0.0;
            ep_len = 0;
            env.reset(&mut obs);
        } else {
            std::mem::swap(&mut obs, &mut next);
        }
        if stop {
            break 'outer;
        }
    }
    summary
}

/// Mean undiscounted return of the deterministic policy over `episodes` episodes, each cut at
/// `max_steps` steps.
pub fn evaluate<E: Environment>(
    agent: &mut Agent,
    env: &mut E,
    episodes: usize,
    max_steps: usize,
) -> f32 {
    let n = env.obs_dim();
    let (mut obs, mut next) = (vec![0.0; n], vec![0.0; n]);
    let mut action = HybridAction::zeros(agent.action_space());
    let mut total = 0.0f64;
    for _ in 0..episodes {
        env.reset(&mut obs);
        for _ in 0..max_steps {
            agent.act_deterministic_into(&obs, &mut action);
            let out = env.step(&action, &mut next);
            total += f64::from(out.reward);
            if out.terminated || out.truncated {
                break;
            }
            std::mem::swap(&mut obs, &mut next);
        }
    }
    (total / episodes.max(1) as f64) as f32
}
