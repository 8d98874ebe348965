//! PASAC on the field's hybrid-action benchmarks, Platform and Hard Move, with the published
//! protocol: train, evaluate greedily along the way and on 100 test episodes at the end, every
//! seed reported, no seed selection.
//!
//! ```text
//! cargo run --release --example hybrid_bench -- --env platform --seeds 5
//! cargo run --release --example hybrid_bench -- --env hard-move --actuators 8 --seeds 3
//! cargo run --release --example hybrid_bench -- --replay crates/hybrid-envs/tests/data/platform_reference.json
//! ```
//!
//! A run writes `results.json` (config, every seed's curve and test result, the mean over seeds
//! with a t-interval, the published numbers), `table.md` and `learning_curve.png` into `--out`
//! (default `results/hybrid/<env>`), and its wall times into `timings.json`. `--config` takes a
//! TOML [`BenchConfig`] (default: the setting's best measured config, per n for Hard Move).
//! `--replay FILE` replays a recording in the reference format through the port and prints, last,
//! `max_abs_error=<value> steps=<count>`; it exits 1 above the benchmark's tolerance or on any
//! mismatch of sub-steps, terminal or success flags.

mod plot;
mod published;
mod resume;

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, ValueEnum};
use lanechange::eval::metrics::t_quantile;
use lanechange::hybrid_envs::pasac_adapter::{
    HardMoveEnv, PlatformEnv, hard_move_space, platform_space,
};
use lanechange::hybrid_envs::reference::{ReferenceFile, replay};
use lanechange::pasac::{
    self, Agent, Device, Environment, HybridAction, HybridActionSpace, PasacConfig, TrainEvent,
    UpdateStats,
};
use serde::{Deserialize, Serialize};

/// The benchmarks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
enum Bench {
    Platform,
    HardMove,
}

#[derive(Parser)]
#[command(about = "PASAC on Platform and Hard Move, with the published protocol")]
struct Args {
    /// The benchmark.
    #[arg(long, value_enum)]
    env: Option<Bench>,
    /// Hard Move's number of actuators (2^n discrete actions).
    #[arg(long, default_value_t = 4)]
    actuators: usize,
    /// Number of training seeds (F..F+S-1, F from --first-seed).
    #[arg(long, default_value_t = 3)]
    seeds: u64,
    /// The first training seed F, for fresh seeds beyond a run's 1..=S.
    #[arg(long, default_value_t = 1)]
    first_seed: u64,
    /// Environment steps per seed (overrides the config).
    #[arg(long)]
    steps: Option<u64>,
    /// A TOML BenchConfig (default: the setting's best measured config; for Hard Move, that of
    /// the nearest measured n: hard-move.toml at n <= 5,
    /// hard-move-code-tied-h0-anneal-q10-50k.toml at n >= 6).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output directory (default results/hybrid/<env>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Seeds trained at once.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Continue the run in --out: finished seeds are read back, unfinished ones go on from
    /// their newest training state (`<out>/resume/seed<k>/`).
    #[arg(long)]
    resume: bool,
    /// A training state per seed at the first episode end after every this many steps.
    #[arg(long, default_value_t = 10_000)]
    state_every: u64,
    /// Replay a reference recording through the port instead of training.
    #[arg(long)]
    replay: Option<PathBuf>,
}

/// Everything a benchmark run needs (`configs/hybrid/*.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct BenchConfig {
    /// Environment steps (agent actions) per seed.
    steps: u64,
    /// A greedy evaluation every this many steps (the learning curve).
    eval_every: u64,
    /// Episodes of each curve evaluation.
    eval_episodes: usize,
    /// Greedy test episodes at the end of training (the reported figure).
    test_episodes: usize,
    /// Platform's episode limit in actions (gym-platform registers 200; 0 = none).
    max_episode_steps: usize,
    /// PASAC's hyperparameters.
    pasac: PasacConfig,
}

