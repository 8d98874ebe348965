//! The training loop: Algorithm 1 on [`PasacEnv`], its CSV log, its checkpoints and its
//! training states (a run that was stopped or killed continues bit for bit).

use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use pasac::state::StateDir;
use pasac::{Agent, Device, TrainEvent};

use super::resume::{RunState, check_resumable, ensure_writable, preflight};
use super::{PasacEnv, TrainConfig, learner_action_space, member_seed, training_episode_seed};
use crate::ensemble::EnsembleManifest;
use crate::env::{LaneChangeEnv, OBS_DIM};
use crate::error::{EvalError, Result, invalid};
use crate::record::TrainLogRow;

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
    /// The final checkpoint, or for an ensemble ([`TrainConfig::members`],
    /// [`TrainConfig::snapshots`]) its manifest `final.toml` (not written when the run was
    /// [suspended](Self::suspended)).
    pub checkpoint: PathBuf,
    /// The CSV log.
    pub log: PathBuf,
    /// Episodes finished.
    pub episodes: u64,
    /// The step at which `on_step` stopped the run ([`StepControl::Stop`]), if it did; the final
    /// checkpoint holds the agent as it stood then.
    pub stopped_at: Option<u64>,
    /// The training state written when `on_step` asked to suspend ([`StepControl::Suspend`]):
    /// no final checkpoint then; `train --resume` goes on from it.
    pub suspended: Option<PathBuf>,
    /// The step the run continued from, when it resumed from a training state.
    pub resumed_at: Option<u64>,
    /// Newer training states that could not be read back and were passed over, with why.
    pub skipped_states: Vec<String>,
}

/// What `on_step` asks of the run after a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StepControl {
    /// Go on.
    #[default]
    Continue,
    /// End the run after this step and write `final.pasac` as the agent stands.
    Stop,
    /// Go on to the end of the episode in progress (at most one episode), write a training
    /// state there and end without a final checkpoint: for a signal or a Ctrl-C, after which
    /// the run resumes bit for bit.
    Suspend,
}

/// How a run keeps training states ([`pasac::state`]) in its output folder. The default: the
/// default interval, no resume.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StateOptions {
    /// A state at the first episode boundary at or after every multiple of this many steps
    /// (0: none, except on [`StepControl::Suspend`]). `None` (the default): the interval the
    /// resumed run was started with, and [`DEFAULT_STATE_EVERY`] for a fresh run.
    pub every: Option<u64>,
    /// Continue from the newest intact state in the output folder; with none there, start at
    /// step 0. The folder's `train_config.json` must be the run's config (its `steps` may grow).
    pub resume: bool,
}

/// The interval of training states when none is given: 10,000 steps, about 13 s of training
/// under Table 2, against 4.4 ms to write a state (`benches/train_state.rs`).
pub const DEFAULT_STATE_EVERY: u64 = 10_000;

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
    ent_c: f64,
    ent_d: f64,
    std: f64,
    alpha: f64,
    alpha_d: f64,
    td: f64,
}

impl Means {
    fn add(&mut self, u: &pasac::UpdateStats, accel_half_range: f64) {
        self.n += 1;
        self.q += f64::from(u.q_loss);
        self.v += f64::from(u.v_loss);
        self.pi += f64::from(u.actor_loss);
        self.ent += f64::from(u.entropy);
        self.qm += f64::from(0.5 * (u.q1_mean + u.q2_mean));
        self.ent_c += f64::from(u.entropy_continuous);
        self.ent_d += f64::from(u.entropy_discrete);
        self.std += f64::from(u.continuous_std) * accel_half_range;
        self.alpha += f64::from(u.alpha);
        self.alpha_d += f64::from(u.alpha_discrete);
        self.td += f64::from(u.td_error_rms);
    }
}

/// The CSV log: rows are kept in memory as well as appended to the file, so that a training
/// state carries the log as it stood at its step and a resumed run rewrites exactly that.
struct Log {
    path: PathBuf,
    file: std::fs::File,
    csv: csv::Writer<Vec<u8>>,
    written: usize,
}

