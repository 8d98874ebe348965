//! Calibration of the readings the paper leaves open, on the part that does not learn: TLACC
//! alone, 100 episodes per setting at the paper's 0.11 veh/s, every combination of
//!
//! - how gaps are costed (`reward.gap_cost`: shortfall only, capped, uncapped),
//! - whether the MPC's first input respects the safe-speed cap (`mpc.first_input`),
//! - how episodes start (`scenario.start`, `scenario.leader.desired_speed`): behind the placed
//!   slow leader that keeps 12.89 m/s, behind a placed leader that then drives at its own drawn
//!   desired speed, or in traffic as the warm-up left it,
//! - and, for the gap reading under which TLACC changes lanes at all, whether it holds 3 s after
//!   a change (`mpc.min_change_interval_s`, 0 = Algorithm 2 literally) and the MPC's terminal
//!   cost on the leader gap (`mpc.tlacc.mpc.terminal_lookahead_s`: 0 = eq. 22 as written, 1, 2
//!   or 3 s),
//!
//! scored against the paper's MPC row of Table 3 (13.95 m/s, 25 lane changes in 100 episodes,
//! no collision) and Figure 5's "smooth motion" (RMS jerk, the safe-speed cap clipping the
//! command). The best setting is then run at 0.05 and 0.20 veh/s without retuning. The reward's
//! overall scale does not change TLACC's decisions (every cost term and `j_th` carry it), so the
//! sweep runs at the default scale; the last line reports the scale at which the best setting's
//! mean cost equals the paper's MPC cost at 0.11 veh/s.
//!
//! ```text
//! cargo run --release --example calibrate                 # writes results/calibration.csv
//! ```
//!
//! Every other field is the default `EnvConfig` (safety checks on). RESULTS.md, "Calibration",
//! discusses the table.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use lanechange::eval::controllers;
use lanechange::eval::env::{EnvConfig, FirstInputBound};
use lanechange::eval::metrics::Summary;
use lanechange::eval::report::{TABLE3_DENSITY, paper_row};
use lanechange::eval::reward::GapCost;
use lanechange::eval::runner::{episode_seed, run_episodes};
use lanechange::traffic_sim::{LeaderDesiredSpeed, StartProtocol};

#[derive(Parser)]
#[command(
    about = "Sweep the paper's open readings with TLACC alone and score them against Table 3"
)]
struct Args {
    /// Episodes per setting.
    #[arg(long, default_value_t = 100)]
    episodes: usize,
    /// Densities the best setting is checked at afterwards, without retuning.
    #[arg(long, default_value = "0.05,0.20", value_delimiter = ',')]
    check_densities: Vec<f64>,
    /// Output CSV.
    #[arg(long, default_value = "results/calibration.csv")]
    out: PathBuf,
    /// Base seed of the evaluation episodes (as `compare`).
    #[arg(long, default_value_t = 2024)]
    seed: u64,
    /// Worker threads.
    #[arg(long, default_value_t = 2)]
    threads: usize,
}

/// How an episode starts, as the sweep names it.
#[derive(Clone, Copy)]
enum Start {
    SlowLeader,
    DrawnLeader,
    Traffic,
}

impl Start {
    const ALL: [Start; 3] = [Start::SlowLeader, Start::DrawnLeader, Start::Traffic];
    fn name(self) -> &'static str {
        match self {
            Start::SlowLeader => "typical_slow_leader",
            Start::DrawnLeader => "typical_drawn_leader",
            Start::Traffic => "traffic",
        }
    }
    fn apply(self, env: &mut EnvConfig) {
        match self {
            Start::SlowLeader | Start::DrawnLeader => {
                env.scenario.start = StartProtocol::Typical;
                env.scenario.leader.desired_speed = match self {
                    Start::SlowLeader => LeaderDesiredSpeed::Start,
                    _ => LeaderDesiredSpeed::Drawn,
                };
            }
            Start::Traffic => env.scenario.start = StartProtocol::Traffic,
        }
    }
}