impl Default for BenchConfig {
    fn default() -> Self {
        Self {
            steps: 200_000,
            eval_every: 5_000,
            eval_episodes: 20,
            test_episodes: 100,
            max_episode_steps: 200,
            pasac: PasacConfig::default(),
        }
    }
}

/// One point of a learning curve: the greedy evaluation, and what training looked like just
/// before it (the last update's statistics, the mean return of the training episodes since the
/// previous point).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct CurvePoint {
    step: u64,
    mean_return: f64,
    success_rate: f64,
    /// Fraction of the greedy steps whose argmax weight was tied ([`argmax_is_tied`]).
    tied_argmax_fraction: f64,
    /// [`Evaluation::greedy_q`] of this evaluation.
    greedy_q: f64,
    /// [`Evaluation::greedy_q_bias`] of this evaluation.
    greedy_q_bias: f64,
    /// With an averaged actor: the actor's own greedy success rate on the same episodes.
    #[serde(skip_serializing_if = "Option::is_none")]
    online_success_rate: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    train_episode_return: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    last_update: Option<UpdateStats>,
}

/// A greedy evaluation.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct Evaluation {
    episodes: usize,
    mean_return: f64,
    success_rate: f64,
    /// Fraction of the greedy steps whose largest discrete weight was shared by another.
    tied_argmax_fraction: f64,
    /// Mean over the greedy steps of the critics' minimum Q of the action taken.
    greedy_q: f64,
    /// Mean over the greedy steps of that Q less the discounted return that followed
    /// ([`evaluate`]): positive where the critics overrate the greedy policy.
    greedy_q_bias: f64,
}

/// One training seed's outcome.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct SeedResult {
    seed: u64,
    test: Evaluation,
    /// With an averaged actor: the test of the actor's own greedy policy, on the same episodes.
    #[serde(skip_serializing_if = "Option::is_none")]
    test_online: Option<Evaluation>,
    curve: Vec<CurvePoint>,
    updates: u64,
    episodes: u64,
    /// Kept apart in `timings.json` (results.json stays the same across machines).
    #[serde(skip_serializing, default)]
    wall_s: f64,
}

/// Mean over seeds with a 95% t-interval (the seed is the unit).
#[derive(Debug, Clone, Copy, Serialize)]
struct OverSeeds {
    seeds: usize,
    mean: f64,
    std_dev: f64,
    ci95_half_width: f64,
    min: f64,
    max: f64,
}

fn over_seeds(xs: &[f64]) -> OverSeeds {
    let n = xs.len();
    let mean = xs.iter().sum::<f64>() / n.max(1) as f64;
    let var = if n > 1 {
        xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64
    } else {
        0.0
    };
    let sd = var.sqrt();
    let hw = if n > 1 {
        t_quantile(0.975, (n - 1) as f64) * sd / (n as f64).sqrt()
    } else {
        f64::NAN
    };
    OverSeeds {
        seeds: n,
        mean,
        std_dev: sd,
        ci95_half_width: hw,
        min: xs.iter().copied().fold(f64::INFINITY, f64::min),
        max: xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    }
}

/// The seed of evaluation episode `k` (the same test episodes for every training seed, apart
/// from the training episodes' own stream).
fn eval_seed(k: usize) -> u64 {
    (1u64 << 41) + k as u64
}

/// A benchmark environment with what evaluation needs beyond `pasac::Environment`.
trait BenchEnv: Environment<Error = lanechange::hybrid_envs::EnvError> + Send {
    fn last_success(&self) -> bool;
    /// The environment's random stream, for a training state.
    fn stream(&mut self) -> rand_chacha::ChaCha12Rng;
    fn set_stream(&mut self, rng: rand_chacha::ChaCha12Rng);
}

impl BenchEnv for PlatformEnv {
    fn last_success(&self) -> bool {
        false
    }
    fn stream(&mut self) -> rand_chacha::ChaCha12Rng {
        PlatformEnv::stream(self)
    }
    fn set_stream(&mut self, rng: rand_chacha::ChaCha12Rng) {
        PlatformEnv::set_stream(self, rng);
    }
}