impl Log {
    /// A log holding `text` (the header and rows so far; empty for a fresh run).
    fn open(path: PathBuf, text: &[u8]) -> Result<Self> {
        pasac::state::write_atomic(&path, text)?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(io(&path))?;
        let csv = csv::WriterBuilder::new()
            .has_headers(text.is_empty())
            .from_writer(text.to_vec());
        Ok(Self {
            path,
            file,
            csv,
            written: text.len(),
        })
    }

    fn push(&mut self, row: TrainLogRow) -> Result<()> {
        self.csv
            .serialize(row)
            .map_err(|e| invalid("train log", e.to_string()))?;
        self.csv.flush().map_err(io(&self.path))?;
        let text = self.csv.get_ref();
        self.file
            .write_all(&text[self.written..])
            .and_then(|()| self.file.flush())
            .map_err(io(&self.path))?;
        self.written = text.len();
        Ok(())
    }

    fn text(&self) -> &[u8] {
        self.csv.get_ref()
    }
}

/// Saves the run's policy under the name `name`: `<name>.pasac` for one learner; for an
/// ensemble ([`TrainConfig::members`]) `member<k>/<name>.pasac` with the run's
/// `train_config.json` beside each (so each member loads as trained) and the manifest
/// `<name>.toml` over them. Returns the path to load.
fn save_policy(agents: &[Agent], cfg: &TrainConfig, out: &Path, name: &str) -> Result<PathBuf> {
    if let [agent] = agents {
        let path = out.join(format!("{name}.pasac"));
        agent.save(&path)?;
        return Ok(path);
    }
    let json = serde_json::to_string_pretty(cfg).map_err(|e| invalid("config", e.to_string()))?;
    let mut members = Vec::with_capacity(agents.len());
    for (k, agent) in agents.iter().enumerate() {
        let dir = PathBuf::from(format!("member{k}"));
        let abs = out.join(&dir);
        std::fs::create_dir_all(&abs).map_err(io(&abs))?;
        // Written with every save, so that a folder reused by another run holds this run's.
        pasac::state::write_atomic(&abs.join("train_config.json"), json.as_bytes())?;
        let file = dir.join(format!("{name}.pasac"));
        agent.save(out.join(&file))?;
        members.push(file);
    }
    let path = out.join(format!("{name}.toml"));
    EnsembleManifest {
        members,
        accel: cfg.ensemble_accel,
    }
    .write(&path)?;
    Ok(path)
}

/// Writes the snapshot ensemble's manifest `final.toml` ([`TrainConfig::snapshots`]) over
/// `final.pasac` and the checkpoints before it, for a run that ended at step `end`; `None` for
/// a run of one snapshot, or one stopped before its first checkpoint.
fn save_snapshots(cfg: &TrainConfig, out: &Path, end: u64) -> Result<Option<PathBuf>> {
    if cfg.snapshots <= 1 || cfg.checkpoint_every == 0 {
        return Ok(None);
    }
    // Checkpoints are written at the multiples below the run's end (the final one is the end).
    let last = (end.saturating_sub(1) / cfg.checkpoint_every) * cfg.checkpoint_every;
    let mut members: Vec<PathBuf> = (0..cfg.snapshots as u64 - 1)
        .map_while(|i| {
            let step = last.checked_sub(i * cfg.checkpoint_every)?;
            (step > 0).then(|| PathBuf::from(format!("checkpoint_{step}.pasac")))
        })
        .collect();
    if members.is_empty() {
        return Ok(None);
    }
    for file in &members {
        let path = out.join(file);
        if !path.is_file() {
            return Err(invalid(
                "snapshots",
                format!("{} is missing: the manifest cannot list it", path.display()),
            ));
        }
    }
    members.reverse();
    members.push(PathBuf::from("final.pasac"));
    let path = out.join("final.toml");
    EnsembleManifest {
        members,
        accel: cfg.ensemble_accel,
    }
    .write(&path)?;
    Ok(Some(path))
}

