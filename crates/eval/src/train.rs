//! Training PASAC on the lane-change environment (Algorithm 1 with Table 2's hyperparameters):
//! the loop, its CSV log and its checkpoints.

use std::fs::File;
use std::path::{Path, PathBuf};

use pasac::{Agent, Bound, Device, HybridAction, HybridActionSpace, PasacConfig, Transition};
use serde::{Deserialize, Serialize};

use crate::env::{Action, EnvConfig, LaneChangeEnv, OBS_DIM};
use crate::error::{EvalError, Result, invalid};
use crate::record::TrainLogRow;

/// Everything a training run needs; saved as `train_config.json` beside its checkpoints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Environment steps (paper: 300,000).
    pub steps: u64,
    /// The one seed of the run (agent and training episodes).
    pub seed: u64,
    /// A checkpoint every this many steps (0: only the final one).
    pub checkpoint_every: u64,
    /// The environment (training density 0.11 veh/s).
    pub env: EnvConfig,
    /// PASAC's hyperparameters (Table 2 defaults; learned alpha was tried and collapsed at 300k
    /// steps, see RESULTS.md, "Training choices").
    pub pasac: PasacConfig,
    /// Let the learner bootstrap through the road end (store it as a truncation), although the
    /// environment reports it as the end of the episode. Default `true`: the road end only closes
    /// the window the simulation observes, and the observation holds no position to predict it
    /// from (RESULTS.md, "Readings only the learner feels"). `false` stores it as terminal, the
    /// first sessions' reading, under which the Table 2 runs without the safety checks learned to
    /// speed (every reward is negative, so a terminal road end rewards reaching it sooner).
    pub bootstrap_at_road_end: bool,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            steps: 300_000,
            seed: 1,
            checkpoint_every: 50_000,
            env: EnvConfig::default(),
            pasac: PasacConfig::default(),
            bootstrap_at_road_end: true,
        }
    }
}

/// The paper's hybrid action space: `{keep, change}` with one shared acceleration in
/// `[a_min, a_max]`.
pub fn action_space(env: &EnvConfig) -> Result<HybridActionSpace> {
    let b = Bound::new(env.sim.ego.a_min as f32, env.sim.ego.a_max as f32);
    HybridActionSpace::new(2, vec![b], Vec::new())
        .map_err(|e| invalid("action space", e.to_string()))
}

/// The seed of training episode `k` of a run seeded `seed` (below 2^40, apart from evaluation).
pub fn training_episode_seed(seed: u64, k: u64) -> u64 {
    (seed.wrapping_mul(1_000_003).wrapping_add(k)) & ((1u64 << 40) - 1)
}

/// Progress reported after every finished episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Environment steps so far.
    pub step: u64,
    /// The finished episode's log row.
    pub row: TrainLogRow,
}

/// What a run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainOutcome {
    /// The final checkpoint.
    pub checkpoint: PathBuf,
    /// The CSV log.
    pub log: PathBuf,
    /// Episodes finished.
    pub episodes: u64,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> EvalError + '_ {
    move |source| EvalError::Io {
        path: path.display().to_string(),
        source,
    }
}

#[derive(Default)]
struct Means {
    n: u32,
    q: f64,
    v: f64,
    pi: f64,
    ent: f64,
    qm: f64,
}