impl BenchEnv for HardMoveEnv {
    fn last_success(&self) -> bool {
        HardMoveEnv::last_success(self)
    }
    fn stream(&mut self) -> rand_chacha::ChaCha12Rng {
        HardMoveEnv::stream(self)
    }
    fn set_stream(&mut self, rng: rand_chacha::ChaCha12Rng) {
        HardMoveEnv::set_stream(self, rng);
    }
}

fn platform_env(seed: u64, cfg: &BenchConfig) -> PlatformEnv {
    PlatformEnv::new(
        seed,
        (cfg.max_episode_steps > 0).then_some(cfg.max_episode_steps),
    )
}

fn space(bench: Bench, n: usize) -> Result<HybridActionSpace, String> {
    match bench {
        Bench::Platform => Ok(platform_space()),
        Bench::HardMove => hard_move_space(n).map_err(|e| e.to_string()),
    }
}

/// Greedy episodes on `env` (the deterministic action: mean parameters, argmax weight), of the
/// averaged actor when there is one unless `online`. Beside the returns it compares the critics
/// with what the greedy policy got: at every step the minimum over the critics of Q(s, a) for
/// the action taken, against the discounted return from that step to the episode's end, with
/// a truncated episode's tail bootstrapped by V at its last state, as training does.
fn evaluate(
    agent: &mut Agent,
    env: &mut dyn BenchEnv,
    episodes: usize,
    online: bool,
) -> Result<Evaluation, String> {
    let n = env.obs_dim();
    let gamma = f64::from(agent.config().gamma);
    let (mut obs, mut next) = (vec![0.0f32; n], vec![0.0f32; n]);
    let mut action = HybridAction::zeros(agent.action_space());
    let (mut total, mut successes) = (0.0f64, 0usize);
    let (mut steps, mut tied) = (0usize, 0usize);
    let (mut q, mut episode) = (Vec::new(), Vec::<(f64, f64)>::new());
    let (mut q_sum, mut bias_sum) = (0.0f64, 0.0f64);
    for k in 0..episodes {
        env.reset(Some(eval_seed(k)), &mut obs)
            .map_err(|e| e.to_string())?;
        episode.clear();
        loop {
            if online {
                agent.act_deterministic_online_into(&obs, &mut action)
            } else {
                agent.act_deterministic_into(&obs, &mut action)
            }
            .map_err(|e| e.to_string())?;
            agent
                .q_values_into(&obs, &action, &mut q)
                .map_err(|e| e.to_string())?;
            let q_min = q.iter().copied().fold(f32::INFINITY, f32::min);
            steps += 1;
            tied += usize::from(argmax_is_tied(&action.weights));
            let out = env.step(&action, &mut next).map_err(|e| e.to_string())?;
            total += f64::from(out.reward);
            episode.push((f64::from(q_min), f64::from(out.reward)));
            std::mem::swap(&mut obs, &mut next);
            if out.terminated || out.truncated {
                successes += usize::from(env.last_success());
                let mut g = if out.terminated {
                    0.0
                } else {
                    f64::from(agent.state_value(&obs).map_err(|e| e.to_string())?)
                };
                for &(q, r) in episode.iter().rev() {
                    g = r + gamma * g;
                    q_sum += q;
                    bias_sum += q - g;
                }
                break;
            }
        }
    }
    Ok(Evaluation {
        episodes,
        mean_return: total / episodes.max(1) as f64,
        success_rate: successes as f64 / episodes.max(1) as f64,
        tied_argmax_fraction: tied as f64 / steps.max(1) as f64,
        greedy_q: q_sum / steps.max(1) as f64,
        greedy_q_bias: bias_sum / steps.max(1) as f64,
    })
}