/// Trains a fresh agent for `cfg.steps` steps, writing `train_log.csv`, `train_config.json`,
/// periodic `checkpoint_<step>.pasac` and `final.pasac` into `out`, and a training state every
/// 10,000 steps ([`StateOptions::default`]). `on_step` is called after every environment step
/// with the step count (for a progress bar), `on_episode` after every finished episode. Episode
/// `k` of the run has seed [`training_episode_seed`]`(cfg.seed, k)`.
pub fn train(
    cfg: &TrainConfig,
    out: &Path,
    mut on_step: impl FnMut(u64),
    on_episode: impl FnMut(Progress),
) -> Result<TrainOutcome> {
    train_with(
        cfg,
        out,
        StateOptions::default(),
        |step| {
            on_step(step);
            StepControl::Continue
        },
        on_episode,
    )
}

/// [`train`] with a stop: when `on_step` breaks, the run ends after that step and writes
/// `final.pasac` as the agent stands ([`TrainOutcome::stopped_at`]).
pub fn train_until(
    cfg: &TrainConfig,
    out: &Path,
    mut on_step: impl FnMut(u64) -> ControlFlow<()>,
    on_episode: impl FnMut(Progress),
) -> Result<TrainOutcome> {
    train_with(
        cfg,
        out,
        StateOptions::default(),
        |step| match on_step(step) {
            ControlFlow::Continue(()) => StepControl::Continue,
            ControlFlow::Break(()) => StepControl::Stop,
        },
        on_episode,
    )
}

/// What a run starts from: fresh agents at step 0 (one for each of [`TrainConfig::members`]), or
/// a training state (one agent).
struct Start {
    agents: Vec<Agent>,
    /// The interval of training states.
    every: u64,
    step: u64,
    episodes: u64,
    log: Vec<u8>,
    resumed_at: Option<u64>,
    skipped: Vec<String>,
}

fn start(cfg: &TrainConfig, opts: StateOptions, states: &StateDir) -> Result<Start> {
    #[allow(deprecated)]
    let device = Device::ndarray();
    let loaded = if opts.resume {
        // A run killed while writing a state left its temporary file behind.
        states.remove_temporaries()?;
        states.load_latest(device.clone())?
    } else {
        states.clear()?;
        None
    };
    let Some(loaded) = loaded else {
        let space = learner_action_space(&cfg.env, &cfg.action)?;
        let agents = (0..cfg.members)
            .map(|k| {
                Agent::new(
                    cfg.pasac.clone(),
                    OBS_DIM,
                    space.clone(),
                    device.clone(),
                    member_seed(cfg.seed, k),
                )
            })
            .collect::<std::result::Result<Vec<_>, _>>()?;
        // A training state holds one learner: an ensemble's run keeps none.
        let every = if cfg.members > 1 {
            0
        } else {
            opts.every.unwrap_or(DEFAULT_STATE_EVERY)
        };
        return Ok(Start {
            agents,
            every,
            step: 0,
            episodes: 0,
            log: Vec::new(),
            resumed_at: None,
            skipped: Vec::new(),
        });
    };
    let skipped = loaded
        .skipped
        .iter()
        .map(|(p, e)| format!("{}: {e}", p.display()))
        .collect();
    let run: RunState = RunState::from_bytes(&loaded.state.extra, &loaded.path)?;
    check_resumable(&run.config, cfg, &loaded.path)?;
    let step = loaded.state.agent.env_steps();
    if step != loaded.step || step > cfg.steps {
        return Err(invalid(
            "training state",
            format!(
                "{} holds step {step}, which does not fit its name or the run's {} steps",
                loaded.path.display(),
                cfg.steps
            ),
        ));
    }
    Ok(Start {
        agents: vec![loaded.state.agent],
        every: opts.every.unwrap_or(run.state_every),
        step,
        episodes: run.episodes,
        log: run.log.into_bytes(),
        resumed_at: Some(step),
        skipped,
    })
}

/// The training loop with its states: [`train`] with [`StateOptions`] and an `on_step` that can
/// go on, stop, or suspend at the episode's end ([`StepControl`]). [`TrainRun::prepare`] then
/// [`TrainRun::run`].
pub fn train_with(
    cfg: &TrainConfig,
    out: &Path,
    opts: StateOptions,
    on_step: impl FnMut(u64) -> StepControl,
    on_episode: impl FnMut(Progress),
) -> Result<TrainOutcome> {
    TrainRun::prepare(cfg, out, opts)?.run(on_step, on_episode)
}

