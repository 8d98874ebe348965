//! An environment interface and a training loop with callbacks, for environments that fit it.
//! The agent's own [`act`](crate::Agent::act) / [`observe`](crate::Agent::observe) /
//! [`update`](crate::Agent::update) steps remain available for loops that do not.

use std::ops::ControlFlow;

use crate::agent::{Agent, UpdateStats};
use crate::error::DataError;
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
///
/// Seeding follows Gymnasium: `reset(Some(seed), ..)` starts the episode that seed names,
/// `reset(None, ..)` continues the environment's own random stream. Both calls can fail with
/// the environment's own error type, which [`train`] and
/// [`evaluate`] hand back in [`TrainError::Env`] with the step it happened at.
pub trait Environment {
    /// What a reset or a step can fail with.
    type Error: std::error::Error + 'static;
    /// Observation width.
    fn obs_dim(&self) -> usize;
    /// Starts an episode, writing its first observation into `obs` (`obs_dim` long).
    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), Self::Error>;
    /// Applies `action`, writing the next observation into `next_obs`.
    fn step(
        &mut self,
        action: &HybridAction,
        next_obs: &mut [f32],
    ) -> Result<StepOutcome, Self::Error>;
}

/// Progress reported to the [`train`] callback.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrainEvent<'a> {
    /// A gradient step was taken.
    Update(&'a UpdateStats),
    /// An episode finished (terminated or truncated); reported before the next one starts.
    EpisodeEnd {
        /// Episodes finished so far, this one included.
        episode: u64,
        /// Undiscounted return of the episode.
        episode_return: f32,
        /// Steps in the episode.
        length: u64,
        /// The agent's environment steps so far.
        env_steps: u64,
        /// The last step's outcome.
        last: StepOutcome,
    },
    /// An environment step and its updates are done (and, at an episode end, the next episode
    /// has started): the point for periodic checkpoints or evaluation.
    StepEnd {
        /// Environment steps taken in this call so far.
        step: u64,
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

/// Why [`train`] or [`evaluate`] stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum TrainError<E: std::error::Error + 'static> {
    /// [`train_shared`] was given no agent.
    #[error("training needs at least one agent")]
    NoAgents,
    /// The environment's observation width is not the agent's.
    #[error("the environment's observations are {env} wide, the agent's {agent}")]
    ObsDim {
        /// The environment's width.
        env: usize,
        /// The agent's width.
        agent: usize,
    },
    /// The agent rejected what the environment produced (a wrong width, a non-finite
    /// observation or reward) or its own update diverged (a non-finite loss).
    #[error("agent at environment step {step}: {source}")]
    Agent {
        /// Environment steps taken in this call before the failure.
        step: u64,
        /// What was wrong.
        #[source]
        source: DataError,
    },
    /// [`evaluate`] was asked for zero episodes (a mean over none is not a number).
    #[error("evaluation needs at least one episode")]
    NoEpisodes,
    /// The environment failed.
    #[error("environment step {step}: {source}")]
    Env {
        /// Environment steps taken in this call before the failure.
        step: u64,
        /// The environment's error.
        #[source]
        source: E,
    },
}

/// Runs `steps` environment steps of Algorithm 1: act (stochastic policy, uniform during the
/// warm-up), step, observe, then [`gradient_steps`](crate::PasacConfig::gradient_steps) updates
/// once the agent is [`ready`](Agent::ready). Episode `k` (from 0) starts with
/// `reset(episode_seed(k))`; episodes restart on termination or truncation.
///
/// The callback sees the agent (to save or evaluate it) with every update, episode end and step
/// end; returning `ControlFlow::Break(b)` stops early and hands `b` back in
/// [`TrainOutcome::stopped`].
pub fn train<E: Environment, B>(
    agent: &mut Agent,
    env: &mut E,
    steps: u64,
    episode_seed: impl FnMut(u64) -> Option<u64>,
    mut callback: impl FnMut(&mut Agent, TrainEvent<'_>) -> ControlFlow<B>,
) -> Result<TrainOutcome<B>, TrainError<E::Error>> {
    train_shared(
        std::slice::from_mut(agent),
        env,
        steps,
        episode_seed,
        |agents, event| callback(&mut agents[0], event),
    )
}

/// [`train`] for several agents on one stream of experience: agent `k % agents.len()` acts in
/// episode `k` (as Bootstrapped DQN's heads take turns by episode), every agent stores every
/// transition and takes its own updates after every step, in order. So `steps` environment
/// steps train them all, each with its own initialisation, minibatches and exploration on its
/// own episodes. One agent is [`train`]. The callback sees all of them; an
/// [`Update`](TrainEvent::Update) event is reported for each agent's update, and
/// [`EpisodeEnd`](TrainEvent::EpisodeEnd)'s `env_steps` is the first agent's.
///
/// # Errors
/// [`TrainError::NoAgents`] for an empty slice, [`TrainError::ObsDim`] when an agent's width
/// is not the environment's; then the agents' and the environment's errors as they happen.
pub fn train_shared<E: Environment, B>(
    agents: &mut [Agent],
    env: &mut E,
    steps: u64,
    mut episode_seed: impl FnMut(u64) -> Option<u64>,
    mut callback: impl FnMut(&mut [Agent], TrainEvent<'_>) -> ControlFlow<B>,
) -> Result<TrainOutcome<B>, TrainError<E::Error>> {
    let n = env.obs_dim();
    let Some(first) = agents.first() else {
        return Err(TrainError::NoAgents);
    };
    if let Some(a) = agents.iter().find(|a| a.obs_dim() != n) {
        return Err(TrainError::ObsDim {
            env: n,
            agent: a.obs_dim(),
        });
    }
    let (mut obs, mut next) = (vec![0.0; n], vec![0.0; n]);
    let mut action = HybridAction::zeros(first.action_space());
    let mut summary = TrainSummary::default();
    let (mut ep_return, mut ep_len) = (0.0f32, 0u64);
    let env_err = |step: u64| move |source| TrainError::Env { step, source };
    let agent_err = |step: u64| move |source| TrainError::Agent { step, source };
    env.reset(episode_seed(0), &mut obs).map_err(env_err(0))?;
    while summary.env_steps < steps {
        let actor = (summary.episodes % agents.len() as u64) as usize;
        agents[actor]
            .act_into(&obs, &mut action)
            .map_err(agent_err(summary.env_steps))?;
        let out = env
            .step(&action, &mut next)
            .map_err(env_err(summary.env_steps))?;
        for agent in agents.iter_mut() {
            agent
                .observe(Transition {
                    obs: &obs,
                    action: &action,
                    reward: out.reward,
                    next_obs: &next,
                    terminated: out.terminated,
                    truncated: out.truncated,
                })
                .map_err(agent_err(summary.env_steps))?;
        }
        summary.env_steps += 1;
        ep_return += out.reward;
        ep_len += 1;
        let mut stop = None;
        for k in 0..agents.len() {
            for _ in 0..agents[k].config().gradient_steps {
                match agents[k].update().map_err(agent_err(summary.env_steps))? {
                    Some(stats) => {
                        summary.updates += 1;
                        if let ControlFlow::Break(b) = callback(agents, TrainEvent::Update(&stats))
                        {
                            stop = stop.or(Some(b));
                        }
                    }
                    None => break,
                }
            }
        }
        if out.terminated || out.truncated {
            summary.episodes += 1;
            let event = TrainEvent::EpisodeEnd {
                episode: summary.episodes,
                episode_return: ep_return,
                length: ep_len,
                env_steps: agents[0].env_steps(),
                last: out,
            };
            if let ControlFlow::Break(b) = callback(agents, event) {
                stop = stop.or(Some(b));
            }
            ep_return = 0.0;
            ep_len = 0;
            env.reset(episode_seed(summary.episodes), &mut obs)
                .map_err(env_err(summary.env_steps))?;
        } else {
            std::mem::swap(&mut obs, &mut next);
        }
        let step = summary.env_steps;
        if let ControlFlow::Break(b) = callback(agents, TrainEvent::StepEnd { step }) {
            stop = stop.or(Some(b));
        }
        if stop.is_some() {
            return Ok(TrainOutcome {
                summary,
                stopped: stop,
            });
        }
    }
    Ok(TrainOutcome {
        summary,
        stopped: None,
    })
}

/// What [`train`] did: its totals, and the callback's break value if it stopped early.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainOutcome<B> {
    /// Steps, updates and episodes.
    pub summary: TrainSummary,
    /// `Some(b)` when the callback returned `ControlFlow::Break(b)`.
    pub stopped: Option<B>,
}

/// Mean undiscounted return of the deterministic policy over `episodes` episodes, each cut at
/// `max_steps` steps; episode `k` starts with `reset(episode_seed(k))`.
pub fn evaluate<E: Environment>(
    agent: &mut Agent,
    env: &mut E,
    episodes: usize,
    max_steps: usize,
    mut episode_seed: impl FnMut(u64) -> Option<u64>,
) -> Result<f32, TrainError<E::Error>> {
    let n = env.obs_dim();
    if n != agent.obs_dim() {
        return Err(TrainError::ObsDim {
            env: n,
            agent: agent.obs_dim(),
        });
    }
    if episodes == 0 {
        return Err(TrainError::NoEpisodes);
    }
    let (mut obs, mut next) = (vec![0.0; n], vec![0.0; n]);
    let mut action = HybridAction::zeros(agent.action_space());
    let mut total = 0.0f64;
    let mut step = 0u64;
    for k in 0..episodes {
        env.reset(episode_seed(k as u64), &mut obs)
            .map_err(|source| TrainError::Env { step, source })?;
        for _ in 0..max_steps {
            agent
                .act_deterministic_into(&obs, &mut action)
                .map_err(|source| TrainError::Agent { step, source })?;
            let out = env
                .step(&action, &mut next)
                .map_err(|source| TrainError::Env { step, source })?;
            step += 1;
            total += f64::from(out.reward);
            if out.terminated || out.truncated {
                break;
            }
            std::mem::swap(&mut obs, &mut next);
        }
    }
    Ok((total / episodes as f64) as f32)
}