/// Whether more than one discrete weight equals the largest: the argmax is then decided by the
/// lowest-index rule, not by the actor (tanh saturates to exactly 1 in f32 for inputs above
/// about 9).
fn argmax_is_tied(weights: &[f32]) -> bool {
    let max = weights.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    weights.iter().filter(|&&w| w == max).count() > 1
}

/// Where a seed keeps its training states, and whether it goes on from them.
#[derive(Debug, Clone, Copy)]
struct SeedRun<'a> {
    out: &'a Path,
    state_every: u64,
    resume: bool,
}

fn train_seed(
    bench: Bench,
    n: usize,
    cfg: &BenchConfig,
    seed: u64,
    run: SeedRun<'_>,
) -> Result<SeedResult, String> {
    if run.resume
        && let Some(done) = resume::finished(run.out, seed)?
    {
        eprintln!("seed {seed}: finished before, read back");
        return Ok(done);
    }
    // The evaluation environment has its own stream: evaluating never moves the training one.
    let eval_seed = seed ^ 0x5eed;
    let result = match bench {
        Bench::Platform => train_on(
            platform_env(seed, cfg),
            platform_env(eval_seed, cfg),
            bench,
            n,
            cfg,
            seed,
            run,
        ),
        Bench::HardMove => {
            let env = |s| HardMoveEnv::new(n, s).map_err(|e| e.to_string());
            train_on(env(seed)?, env(eval_seed)?, bench, n, cfg, seed, run)
        }
    }?;
    resume::record_finished(run.out, &result)?;
    Ok(result)
}

#[allow(clippy::too_many_arguments)]
fn train_on<E: BenchEnv>(
    env: E,
    mut eval_env: E,
    bench: Bench,
    n: usize,
    cfg: &BenchConfig,
    seed: u64,
    run: SeedRun<'_>,
) -> Result<SeedResult, String> {
    let start = Instant::now();
    #[allow(deprecated)]
    let device = Device::ndarray();
    let states = pasac::state::StateDir::new(resume::seed_dir(run.out, seed));
    let loaded = if run.resume {
        states
            .load_latest(device.clone())
            .map_err(|e| e.to_string())?
    } else {
        states.clear().map_err(|e| e.to_string())?;
        None
    };
    let mut env = resume::Snapshotting {
        inner: env,
        before_reset: Default::default(),
    };
    let (mut agent, mut st, step0) = match loaded {
        Some(l) => {
            for (p, e) in &l.skipped {
                eprintln!(
                    "seed {seed}: passed over a damaged training state {}: {e}",
                    p.display()
                );
            }
            let st: resume::SeedState = serde_json::from_slice(&l.state.extra)
                .map_err(|e| format!("{}: {e}", l.path.display()))?;
            env.inner.set_stream(st.train_stream.clone());
            eval_env.set_stream(st.eval_stream.clone());
            eprintln!("seed {seed}: resumed at step {}", l.step);
            (l.state.agent, st, l.step)
        }
        None => {
            let agent = Agent::new(
                cfg.pasac.clone(),
                env.obs_dim(),
                space(bench, n)?,
                device,
                seed,
            )
            .map_err(|e| e.to_string())?;
            let st = resume::SeedState {
                episodes: 0,
                curve: Vec::new(),
                return_sum: 0.0,
                returns: 0,
                last_update: None,
                train_stream: env.inner.stream(),
                eval_stream: eval_env.stream(),
                wall_s: 0.0,
            };
            (agent, st, 0)
        }
    };
    let resumed = step0 > 0;
    if step0 > cfg.steps {
        return Err(format!(
            "seed {seed}: the training state is at step {step0}, past the run's {} steps",
            cfg.steps
        ));
    }
    let averaged = cfg.pasac.actor_average_tau.is_some();
    let mut boundary = false;
    let mut state_due =
        (run.state_every > 0).then(|| (step0 / run.state_every + 1) * run.state_every);
    let before_reset = env.before_reset.clone();
    let outcome = pasac::train(
        &mut agent,
        &mut env,
        cfg.steps - step0,
        // Only a fresh run's first episode is seeded; later ones (and a resumed run's first,
        // from the restored stream) continue the environment's own stream.
        |k| (k == 0 && !resumed).then_some(seed),
        |agent, event| -> ControlFlow<String> {
            match event {
                TrainEvent::Update(stats) => st.last_update = Some(*stats),
                TrainEvent::EpisodeEnd { episode_return, .. } => {
                    st.episodes += 1;
                    st.return_sum += f64::from(episode_return);
                    st.returns += 1;
                    boundary = true;
                }
                TrainEvent::StepEnd { step } => {
                    let step = step0 + step;
                    if cfg.eval_every > 0
                        && step % cfg.eval_every == 0
                        && let Err(e) = curve_point(
                            agent,
                            &mut eval_env,
                            bench,
                            cfg,
                            seed,
                            step,
                            averaged,
                            &mut st,
                        )
                    {
                        return ControlFlow::Break(e);
                    }
                    let at_boundary = std::mem::take(&mut boundary);
                    if at_boundary && state_due.is_some_and(|d| step >= d) && step < cfg.steps {
                        if let Some(rng) = before_reset.borrow().clone() {
                            st.train_stream = rng;
                        }
                        st.eval_stream = eval_env.stream();
                        let mut saved = st.clone();
                        saved.wall_s += start.elapsed().as_secs_f64();
                        let bytes = match serde_json::to_vec(&saved) {
                            Ok(b) => b,
                            Err(e) => return ControlFlow::Break(e.to_string()),
                        };
                        if let Err(e) = states.write(step, agent, &bytes) {
                            return ControlFlow::Break(e.to_string());
                        }
                        state_due = Some((step / run.state_every + 1) * run.state_every);
                    }
                }
            }
            ControlFlow::Continue(())
        },
    )
    .map_err(|e| e.to_string())?;
    if let Some(e) = outcome.stopped {
        return Err(e);
    }
    let test_online = averaged
        .then(|| evaluate(&mut agent, &mut eval_env, cfg.test_episodes, true))
        .transpose()?;
    let test = evaluate(&mut agent, &mut eval_env, cfg.test_episodes, false)?;
    Ok(SeedResult {
        seed,
        test,
        test_online,
        curve: st.curve,
        updates: agent.updates(),
        episodes: st.episodes,
        wall_s: st.wall_s + start.elapsed().as_secs_f64(),
    })
}

