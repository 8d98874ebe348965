//! One episode of one controller, step by step, as CSV on standard output: what a table's row
//! hides (why an episode changed lanes twice, where its jerk came from).
//!
//! ```text
//! cargo run --release --example trace -- --controller tlacc --seed 3123621641968 \
//!     --config configs/eval/typical-start.toml > trace.csv
//! ```
//!
//! Columns: time, lane, position, speed, acceleration, jerk, the observation's gaps and speeds
//! (eq. 11), the safe-speed cap, whether it changed the command, the action, the reward and its
//! terms (lane change, speed, gaps, jerk, collision; they sum to the reward). `--critics` adds a
//! PASAC checkpoint's critics at each observation, under our reward: `V`, `Q` of its greedy
//! action, of braking as hard as it can instead, and of asking to change lanes.
//!
//! `--video FILE.gif` also writes the episode as a top-down clip (`lanechange_eval::render`), one
//! frame every `--stride` steps (1-5); `--also CONTROLLER[:CHECKPOINT]` runs a second controller
//! on the same traffic seed and stacks it below the first:
//!
//! ```text
//! cargo run --release --example trace -- --controller pasac --checkpoint checkpoints/tuned-r2/seed301/selected.pasac \
//!     --seed 3123621641968 --config configs/eval/typical-start.toml --video overtake.gif --also tlacc > trace.csv
//! ```

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use lanechange::eval::ControllerKind;
use lanechange::eval::controllers::{self, PasacController};
use lanechange::eval::env::{EnvConfig, LaneChangeEnv};
use lanechange::eval::video;
use lanechange::eval::{ensemble, probe};

#[derive(Parser)]
#[command(about = "Print one episode step by step as CSV")]
struct Args {
    /// Controller (pasac, tlacc, acc, rule).
    #[arg(long, default_value = "tlacc")]
    controller: ControllerKind,
    /// Episode seed (e.g. a `seed` of `results.json`).
    #[arg(long)]
    seed: u64,
    /// Traffic density, veh/s.
    #[arg(long, default_value_t = 0.11)]
    density: f64,
    /// TOML file with `EnvConfig` fields.
    #[arg(long)]
    config: Option<PathBuf>,
    /// PASAC checkpoint.
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Also write the episode as a GIF clip here.
    #[arg(long)]
    video: Option<PathBuf>,
    /// One clip frame every this many steps (1-5).
    #[arg(long, default_value_t = 1)]
    stride: usize,
    /// A second controller on the same traffic seed, stacked below in the clip:
    /// CONTROLLER or pasac:CHECKPOINT.
    #[arg(long, requires = "video")]
    also: Option<String>,
    /// With `--controller pasac`: also print its critics at each step's observation, under our
    /// reward (`value`, `q_keep`, `q_keep_brake`, `q_change`: `probe::critics_at`).
    #[arg(long, requires = "checkpoint")]
    critics: bool,
}

/// `--also`: a controller, and a checkpoint after a colon.
fn parse_also(text: &str) -> Result<(ControllerKind, Option<PathBuf>), String> {
    let (kind, ckpt) = match text.split_once(':') {
        Some((k, c)) => (k, Some(PathBuf::from(c))),
        None => (text, None),
    };
    let kind: ControllerKind = kind.parse().map_err(|e| format!("--also {text}: {e}"))?;
    Ok((kind, ckpt))
}

/// Writes `--video`: the episode of the first controller, and of `--also` below it.
fn write_video(args: &Args, cfg: &EnvConfig, path: &std::path::Path) -> Result<usize, String> {
    let mut panels = vec![(args.controller, args.checkpoint.clone())];
    if let Some(a) = &args.also {
        panels.push(parse_also(a)?);
    }
    let mut built = panels
        .iter()
        .map(|(kind, ckpt)| {
            let ctrl =
                controllers::build(*kind, cfg, ckpt.as_deref()).map_err(|e| e.to_string())?;
            Ok((kind.to_string(), ctrl))
        })
        .collect::<Result<Vec<_>, String>>()?;
    video::write_episode_clip(path, cfg, args.seed, args.stride, &mut built)
        .map_err(|e| e.to_string())
}