/// A run ready to train: its config checked, its output folder checked, and its start (a fresh
/// agent, or the newest intact training state when resuming) read.
///
/// States are written at episode boundaries (the next episode's seed is all the environment
/// needs then), so a resumed run, killed however and wherever, ends with the same
/// `final.pasac`, `train_log.csv` and checkpoints, byte for byte, as a run never stopped.
pub struct TrainRun {
    cfg: TrainConfig,
    out: PathBuf,
    states: StateDir,
    start: Start,
}

impl TrainRun {
    /// Checks `cfg`, reads the start, checks that `out` is writable and has room for the first
    /// training state, and writes `train_config.json`: every error comes before any training.
    ///
    /// # Errors
    /// [`EvalError::Invalid`] for a config that does not validate or a state written by another
    /// config or seed, [`EvalError::Checkpoint`] for a state that cannot be read (another
    /// version, or every state damaged), [`EvalError::Io`] for a folder that cannot be written,
    /// [`EvalError::NoSpace`] for a disk too full for the first state.
    pub fn prepare(cfg: &TrainConfig, out: &Path, opts: StateOptions) -> Result<Self> {
        cfg.validate()?;
        if cfg.members > 1 && (opts.resume || opts.every.is_some_and(|e| e > 0)) {
            return Err(invalid(
                "members",
                format!(
                    "{} learners: a training state holds one, so this run can neither keep \
                     states nor resume (state_every 0, no resume)",
                    cfg.members
                ),
            ));
        }
        ensure_writable(out)?;
        let states = StateDir::new(out);
        let start = start(cfg, opts, &states)?;
        preflight(out, cfg, opts, &start.agents[0])?;
        let cfg_path = out.join("train_config.json");
        let json =
            serde_json::to_string_pretty(cfg).map_err(|e| invalid("config", e.to_string()))?;
        pasac::state::write_atomic(&cfg_path, json.as_bytes())?;
        Ok(Self {
            cfg: cfg.clone(),
            out: out.to_path_buf(),
            states,
            start,
        })
    }

    /// The step the run goes on from, when it resumes from a training state.
    pub fn resumed_at(&self) -> Option<u64> {
        self.start.resumed_at
    }

    /// Newer training states that could not be read back and were passed over, with why.
    pub fn skipped_states(&self) -> &[String] {
        &self.start.skipped
    }