/// One point of the learning curve at `step`, printed as it is made.
#[allow(clippy::too_many_arguments)]
fn curve_point(
    agent: &mut Agent,
    eval_env: &mut dyn BenchEnv,
    bench: Bench,
    cfg: &BenchConfig,
    seed: u64,
    step: u64,
    averaged: bool,
    st: &mut resume::SeedState,
) -> Result<(), String> {
    let online = averaged
        .then(|| evaluate(agent, eval_env, cfg.eval_episodes, true))
        .transpose()?
        .map(|e| e.success_rate);
    let e = evaluate(agent, eval_env, cfg.eval_episodes, false)?;
    st.curve.push(CurvePoint {
        step,
        mean_return: e.mean_return,
        success_rate: e.success_rate,
        tied_argmax_fraction: e.tied_argmax_fraction,
        greedy_q: e.greedy_q,
        greedy_q_bias: e.greedy_q_bias,
        online_success_rate: online,
        train_episode_return: (st.returns > 0).then(|| st.return_sum / st.returns as f64),
        last_update: st.last_update,
    });
    (st.return_sum, st.returns) = (0.0, 0);
    if bench == Bench::HardMove {
        let (alpha, entropy) = st
            .last_update
            .map_or((f32::NAN, f32::NAN), |u| (u.alpha, u.entropy));
        let online = online.map_or(String::new(), |o| format!(", online actor {o:.2}"));
        eprintln!(
            "seed {seed} step {step}: success {:.2} (alpha {alpha:.4}, entropy {entropy:.1}, tied argmax {:.2}, greedy Q {:.2}, bias {:+.2}{online})",
            e.success_rate, e.tied_argmax_fraction, e.greedy_q, e.greedy_q_bias
        );
    } else {
        eprintln!("seed {seed} step {step}: return {:.3}", e.mean_return);
    }
    Ok(())
}