fn gap_name(g: GapCost) -> &'static str {
    match g {
        GapCost::ShortfallOnly => "shortfall_only",
        GapCost::Capped => "capped",
        GapCost::Uncapped => "uncapped",
    }
}

fn bound_name(b: FirstInputBound) -> &'static str {
    match b {
        FirstInputBound::SpeedCap => "speed_cap",
        FirstInputBound::Free => "free",
    }
}

#[derive(serde::Serialize)]
struct Row {
    gap_cost: &'static str,
    first_input: &'static str,
    min_change_interval_s: f64,
    terminal_lookahead_s: f64,
    start: &'static str,
    density: f64,
    episodes: usize,
    collisions: usize,
    avg_speed: f64,
    lane_changes: usize,
    reward: f64,
    jerk_rms_mean: f64,
    jerk_rms_max: f64,
    pass_rate: f64,
    max_lane_changes: usize,
    min_lane_change_interval_s: Option<f64>,
    cap_intervention_rate: f64,
    paper_speed: f64,
    paper_lane_changes: f64,
    /// See [`score`].
    score: f64,
}

/// Distance to the paper's MPC row and Figure 5: 0.3 m/s of speed, the paper's own count of lane
/// changes, one collision in ten, 1% of steps clipped by the cap and 1.5 m/s³ of mean RMS jerk
/// each count as 1.
fn score(s: &Summary, paper_speed: f64, paper_changes: f64) -> f64 {
    (s.avg_speed.mean - paper_speed).abs() / 0.3
        + (s.lane_changes_total as f64 - paper_changes).abs() / paper_changes
        + 10.0 * s.collisions as f64
        + s.behaviour.cap_intervention_rate / 0.01
        + s.behaviour.jerk_rms_mean / 1.5
}