    /// Trains to `cfg.steps`: `on_step` after every environment step, `on_episode` after every
    /// finished episode.
    ///
    /// # Errors
    /// The environment's, the agent's and the files' errors, as they happen.
    pub fn run(
        self,
        mut on_step: impl FnMut(u64) -> StepControl,
        mut on_episode: impl FnMut(Progress),
    ) -> Result<TrainOutcome> {
        let Self {
            cfg,
            out,
            states,
            start,
        } = self;
        let (cfg, out) = (&cfg, out.as_path());
        let Start {
            mut agents,
            every,
            step: step0,
            episodes: episodes0,
            log,
            resumed_at,
            skipped,
        } = start;
        let log_path = out.join("train_log.csv");
        let mut log = Log::open(log_path.clone(), &log)?;
        let env = LaneChangeEnv::new(cfg.env, training_episode_seed(cfg.seed, 0))?;
        let mut env = PasacEnv::new(env, cfg.bootstrap_at_road_end)
            .with_reward_scale(cfg.reward_scale)
            .with_action_reading(cfg.action)
            .with_change_hold(cfg.change_hold_s)
            .with_decision_steps(cfg.decision_steps)
            .with_potential(cfg.potential())
            .with_cap_excess_cost(cfg.cap_excess_cost)
            .with_densities(&cfg.densities)?;
        let finished = env.finished.clone();
        let mut means = Means::default();
        let accel_half_range = 0.5 * (cfg.env.sim.ego.a_max - cfg.env.sim.ego.a_min);
        let mut episodes = episodes0;
        let mut last_step = step0;
        let next_due = |step: u64| (every > 0).then(|| (step / every + 1) * every);
        let mut state_due = next_due(step0);
        let mut boundary = false;
        let mut suspend = false;
        let mut suspended = None;
        let mut stopped = false;
        let ensemble = agents.len() > 1;
        let result = pasac::train_shared(
            &mut agents,
            &mut env,
            cfg.steps - step0,
            |k| Some(training_episode_seed(cfg.seed, episodes0 + k)),
            |agents, event| -> ControlFlow<Option<EvalError>> {
                match event {
                    TrainEvent::Update(u) => means.add(u, accel_half_range),
                    TrainEvent::EpisodeEnd { env_steps, .. } => {
                        episodes += 1;
                        boundary = true;
                        let ep = finished.get();
                        let n = f64::from(means.n.max(1));
                        let row = TrainLogRow {
                            step: env_steps,
                            episode: episodes,
                            episode_reward: ep.reward,
                            episode_steps: ep.steps,
                            q_loss: means.q / n,
                            v_loss: means.v / n,
                            policy_loss: means.pi / n,
                            entropy: means.ent / n,
                            q_mean: means.qm / n,
                            collided: ep.collided,
                            entropy_accel: means.ent_c / n,
                            entropy_lane: means.ent_d / n,
                            accel_std: means.std / n,
                            alpha: means.alpha / n,
                            alpha_lane: means.alpha_d / n,
                            td_error_rms: means.td / n,
                        };
                        if let Err(e) = log.push(row) {
                            return ControlFlow::Break(Some(e));
                        }
                        on_episode(Progress {
                            step: env_steps,
                            row,
                        });
                        means = Means::default();
                    }
                    TrainEvent::StepEnd { step } => {
                        let step = step0 + step;
                        last_step = step;
                        if cfg.checkpoint_every > 0
                            && step % cfg.checkpoint_every == 0
                            && step < cfg.steps
                            && let Err(e) =
                                save_policy(agents, cfg, out, &format!("checkpoint_{step}"))
                        {
                            return ControlFlow::Break(Some(e));
                        }
                        match on_step(step) {
                            StepControl::Continue => {}
                            StepControl::Stop => {
                                stopped = true;
                                return ControlFlow::Break(None);
                            }
                            // Without a state to write, an ensemble's run ends as stopped.
                            StepControl::Suspend if ensemble => {
                                stopped = true;
                                return ControlFlow::Break(None);
                            }
                            StepControl::Suspend => suspend = true,
                        }
                        let at_boundary = std::mem::take(&mut boundary);
                        let due = state_due.is_some_and(|d| step >= d);
                        if at_boundary && (due || suspend) && step < cfg.steps {
                            let run = RunState {
                                config: cfg.clone(),
                                state_every: every,
                                episodes,
                                log: String::from_utf8_lossy(log.text()).into_owned(),
                            };
                            match states.write(step, &agents[0], &run.to_bytes()) {
                                Ok(path) => {
                                    state_due = next_due(step);
                                    if suspend {
                                        suspended = Some(path);
                                        return ControlFlow::Break(None);
                                    }
                                }
                                Err(e) => return ControlFlow::Break(Some(e.into())),
                            }
                        }
                    }
                }
                ControlFlow::Continue(())
            },
        );
        let outcome = result.map_err(|e| match e {
            pasac::TrainError::Env { source, .. } => source,
            other => invalid("training", other.to_string()),
        })?;
        if let Some(Some(e)) = outcome.stopped {
            return Err(e);
        }
        let checkpoint = if suspended.is_none() {
            let end = if stopped { last_step } else { cfg.steps };
            let policy = save_policy(&agents, cfg, out, "final")?;
            match save_snapshots(cfg, out, end)? {
                Some(manifest) => manifest,
                None => {
                    // A folder reused from an ensemble's run keeps its manifest, which readers
                    // of the folder (`final.toml` first) would take for this run's policy.
                    let stale = out.join("final.toml");
                    if agents.len() == 1 && stale.is_file() {
                        std::fs::remove_file(&stale).map_err(io(&stale))?;
                    }
                    policy
                }
            }
        } else {
            out.join("final.pasac")
        };
        Ok(TrainOutcome {
            checkpoint,
            log: log_path,
            episodes,
            stopped_at: stopped.then_some(last_step),
            suspended,
            resumed_at,
            skipped_states: skipped,
        })
    }
}