fn run(args: &Args) -> Result<(), String> {
    let mut cfg: EnvConfig = match &args.config {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            toml::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))?
        }
        None => EnvConfig::default(),
    };
    cfg.sim.flow.rate = args.density;
    if let Some(path) = &args.video {
        let frames = write_video(args, &cfg, path)?;
        eprintln!("wrote {} ({frames} frames)", path.display());
    }
    let mut env = LaneChangeEnv::new(cfg, args.seed).map_err(|e| e.to_string())?;
    let mut ctrl = controllers::build(args.controller, &cfg, args.checkpoint.as_deref())
        .map_err(|e| e.to_string())?;
    // The critics' probe runs on a second copy of the policy, so the driving one keeps its state.
    let mut critics = match (&args.checkpoint, args.critics) {
        (Some(path), true) if ensemble::is_manifest(path) => {
            return Err(format!(
                "--critics reads one checkpoint's critics; {} is an ensemble: give one of its members",
                path.display()
            ));
        }
        (Some(path), true) if args.controller == ControllerKind::Pasac => {
            Some(PasacController::load(path, &cfg).map_err(|e| e.to_string())?)
        }
        (_, true) => return Err("--critics needs --controller pasac".into()),
        _ => None,
    };
    let mut obs = env.reset(args.seed).map_err(|e| e.to_string())?;
    ctrl.reset();
    println!(
        "t,lane,x,speed,accel,jerk,d_p,v_p,d_f,d_tp,v_tp,d_tf,v_tf,cap,cap_intervened,cmd_accel,cmd_change,lane_changed,reward,r_lane_change,r_speed,r_gap,r_jerk,r_collision{}",
        if critics.is_some() {
            ",value,q_keep,q_keep_brake,q_change"
        } else {
            ""
        }
    );
    loop {
        let probe = match critics.as_mut() {
            Some(p) => {
                let c = probe::critics_at(p, &obs, &cfg).map_err(|e| e.to_string())?;
                format!(
                    ",{:.3},{:.3},{:.3},{:.3}",
                    c.value, c.q_keep, c.q_keep_brake, c.q_change
                )
            }
            None => String::new(),
        };
        let a = ctrl.act(&obs).map_err(|e| e.to_string())?;
        let cap = obs.speed_cap;
        let s = env.step(a).map_err(|e| e.to_string())?;
        let ego = env.episode().ego().map_err(|e| e.to_string())?;
        let o = &s.obs;
        let w = &cfg.reward.weights;
        let r_speed = -cfg.reward.scale(cfg.sim.dt) * w.w3 * (o.v_ego - w.v_safe).abs();
        let t = &s.info.terms;
        println!(
            "{:.1},{},{:.2},{:.3},{:.3},{:.2},{:.2},{:.2},{:.2},{:.2},{:.2},{:.2},{:.2},{},{},{:.3},{},{},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5}{}",
            s.info.time,
            ego.lane,
            ego.pos,
            o.v_ego,
            o.a_ego,
            o.jerk,
            o.d_p,
            o.v_p,
            o.d_f,
            o.d_tp,
            o.v_tp,
            o.d_tf,
            o.v_tf,
            cap.map_or(String::new(), |c| format!("{c:.3}")),
            u8::from(s.info.cap_intervened),
            a.accel,
            u8::from(a.change_lane),
            u8::from(s.info.lane_changed),
            s.reward,
            t.lane_change,
            r_speed,
            t.tracking - r_speed,
            t.jerk,
            t.collision,
            probe
        );
        obs = s.obs;
        if s.terminated || s.truncated {
            return Ok(());
        }
    }
}

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
