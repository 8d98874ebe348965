//! What a lane-change training state carries besides the agent, the checks a resumed run makes
//! before it goes on, and the checks every run makes before it starts.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::TrainConfig;
use super::run::StateOptions;
use crate::error::{EvalError, Result, invalid};

/// The trainer's part of a lane-change training state ([`pasac::state::TrainingState::extra`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RunState {
    /// The run's config when the state was written.
    pub config: TrainConfig,
    /// Episodes finished: the next one is [`super::training_episode_seed`]`(seed, episodes)`.
    pub episodes: u64,
    /// `train_log.csv` as it stood (header and rows).
    pub log: String,
    /// The run's interval of training states (kept by a resume that names none).
    #[serde(default = "default_state_every")]
    pub state_every: u64,
}

fn default_state_every() -> u64 {
    super::run::DEFAULT_STATE_EVERY
}

impl RunState {
    pub(crate) fn to_bytes(&self) -> Vec<u8> {
        // A config and a log always serialise.
        serde_json::to_vec(self).unwrap_or_default()
    }

    pub(crate) fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self> {
        serde_json::from_slice(bytes).map_err(|e| {
            invalid(
                "training state",
                format!("{}: not a lane-change training state: {e}", path.display()),
            )
        })
    }
}

/// The fields where `a` and `b` differ, as `path: a vs b` (nested fields joined by dots).
fn differences(a: &serde_json::Value, b: &serde_json::Value, at: &str, out: &mut Vec<String>) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let here = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                match (x.get(k), y.get(k)) {
                    (Some(p), Some(q)) => differences(p, q, &here, out),
                    (p, q) => out.push(format!(
                        "{here}: {} vs {}",
                        p.map_or("absent".into(), Value::to_string),
                        q.map_or("absent".into(), Value::to_string)
                    )),
                }
            }
        }
        _ if a != b => out.push(format!("{at}: {a} vs {b}")),
        _ => {}
    }
}

/// The fields of two configs that differ, `steps` aside, as `field: first vs second`.
pub fn config_differences(first: &TrainConfig, second: &TrainConfig) -> Vec<String> {
    let value = |c: &TrainConfig| {
        let mut c = c.clone();
        c.steps = 0;
        serde_json::to_value(c).unwrap_or_default()
    };
    let mut out = Vec::new();
    differences(&value(first), &value(second), "", &mut out);
    out
}

/// Errs unless the state's config `stored` is the run's `cfg` with at least as many steps.
pub(crate) fn check_resumable(stored: &TrainConfig, cfg: &TrainConfig, state: &Path) -> Result<()> {
    let diff = config_differences(stored, cfg);
    if !diff.is_empty() {
        return Err(invalid(
            "resume",
            format!(
                "{} was written by another config (state vs run): {}",
                state.display(),
                diff.join("; ")
            ),
        ));
    }
    if cfg.steps < stored.steps {
        return Err(invalid(
            "resume",
            format!(
                "{} steps is fewer than the {} the run was started with (a resume may only extend it)",
                cfg.steps, stored.steps
            ),
        ));
    }
    Ok(())
}

/// The config to resume the run in `dir` with: its `train_config.json`, the seed and config
/// given (if any) checked against it, and `steps` (if given) as the new total.
///
/// # Errors
/// [`EvalError::Invalid`] naming the difference when `seed` or `given` differ from the run's,
/// or `steps` is below the run's total; [`EvalError::Io`] / `Invalid` when the folder holds no
/// readable `train_config.json`.
pub fn resume_config(
    dir: &Path,
    seed: Option<u64>,
    given: Option<&TrainConfig>,
    steps: Option<u64>,
) -> Result<TrainConfig> {
    let path = dir.join("train_config.json");
    let Some(mut stored) = super::trained_config(&path)? else {
        return Err(invalid(
            "resume",
            format!(
                "{} is missing: {} holds no run to resume",
                path.display(),
                dir.display()
            ),
        ));
    };
    if let Some(s) = seed
        && s != stored.seed
    {
        return Err(invalid(
            "resume",
            format!(
                "--seed {s} differs from the seed {} that {} was trained with",
                stored.seed,
                dir.display()
            ),
        ));
    }
    if let Some(g) = given {
        let mut g = g.clone();
        if let Some(s) = seed {
            g.seed = s;
        }
        let diff = config_differences(&stored, &g);
        if !diff.is_empty() {
            return Err(invalid(
                "resume",
                format!(
                    "the config given differs from {} ({} vs given): {}",
                    path.display(),
                    dir.display(),
                    diff.join("; ")
                ),
            ));
        }
    }
    if let Some(n) = steps {
        if n < stored.steps {
            return Err(invalid(
                "resume",
                format!(
                    "--steps {n} is fewer than the {} that {} was started with",
                    stored.steps,
                    dir.display()
                ),
            ));
        }
        stored.steps = n;
    }
    Ok(stored)
}

/// Bytes a training state of `agent` needs with `transitions` in its replay (an upper bound).
fn state_bytes(agent: &pasac::Agent, transitions: usize) -> Result<u64> {
    let checkpoint = agent.to_checkpoint_bytes()?.len() as u64;
    let per = 4 * (2 * agent.obs_dim() + agent.action_space().actor_output_dim()) as u64 + 10;
    // The header (streams, shape) and the log stay far below a megabyte.
    Ok(checkpoint + per * transitions as u64 + (1 << 20))
}

fn io_at(out: &Path) -> impl Fn(std::io::Error) -> EvalError + '_ {
    move |source| EvalError::Io {
        path: out.display().to_string(),
        source,
    }
}

/// Makes `out` and checks that a file can be written in it.
pub(crate) fn ensure_writable(out: &Path) -> Result<()> {
    let io = io_at(out);
    std::fs::create_dir_all(out).map_err(&io)?;
    let probe = out.join(format!(".write-check.{}", std::process::id()));
    std::fs::write(&probe, b"lanechange").map_err(&io)?;
    std::fs::remove_file(&probe).map_err(&io)
}

/// Checks, before any training, that the disk under `out` has room for the run's first
/// training state.
pub(crate) fn preflight(
    out: &Path,
    cfg: &TrainConfig,
    opts: StateOptions,
    agent: &pasac::Agent,
) -> Result<()> {
    let io = io_at(out);
    // The first state comes at the first episode boundary after `every` steps (or at a
    // suspension, which is no later): the replay then holds at most `every` plus one episode.
    let max_episode = (cfg.env.scenario.time_limit / cfg.env.sim.dt)
        .ceil()
        .max(1.0) as u64;
    let horizon = match opts.every {
        Some(0) => cfg.steps,
        Some(n) => n,
        None => super::run::DEFAULT_STATE_EVERY,
    };
    let transitions = (agent.replay().len() as u64 + horizon + max_episode)
        .min(agent.config().buffer_size as u64) as usize;
    let need = state_bytes(agent, transitions)?;
    let available = fs4::available_space(out).map_err(io)?;
    if available < need {
        return Err(EvalError::NoSpace {
            path: out.display().to_string(),
            need,
            available,
        });
    }
    Ok(())
}