/// Trains a fresh agent for `cfg.steps` steps, writing `train_log.csv`, `train_config.json`,
/// periodic `checkpoint_<step>.pasac` and `final.pasac` into `out`. `on_step` is called after
/// every environment step with the step count (for a progress bar), `on_episode` after every
/// finished episode.
pub fn train(
    cfg: &TrainConfig,
    out: &Path,
    mut on_step: impl FnMut(u64),
    mut on_episode: impl FnMut(Progress),
) -> Result<TrainOutcome> {
    cfg.env.validate()?;
    std::fs::create_dir_all(out).map_err(io(out))?;
    let cfg_path = out.join("train_config.json");
    let json = serde_json::to_string_pretty(cfg).map_err(|e| invalid("config", e.to_string()))?;
    std::fs::write(&cfg_path, json).map_err(io(&cfg_path))?;
    #[allow(deprecated)]
    let device = Device::ndarray();
    let mut agent = Agent::new(
        cfg.pasac.clone(),
        OBS_DIM,
        action_space(&cfg.env)?,
        device,
        cfg.seed,
    )?;
    let log_path = out.join("train_log.csv");
    let mut log = csv::Writer::from_writer(File::create(&log_path).map_err(io(&log_path))?);
    let mut env = LaneChangeEnv::new(cfg.env, training_episode_seed(cfg.seed, 0))?;
    let scale = cfg.env.obs;
    let mut episode = 0u64;
    let mut obs = env
        .reset(training_episode_seed(cfg.seed, episode))?
        .normalized(&scale);
    let mut action = HybridAction::zeros(agent.action_space());
    let (mut ep_reward, mut ep_steps, mut means) = (0.0f64, 0u64, Means::default());
    for step in 1..=cfg.steps {
        agent.act_into(&obs, &mut action);
        let s = env.step(Action {
            accel: f64::from(action.continuous[0]),
            change_lane: action.discrete == 1,
        })?;
        let next = s.obs.normalized(&scale);
        let road_end = cfg.bootstrap_at_road_end
            && matches!(s.info.status, traffic_sim::EpisodeStatus::ReachedEnd);
        agent.observe(Transition {
            obs: &obs,
            action: &action,
            reward: s.reward as f32,
            next_obs: &next,
            terminated: s.terminated && !road_end,
            truncated: s.truncated || road_end,
        });
        for _ in 0..agent.config().gradient_steps {
            let Some(u) = agent.update() else { break };
            means.n += 1;
            means.q += f64::from(u.q_loss);
            means.v += f64::from(u.v_loss);
            means.pi += f64::from(u.actor_loss);
            means.ent += f64::from(u.entropy);
            means.qm += f64::from(0.5 * (u.q1_mean + u.q2_mean));
        }
        ep_reward += s.reward;
        ep_steps += 1;
        obs = next;
        on_step(step);
        if s.terminated || s.truncated {
            episode += 1;
            let n = f64::from(means.n.max(1));
            let row = TrainLogRow {
                step,
                episode,
                episode_reward: ep_reward,
                episode_steps: ep_steps,
                q_loss: means.q / n,
                v_loss: means.v / n,
                policy_loss: means.pi / n,
                entropy: means.ent / n,
                q_mean: means.qm / n,
                collided: matches!(s.info.status, traffic_sim::EpisodeStatus::Collision(_)),
            };
            log.serialize(row)
                .map_err(|e| invalid("train log", e.to_string()))?;
            log.flush().map_err(io(&log_path))?;
            on_episode(Progress { step, row });
            (ep_reward, ep_steps, means) = (0.0, 0, Means::default());
            obs = env
                .reset(training_episode_seed(cfg.seed, episode))?
                .normalized(&scale);
        }
        if cfg.checkpoint_every > 0 && step % cfg.checkpoint_every == 0 && step < cfg.steps {
            agent.save(out.join(format!("checkpoint_{step}.pasac")))?;
        }
    }
    let checkpoint = out.join("final.pasac");
    agent.save(&checkpoint)?;
    Ok(TrainOutcome {
        checkpoint,
        log: log_path,
        episodes: episode,
    })
}

/// Reads a training log written by [`train`].
pub fn read_log(path: &Path) -> Result<Vec<TrainLogRow>> {
    let mut rdr = csv::Reader::from_path(path)
        .map_err(|e| invalid("train log", format!("{}: {e}", path.display())))?;
    rdr.deserialize()
        .map(|r| r.map_err(|e| invalid("train log", format!("{}: {e}", path.display()))))
        .collect()
}
