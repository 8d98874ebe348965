//! Probes controllers on the empty road, where the task is simplest: for PASAC checkpoints, V and
//! Q swept over the ego's speed and the acceleration with the greedy action along the sweep (do
//! the critics know the set speed and the jerk?); for every controller, where its closed loop
//! settles from 1 m/s below and above the set speed; and behind a slow leader with the other lane
//! free, whether the critics value a lane change above keeping (and whether the policy asks).
//!
//! ```text
//! cargo run --release --example probe -- --checkpoint checkpoints/seed1/final.pasac
//! cargo run --release --example probe -- --controller tlacc
//! ```

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use lanechange::eval::ControllerKind;
use lanechange::eval::controllers::{self, Controller, PasacController};
use lanechange::eval::ensemble;
use lanechange::eval::env::EnvConfig;
use lanechange::eval::probe::{LaneDecisionRow, SweepRow, behind_leader, settle, sweep};

#[derive(Parser)]
#[command(
    about = "V, Q and the greedy action on the empty road, the settling speed, and the lane decision behind a slow leader"
)]
struct Args {
    /// PASAC checkpoints to probe (comma separated).
    #[arg(long, value_delimiter = ',')]
    checkpoint: Vec<PathBuf>,
    /// MPC controllers to probe for their settling speed (tlacc, acc, rule; comma separated).
    #[arg(long, value_delimiter = ',')]
    controller: Vec<ControllerKind>,
    /// TOML file with `EnvConfig` fields (default: the default environment).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Lowest and highest speed of the sweep, m/s.
    #[arg(long, num_args = 2, default_values_t = [11.89, 15.89])]
    speeds: Vec<f64>,
    /// Speed step of the sweep, m/s.
    #[arg(long, default_value_t = 0.25)]
    speed_step: f64,
}

/// The accelerations Q is swept over, m/s².
const ACCELS: [f64; 11] = [-0.5, -0.4, -0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.4, 0.5];
/// The initial speeds of the settling runs: 1 m/s either side of the set speed.
const FROM: [f64; 2] = [12.89, 14.89];
/// The gaps to the slow leader of the lane-decision probe, m.
const GAPS: [f64; 9] = [10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 60.0, 100.0, 150.0];
/// The slow leader's speed of the lane-decision probe (the typical start's), m/s.
const SLOW_LEADER: f64 = 12.89;
/// How close counts as settled, m/s.
const TOLERANCE: f64 = 0.1;

fn print_sweep(rows: &[SweepRow], v_safe: f64) {
    let at_set = rows
        .iter()
        .min_by(|a, b| {
            (a.speed - v_safe)
                .abs()
                .total_cmp(&(b.speed - v_safe).abs())
        })
        .map_or(0.0, |r| r.value);
    print!("{:>7} {:>9} {:>9}", "v (m/s)", "V", "V - V(set)");
    for a in ACCELS {
        print!(" {:>7}", format!("Q@{a:+.1}"));
    }
    println!(" {:>8} {:>6}", "greedy a", "change");
    for r in rows {
        print!(
            "{:>7.2} {:>9.3} {:>9.3}",
            r.speed,
            r.value,
            r.value - at_set
        );
        for q in &r.q_keep {
            print!(" {q:>7.3}");
        }
        println!(" {:>8.3} {:>6}", r.greedy_accel, u8::from(r.greedy_change));
    }
    if let Some(peak) = rows.iter().max_by(|a, b| a.value.total_cmp(&b.value)) {
        let q_span: Vec<f32> = rows
            .iter()
            .map(|r| {
                let (lo, hi) = r
                    .q_keep
                    .iter()
                    .fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), &q| {
                        (l.min(q), h.max(q))
                    });
                hi - lo
            })
            .collect();
        let mean_span = q_span.iter().sum::<f32>() / q_span.len().max(1) as f32;
        println!(
            "V peaks at {:.2} m/s (set speed {v_safe}); Q moves {mean_span:.3} on average over a in [-0.5, 0.5]",
            peak.speed
        );
    }
}

fn print_lane_decision(rows: &[LaneDecisionRow]) {
    println!(
        "{:>7} {:>9} {:>9} {:>11} {:>6} {:>8}",
        "gap (m)", "Q keep", "Q change", "change-keep", "greedy", "greedy a"
    );
    for r in rows {
        println!(
            "{:>7.1} {:>9.3} {:>9.3} {:>11.3} {:>6} {:>8.3}",
            r.gap,
            r.q_keep,
            r.q_change,
            r.q_change - r.q_keep,
            if r.greedy_change { "change" } else { "keep" },
            r.greedy_accel
        );
    }
}

fn print_settling(ctrl: &mut dyn Controller, env: &EnvConfig, v_safe: f64) -> Result<(), String> {
    for from in FROM {
        let s = settle(ctrl, env, from, v_safe, TOLERANCE).map_err(|e| e.to_string())?;
        println!(
            "  from {from:.2} m/s: last 10 s at {:.3} m/s; within {TOLERANCE} m/s of {v_safe} to the end from {}; largest deviation after 10 s {:.3} m/s",
            s.settled_speed,
            s.settle_time
                .map_or("never".to_string(), |t| format!("{t:.1} s")),
            s.max_deviation_after(v_safe, 10.0, env.sim.dt)
        );
    }
    Ok(())
}

fn run(args: &Args) -> Result<(), String> {
    let env: EnvConfig = match &args.config {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            toml::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))?
        }
        None => EnvConfig::default(),
    };
    env.validate().map_err(|e| e.to_string())?;
    if !(args.speed_step.is_finite() && args.speed_step > 0.0) {
        return Err(format!("--speed-step must be > 0, got {}", args.speed_step));
    }
    if args.checkpoint.is_empty() && args.controller.is_empty() {
        return Err("nothing to probe: give --checkpoint FILE or --controller tlacc".into());
    }
    let v_safe = env.reward.weights.v_safe;
    let (lo, hi) = (args.speeds[0], args.speeds[1]);
    let n = ((hi - lo) / args.speed_step).round().max(0.0) as usize;
    let speeds: Vec<f64> = (0..=n).map(|i| lo + i as f64 * args.speed_step).collect();
    for c in &args.checkpoint {
        if ensemble::is_manifest(c) {
            return Err(format!(
                "{}: the probe reads one checkpoint's critics; this is an ensemble: give one of its members",
                c.display()
            ));
        }
        let mut pasac =
            PasacController::load(c, &env).map_err(|e| format!("{}: {e}", c.display()))?;
        println!(
            "{}: the free road, a_ego = 0 (Q with the greedy lane choice, min over critics)",
            c.display()
        );
        let rows = sweep(&mut pasac, &env, &speeds, &ACCELS).map_err(|e| e.to_string())?;
        print_sweep(&rows, v_safe);
        println!(
            "behind a {SLOW_LEADER} m/s leader at the set speed, the other lane free (Q min over critics, greedy acceleration):"
        );
        let lanes =
            behind_leader(&mut pasac, &env, SLOW_LEADER, &GAPS).map_err(|e| e.to_string())?;
        print_lane_decision(&lanes);
        println!("greedy policy on the empty road:");
        print_settling(&mut pasac, &env, v_safe)?;
        println!();
    }
    for &kind in &args.controller {
        if kind == ControllerKind::Pasac {
            return Err("--controller pasac: give its checkpoint with --checkpoint".into());
        }
        let mut ctrl = controllers::build(kind, &env, None).map_err(|e| e.to_string())?;
        println!("{} on the empty road:", kind.label());
        print_settling(ctrl.as_mut(), &env, v_safe)?;
    }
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