/// The committed config a run uses without `--config`: each benchmark setting's best measured
/// (RESULTS.md, "Hybrid-action benchmarks"). Hard Move's is chosen per n because no config won at
/// every measured n: at n = 4 `hard-move.toml` (0.933; the thirteenth 0.540 there), at n = 6 and
/// 8 the thirteenth (0.970 and 0.996; `hard-move.toml` 0.063 and 0.070). An unmeasured n takes
/// the nearest measured n's, and n = 5, as near to 4 as to 6, takes 4's.
fn default_config_path(bench: Bench, actuators: usize) -> &'static str {
    match (bench, actuators) {
        (Bench::Platform, _) => "configs/hybrid/platform.toml",
        (Bench::HardMove, ..=5) => "configs/hybrid/hard-move.toml",
        (Bench::HardMove, 6..) => "configs/hybrid/hard-move-code-tied-h0-anneal-q10-50k.toml",
    }
}

fn read_config(
    bench: Bench,
    actuators: usize,
    path: Option<&Path>,
) -> Result<(BenchConfig, Option<PathBuf>), String> {
    let p = match path {
        Some(p) => p.to_path_buf(),
        None => default_config_file(bench, actuators)?,
    };
    let text = std::fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display()))?;
    let cfg = toml::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))?;
    Ok((cfg, Some(p)))
}

/// The default config's file: relative to the working directory when run from the repository
/// root (as results.json records it), else in the package the example was built from. A run
/// from elsewhere never falls back to other settings without a word.
fn default_config_file(bench: Bench, actuators: usize) -> Result<PathBuf, String> {
    let relative = PathBuf::from(default_config_path(bench, actuators));
    if relative.exists() {
        return Ok(relative);
    }
    let in_package = Path::new(env!("CARGO_MANIFEST_DIR")).join(&relative);
    if in_package.exists() {
        return Ok(in_package);
    }
    Err(format!(
        "the default config {} is neither under the working directory nor at {}; give --config FILE",
        relative.display(),
        in_package.display()
    ))
}

fn run_replay(path: &Path) -> Result<bool, String> {
    let file = ReferenceFile::read(path).map_err(|e| e.to_string())?;
    let report = replay(&file).map_err(|e| e.to_string())?;
    for m in &report.mismatches {
        println!("mismatch: {m}");
    }
    let ok = report.passes(file.tolerance());
    println!(
        "env={} tolerance={:e} {}",
        file.env_name(),
        file.tolerance(),
        if ok { "pass" } else { "FAIL" }
    );
    println!(
        "max_abs_error={:e} steps={}",
        report.max_abs_error, report.steps
    );
    Ok(ok)
}

#[derive(Serialize)]
struct Output<'a> {
    env: Bench,
    actuators: Option<usize>,
    config_file: Option<String>,
    config: &'a BenchConfig,
    seeds: &'a [SeedResult],
    test_return: OverSeeds,
    test_success_rate: Option<OverSeeds>,
    /// With an averaged actor: the actor's own greedy test success over seeds.
    #[serde(skip_serializing_if = "Option::is_none")]
    test_online_success_rate: Option<OverSeeds>,
    published: Vec<published::Published>,
    command: String,
}

