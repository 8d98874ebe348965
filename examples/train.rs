//! Trains PASAC on the lane-change environment (the paper's Algorithm 1, Table 2).
//!
//! ```text
//! cargo run --release --example train -- --seed 1 --steps 300000 --out checkpoints/seed1
//! cargo run --release --example train -- --config my_train.toml
//! cargo run --release --example train -- --resume checkpoints/seed1
//! ```
//!
//! Writes `train_log.csv` (one row per episode: step, episode reward, losses, entropy, Q mean),
//! `train_config.json`, periodic `checkpoint_<step>.pasac` and `final.pasac` into `--out`.
//! `--config` takes a TOML file with any field of `TrainConfig` (`env`, `pasac`,
//! `checkpoint_every`, ...); `--seed`, `--steps` override it.
//!
//! A training state (`train_state_<step>.pstate`, the newest two kept) is written at the first
//! episode end after every `--state-every` steps, and on SIGINT or SIGTERM, after which `train`
//! says where it is and exits with status 130 or 143. `--resume DIR` goes on from DIR's newest
//! intact state with DIR's seed, steps and config, and ends with the same files, byte for byte,
//! as a run never stopped, however the run was killed.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use lanechange::eval::train::{StateOptions, StepControl, TrainConfig, TrainRun, resume_config};
use lanechange::interrupt::Interrupt;

#[derive(Parser)]
#[command(about = "Train PASAC on the lane-change environment")]
struct Args {
    /// The run's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Environment steps (paper: 300000); with --resume, a larger total to continue to.
    #[arg(long)]
    steps: Option<u64>,
    /// Output directory (default checkpoints/seed1).
    #[arg(long, conflicts_with = "resume")]
    out: Option<PathBuf>,
    /// TOML file with TrainConfig fields.
    #[arg(long)]
    config: Option<PathBuf>,
    /// A training state at the first episode end after every this many steps (0: only on
    /// SIGINT / SIGTERM). Default 10000, or with --resume the run's own interval.
    #[arg(long)]
    state_every: Option<u64>,
    /// Continue the run in DIR (and write into it) from its newest intact training state.
    #[arg(long, value_name = "DIR")]
    resume: Option<PathBuf>,
}

fn read_config(args: &Args) -> Result<Option<TrainConfig>, String> {
    let Some(p) = &args.config else {
        return Ok(None);
    };
    let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
    toml::from_str::<TrainConfig>(&text)
        .map(Some)
        .map_err(|e| format!("{}: {e}", p.display()))
}

/// The run's exit: success, or the status of the signal it was suspended by.
fn run(args: &Args) -> Result<u8, String> {
    let given = read_config(args)?;
    let (cfg, out) = match &args.resume {
        Some(dir) => (
            resume_config(dir, args.seed, given.as_ref(), args.steps).map_err(|e| e.to_string())?,
            dir.clone(),
        ),
        None => {
            let mut cfg = given.unwrap_or_default();
            if let Some(s) = args.seed {
                cfg.seed = s;
            }
            if let Some(n) = args.steps {
                cfg.steps = n;
            }
            let out = args
                .out
                .clone()
                .unwrap_or_else(|| "checkpoints/seed1".into());
            (cfg, out)
        }
    };
    let opts = StateOptions {
        every: args.state_every,
        resume: args.resume.is_some(),
    };
    let interrupt = Interrupt::install().map_err(|e| format!("signal handlers: {e}"))?;
    let prepared = TrainRun::prepare(&cfg, &out, opts).map_err(|e| e.to_string())?;
    for skipped in prepared.skipped_states() {
        eprintln!("passed over a damaged training state: {skipped}");
    }
    match prepared.resumed_at() {
        Some(step) => eprintln!("resumed at step {step}"),
        None if opts.resume => {
            eprintln!("no training state in {}: starting at step 0", out.display())
        }
        None => {}
    }
    let bar = ProgressBar::new(cfg.steps);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} steps  {per_sec}  eta {eta}  {msg}")
            .map_err(|e| e.to_string())?,
    );
    bar.set_position(prepared.resumed_at().unwrap_or(0));
    bar.reset_eta();
    let start = Instant::now();
    let mut recent: Vec<f64> = Vec::new();
    let outcome = prepared
        .run(
            |step| {
                if step % 100 == 0 {
                    bar.set_position(step);
                }
                if interrupt.received().is_some() {
                    StepControl::Suspend
                } else {
                    StepControl::Continue
                }
            },
            |p| {
                recent.push(p.row.episode_reward);
                if recent.len() > 20 {
                    recent.remove(0);
                }
                let mean = recent.iter().sum::<f64>() / recent.len() as f64;
                bar.set_message(format!("episode {}  reward(20) {mean:.2}", p.row.episode));
            },
        )
        .map_err(|e| e.to_string())?;
    bar.finish();
    if let Some(state) = &outcome.suspended {
        let signal = interrupt.received();
        eprintln!(
            "{}: training state written to {}; continue with --resume {}",
            signal.map_or("stopped", |s| s.name()),
            state.display(),
            out.display()
        );
        return Ok(signal.map_or(1, |s| s.exit_code()));
    }
    eprintln!(
        "trained to step {} ({} episodes) in {:.0} s: {}",
        cfg.steps,
        outcome.episodes,
        start.elapsed().as_secs_f64(),
        outcome.checkpoint.display()
    );
    Ok(0)
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
