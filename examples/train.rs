//! Trains PASAC on the lane-change environment (the paper's Algorithm 1, Table 2).
//!
//! ```text
//! cargo run --release --example train -- --seed 1 --steps 300000 --out checkpoints/seed1
//! cargo run --release --example train -- --config my_train.toml
//! ```
//!
//! Writes `train_log.csv` (one row per episode: step, episode reward, losses, entropy, Q mean),
//! `train_config.json`, periodic `checkpoint_<step>.pasac` and `final.pasac` into `--out`.
//! `--config` takes a TOML file with any field of `TrainConfig` (`env`, `pasac`,
//! `checkpoint_every`, ...); `--seed`, `--steps` override it.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use lanechange::eval::train::{TrainConfig, train};

#[derive(Parser)]
#[command(about = "Train PASAC on the lane-change environment")]
struct Args {
    /// The run's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Environment steps (paper: 300000).
    #[arg(long)]
    steps: Option<u64>,
    /// Output directory.
    #[arg(long, default_value = "checkpoints/seed1")]
    out: PathBuf,
    /// TOML file with TrainConfig fields.
    #[arg(long)]
    config: Option<PathBuf>,
}

fn run(args: &Args) -> Result<(), String> {
    let mut cfg = match &args.config {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            toml::from_str::<TrainConfig>(&text).map_err(|e| format!("{}: {e}", p.display()))?
        }
        None => TrainConfig::default(),
    };
    if let Some(s) = args.seed {
        cfg.seed = s;
    }
    if let Some(n) = args.steps {
        cfg.steps = n;
    }
    let bar = ProgressBar::new(cfg.steps);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} steps  {per_sec}  eta {eta}  {msg}")
            .map_err(|e| e.to_string())?,
    );
    let start = Instant::now();
    let mut recent: Vec<f64> = Vec::new();
    let outcome = train(
        &cfg,
        &args.out,
        |step| {
            if step % 100 == 0 {
                bar.set_position(step);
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
    eprintln!(
        "trained {} steps ({} episodes) in {:.0} s: {}",
        cfg.steps,
        outcome.episodes,
        start.elapsed().as_secs_f64(),
        outcome.checkpoint.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