fn run(args: &Args) -> Result<bool, String> {
    if let Some(p) = &args.replay {
        return run_replay(p);
    }
    let bench = args
        .env
        .ok_or("give --env platform|hard-move, or --replay FILE")?;
    let (mut cfg, cfg_path) = read_config(bench, args.actuators, args.config.as_deref())?;
    if let Some(s) = args.steps {
        cfg.steps = s;
    }
    cfg.pasac.validate().map_err(|e| e.to_string())?;
    if args.seeds == 0 || args.threads == 0 {
        return Err("--seeds and --threads must be >= 1".into());
    }
    let n = args.actuators;
    space(bench, n)?;
    let name = match bench {
        Bench::Platform => "platform".to_string(),
        Bench::HardMove => format!("hard-move-n{n}"),
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results/hybrid").join(&name));
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let last = args
        .first_seed
        .checked_add(args.seeds - 1)
        .ok_or("--first-seed + --seeds overflows")?;
    let seeds: Vec<u64> = (args.first_seed..=last).collect();
    if let pasac::LrSchedule::Linear { updates, .. } = cfg.pasac.lr_schedule {
        let run = cfg.steps.saturating_sub(cfg.pasac.learning_starts as u64)
            * cfg.pasac.gradient_steps as u64;
        // A config's horizon is for its own step count; --steps does not rescale it.
        if updates.abs_diff(run) > run / 100 {
            eprintln!(
                "note: the learning rates anneal over {updates} updates; this run makes about {run}"
            );
        }
    }
    let mut results: Vec<Option<Result<SeedResult, String>>> =
        (0..seeds.len()).map(|_| None).collect();
    let start = Instant::now();
    for chunk in seeds
        .chunks(args.threads)
        .zip(results.chunks_mut(args.threads))
    {
        std::thread::scope(|scope| {
            for (&seed, slot) in chunk.0.iter().zip(chunk.1.iter_mut()) {
                let cfg = &cfg;
                let run = SeedRun {
                    out: &out,
                    state_every: args.state_every,
                    resume: args.resume,
                };
                scope.spawn(move || *slot = Some(train_seed(bench, n, cfg, seed, run)));
            }
        });
    }
    let results: Vec<SeedResult> = results
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err("a seed did not run".into())))
        .collect::<Result<_, _>>()?;
    let returns: Vec<f64> = results.iter().map(|r| r.test.mean_return).collect();
    let successes: Vec<f64> = results.iter().map(|r| r.test.success_rate).collect();
    let published = published::for_bench(bench, n);
    let output = Output {
        env: bench,
        actuators: (bench == Bench::HardMove).then_some(n),
        config_file: cfg_path.map(|p| p.display().to_string()),
        config: &cfg,
        seeds: &results,
        test_return: over_seeds(&returns),
        test_success_rate: (bench == Bench::HardMove).then(|| over_seeds(&successes)),
        test_online_success_rate: results
            .iter()
            .map(|r| r.test_online.map(|t| t.success_rate))
            .collect::<Option<Vec<f64>>>()
            .map(|v| over_seeds(&v)),
        published,
        command: std::env::args().collect::<Vec<_>>().join(" "),
    };
    let json = serde_json::to_string_pretty(&output).map_err(|e| e.to_string())?;
    let write = |file: &str, text: &str| {
        std::fs::write(out.join(file), text)
            .map_err(|e| format!("{}: {e}", out.join(file).display()))
    };
    write("results.json", &(json + "\n"))?;
    let table = published::table(
        bench,
        n,
        &cfg,
        &results,
        &output.test_return,
        output.test_success_rate.as_ref(),
        &output.published,
    );
    write("table.md", &table)?;
    let timings = serde_json::json!({
        "wall_s_total": start.elapsed().as_secs_f64(),
        "threads": args.threads,
        "seeds": results.iter().map(|r| serde_json::json!({"seed": r.seed, "wall_s": r.wall_s})).collect::<Vec<_>>(),
    });
    write("timings.json", &(timings.to_string() + "\n"))?;
    if results.iter().all(|r| !r.curve.is_empty()) {
        plot::learning_curve(
            &out.join("learning_curve.png"),
            bench,
            n,
            &results,
            &output.published,
        )?;
    } else {
        eprintln!(
            "no learning curve: eval_every ({}) exceeds steps ({})",
            cfg.eval_every, cfg.steps
        );
    }
    print!("{table}");
    eprintln!(
        "wrote {} in {:.0} s",
        out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(true)
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every committed hybrid config parses, validates and names a positive budget, so the
    /// commands RESULTS.md gives for each of them keep running.
    #[test]
    fn every_committed_hybrid_config_parses_and_validates() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/hybrid");
        let mut count = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().and_then(|e| e.to_str()) != Some("toml") {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            let cfg: BenchConfig =
                toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            cfg.pasac
                .validate()
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(cfg.steps > 0 && cfg.test_episodes > 0, "{}", path.display());
            count += 1;
        }
        assert!(count >= 14, "found {count} configs in {}", dir.display());
    }

    /// The defaults are the measured winners (RESULTS.md), told apart by the readings that
    /// distinguish them: `hard-move.toml` (the paper's critic input, per-action parameter heads,
    /// two critics, 100,000 steps), the thirteenth (the compact executed-code critic, coded
    /// heads, ten critics, 50,000 steps).
    #[test]
    fn hard_move_default_config_is_chosen_per_n() {
        use pasac::{CriticInput, ParamHeads};
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let load = |n| {
            let p = root.join(default_config_path(Bench::HardMove, n));
            read_config(Bench::HardMove, n, Some(p.as_path()))
                .unwrap()
                .0
        };
        for n in [1, 4, 5] {
            let cfg = load(n);
            assert_eq!(cfg.pasac.critic_input, CriticInput::Weights, "n = {n}");
            assert_eq!(cfg.pasac.param_heads, ParamHeads::PerAction, "n = {n}");
            assert_eq!((cfg.steps, cfg.pasac.critics), (100_000, 2), "n = {n}");
        }
        for n in [6, 7, 8, 10] {
            let cfg = load(n);
            assert_eq!(cfg.pasac.critic_input, CriticInput::ExecutedCode, "n = {n}");
            assert_eq!(cfg.pasac.param_heads, ParamHeads::Coded, "n = {n}");
            assert_eq!((cfg.steps, cfg.pasac.critics), (50_000, 10), "n = {n}");
        }
        assert_eq!(
            default_config_path(Bench::Platform, 8),
            "configs/hybrid/platform.toml"
        );
    }

    /// A seed killed after a training state goes on from it to the uninterrupted result: the
    /// kill is played by removing what the run wrote after its older state (the newer state and
    /// the result), which is all a resume reads.
    #[test]
    fn a_killed_seed_resumes_to_the_uninterrupted_result() {
        let mut cfg = BenchConfig {
            steps: 3000,
            eval_every: 1000,
            eval_episodes: 5,
            test_episodes: 10,
            ..BenchConfig::default()
        };
        cfg.pasac.hidden = vec![16];
        cfg.pasac.batch_size = 32;
        cfg.pasac.learning_starts = 200;
        let base = std::env::temp_dir().join(format!("hybrid-bench-resume-{}", std::process::id()));
        let (a, b) = (base.join("a"), base.join("b"));
        let run = |out: &Path, resume: bool| {
            let run = SeedRun {
                out,
                state_every: 500,
                resume,
            };
            train_seed(Bench::HardMove, 4, &cfg, 3, run).unwrap()
        };
        let reference = serde_json::to_string(&run(&a, false)).unwrap();
        run(&b, false);
        let dir = resume::seed_dir(&b, 3);
        let states = pasac::state::StateDir::new(&dir).list().unwrap();
        assert_eq!(states.len(), 2);
        std::fs::remove_file(&states[0].1).unwrap();
        std::fs::remove_file(dir.join("result.json")).unwrap();
        let resumed = serde_json::to_string(&run(&b, true)).unwrap();
        assert_eq!(resumed, reference);
        // A finished seed is read back, not trained again.
        assert_eq!(serde_json::to_string(&run(&b, true)).unwrap(), reference);
        std::fs::remove_dir_all(&base).ok();
    }
}