fn evaluate(
    args: &Args,
    env: &EnvConfig,
    labels: (&'static str, &'static str, &'static str),
) -> Result<Row, String> {
    let density = env.sim.flow.rate;
    let seeds: Vec<u64> = (0..args.episodes)
        .map(|i| episode_seed(args.seed, density, i))
        .collect();
    let make = || controllers::build("tlacc", env, None);
    let res = run_episodes(env, &make, &seeds, args.threads).map_err(|e| e.to_string())?;
    let s = Summary::from_episodes(&res).map_err(|e| e.to_string())?;
    let paper = paper_row("tlacc", density).ok_or(format!("no paper row at {density}"))?;
    let paper_changes = paper.lane_changes as f64 * args.episodes as f64 / 100.0;
    Ok(Row {
        gap_cost: labels.0,
        first_input: labels.1,
        min_change_interval_s: env.mpc.min_change_interval_s,
        terminal_lookahead_s: env.mpc.tlacc.mpc.terminal_lookahead_s,
        start: labels.2,
        density,
        episodes: s.episodes,
        collisions: s.collisions,
        avg_speed: s.avg_speed.mean,
        lane_changes: s.lane_changes_total,
        reward: s.reward.mean,
        jerk_rms_mean: s.behaviour.jerk_rms_mean,
        jerk_rms_max: s.behaviour.jerk_rms_max,
        pass_rate: s.behaviour.pass_rate,
        max_lane_changes: s.behaviour.max_lane_changes,
        min_lane_change_interval_s: s.behaviour.min_lane_change_interval_s,
        cap_intervention_rate: s.behaviour.cap_intervention_rate,
        paper_speed: paper.avg_speed,
        paper_lane_changes: paper_changes,
        score: score(&s, paper.avg_speed, paper_changes),
    })
}

fn run(args: &Args) -> Result<(), String> {
    if args.episodes == 0 {
        return Err("--episodes must be at least 1".into());
    }
    let mut rows = Vec::new();
    let mut best: Option<(f64, EnvConfig, (&str, &str, &str))> = None;
    for gap in [GapCost::ShortfallOnly, GapCost::Capped, GapCost::Uncapped] {
        // The hold and the terminal cost only matter where TLACC changes lanes and follows
        // without riding the cap, which only the shortfall reading does.
        let (holds, lookaheads): (&[f64], &[f64]) = if gap == GapCost::ShortfallOnly {
            (&[3.0, 0.0], &[0.0, 1.0, 2.0, 3.0])
        } else {
            (&[3.0], &[0.0])
        };
        let combos = [FirstInputBound::SpeedCap, FirstInputBound::Free]
            .into_iter()
            .flat_map(|b| holds.iter().map(move |&h| (b, h)))
            .flat_map(|(b, h)| lookaheads.iter().map(move |&t| (b, h, t)));
        for (bound, hold, lookahead) in combos {
            for start in Start::ALL {
                let mut env = EnvConfig::with_density(TABLE3_DENSITY);
                env.reward.gap_cost = gap;
                env.mpc.first_input = bound;
                env.mpc.min_change_interval_s = hold;
                env.mpc.tlacc.mpc.terminal_lookahead_s = lookahead;
                start.apply(&mut env);
                env.validate().map_err(|e| e.to_string())?;
                let labels = (gap_name(gap), bound_name(bound), start.name());
                let row = evaluate(args, &env, labels)?;
                eprintln!(
                    "{:>15} {:>9} hold {hold} terminal {lookahead} {:>21}: {:.2} m/s, {:>3} \
                     changes, {} collisions, jerk rms {:.2}, pass {:.2}, cap {:.4}, score {:.2}",
                    labels.0,
                    labels.1,
                    labels.2,
                    row.avg_speed,
                    row.lane_changes,
                    row.collisions,
                    row.jerk_rms_mean,
                    row.pass_rate,
                    row.cap_intervention_rate,
                    row.score
                );
                if best.as_ref().is_none_or(|(s, _, _)| row.score < *s) {
                    best = Some((row.score, env, labels));
                }
                rows.push(row);
            }
        }
    }
    let (_, best_env, labels) = best.ok_or("no setting ran")?;
    eprintln!(
        "closest to the paper's MPC at 0.11: gap_cost {}, first_input {}, min_change_interval_s \
         {}, terminal_lookahead_s {}, start {}",
        labels.0,
        labels.1,
        best_env.mpc.min_change_interval_s,
        best_env.mpc.tlacc.mpc.terminal_lookahead_s,
        labels.2
    );
    let best_row = rows
        .iter()
        .filter(|r| r.density == TABLE3_DENSITY)
        .min_by(|a, b| a.score.total_cmp(&b.score))
        .ok_or("no row")?;
    let scale = best_env.reward.scale(best_env.sim.dt);
    eprintln!(
        "its mean cost {:.4} at scale {scale}; the paper's MPC cost {} at 0.11 needs scale {:.4} \
         ({:.4} per second)",
        best_row.reward,
        paper_row("tlacc", TABLE3_DENSITY).map_or(f64::NAN, |p| p.reward),
        scale * paper_row("tlacc", TABLE3_DENSITY).map_or(f64::NAN, |p| p.reward) / best_row.reward,
        scale * paper_row("tlacc", TABLE3_DENSITY).map_or(f64::NAN, |p| p.reward)
            / best_row.reward
            / best_env.sim.dt,
    );
    for &d in &args.check_densities {
        let mut env = best_env;
        env.sim.flow.rate = d;
        let row = evaluate(args, &env, labels)?;
        eprintln!(
            "  check at {d}: {:.2} m/s (paper {:.2}), {} changes (paper {}), {} collisions",
            row.avg_speed,
            row.paper_speed,
            row.lane_changes,
            row.paper_lane_changes,
            row.collisions
        );
        rows.push(row);
    }
    if let Some(dir) = args.out.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let mut w = csv::Writer::from_path(&args.out).map_err(|e| e.to_string())?;
    for r in &rows {
        w.serialize(r).map_err(|e| e.to_string())?;
    }
    w.flush().map_err(|e| e.to_string())?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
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
