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
//!   or 3 s); with the cap-aware first input and the hold, also a bound on the planned jerk
//!   (`mpc.tlacc.mpc.max_jerk`: 0 = none, the paper's; 2.5 or 5 m/s³) and a filtered estimate
//!   of the leader's speed (`mpc.leader_speed_filter_s`: 0 = the current measurement, the
//!   paper's; 1 s),
//!
//! scored against the paper's MPC row of Table 3 (13.95 m/s, 25 lane changes in 100 episodes,
//! no collision), Figure 5's "smooth motion" (RMS jerk, the safe-speed cap clipping the
//! command, and the share of the figure's own protocol, the typical start behind the slow
//! leader, whose episode jerk RMS exceeds 1.5 m/s³) and Figure 6's change into a free lane
//! before the gap reaches d_safe. The best setting is then run at 0.05 and 0.20 veh/s without
//! retuning. The reward's
//! overall scale does not change TLACC's decisions (every cost term and `j_th` carry it), so the
//! sweep runs at the default scale; the last line reports the scale at which the best setting's
//! mean cost equals the paper's MPC cost at 0.11 veh/s.
//!
//! ```text
//! cargo run --release --example calibrate                 # writes results/calibration.csv
//! ```
//!
//! Every other field is the default `EnvConfig` (safety checks on). results/README.md,
//! "Calibration on the MPC", discusses the table.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use lanechange::eval::controllers::{self, Controller, TlaccController};
use lanechange::eval::env::{EnvConfig, FirstInputBound, LaneChangeEnv};
use lanechange::eval::metrics::Summary;
use lanechange::eval::report::{PaperRow, TABLE3_DENSITY, paper_row};
use lanechange::eval::reward::{GapCost, RewardConfig};
use lanechange::eval::runner::{episode_seed, run_episodes};
use lanechange::eval::{ControllerId, ControllerKind, Density};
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

/// A row's names of its gap cost, first-input bound and start protocol.
type Labels = (&'static str, &'static str, &'static str);

/// One combination of the readings that reach the MPC (all but the start protocol).
#[derive(Clone, Copy)]
struct Setting {
    gap: GapCost,
    bound: FirstInputBound,
    hold: f64,
    lookahead: f64,
    max_jerk: f64,
    filter: f64,
}

impl Setting {
    fn apply(self, env: &mut EnvConfig) {
        env.reward.gap_cost = self.gap;
        env.mpc.first_input = self.bound;
        env.mpc.min_change_interval_s = self.hold;
        env.mpc.tlacc.mpc.terminal_lookahead_s = self.lookahead;
        env.mpc.tlacc.mpc.max_jerk = self.max_jerk;
        env.mpc.leader_speed_filter_s = self.filter;
    }
}

/// The sweep: every gap reading with both first-input bounds; for the shortfall reading (the
/// only one under which TLACC changes lanes and follows without riding the cap) also the hold
/// and the terminal cost, and, with the cap-aware first input and the hold, the jerk bound and
/// the leader-speed filter.
fn settings() -> Vec<Setting> {
    let mut out = Vec::new();
    let base = |gap, bound, hold, lookahead| Setting {
        gap,
        bound,
        hold,
        lookahead,
        max_jerk: 0.0,
        filter: 0.0,
    };
    for gap in [GapCost::ShortfallOnly, GapCost::Capped, GapCost::Uncapped] {
        let (holds, lookaheads): (&[f64], &[f64]) = if gap == GapCost::ShortfallOnly {
            (&[3.0, 0.0], &[0.0, 1.0, 2.0, 3.0])
        } else {
            (&[3.0], &[0.0])
        };
        for bound in [FirstInputBound::SpeedCap, FirstInputBound::Free] {
            for &hold in holds {
                for &lookahead in lookaheads {
                    out.push(base(gap, bound, hold, lookahead));
                }
            }
        }
    }
    for (max_jerk, filter) in [(0.0, 1.0), (2.5, 0.0), (2.5, 1.0), (5.0, 0.0), (5.0, 1.0)] {
        for lookahead in [0.0, 1.0, 2.0, 3.0] {
            out.push(Setting {
                max_jerk,
                filter,
                ..base(
                    GapCost::ShortfallOnly,
                    FirstInputBound::SpeedCap,
                    3.0,
                    lookahead,
                )
            });
        }
    }
    out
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
    max_jerk: f64,
    leader_speed_filter_s: f64,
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
    /// Episodes of this row whose jerk RMS exceeds [`ROUGH_JERK_RMS`].
    rough_episodes: usize,
    /// Figure 6's narrative on an otherwise empty road: the gap to the slow leader (m) at which
    /// TLACC changes into the free lane, empty when it never does ([`free_lane_change_gap`]).
    free_lane_change_gap: Option<f64>,
    /// The same share in this setting's typical start behind the slow leader (Figure 5's
    /// protocol); in the check rows at other densities, the row's own share.
    figure_rough_share: f64,
    paper_speed: f64,
    paper_lane_changes: f64,
    /// See [`score`].
    score: f64,
    /// The reward scale (per second) at which this setting's TLACC cost (collisions aside)
    /// equals the paper's MPC cost at the row's density: the reading scaled as the default is.
    scale_to_paper_mpc: f64,
    /// At that scale, the least cost ([`RewardConfig::cost_lower_bound`]) of an episode with the
    /// paper's PASAC row's speed and lane changes at this density, and its published cost.
    bound_paper_pasac: f64,
    paper_pasac_cost: f64,
    /// The same for the paper's MPC row.
    bound_paper_mpc: f64,
    paper_mpc_cost: f64,
    /// Both paper rows' published costs are at least their bounds under this reading.
    paper_rows_reachable: bool,
    /// TLACC meets issue 11's gates in this setting ([`meets_gates`]).
    tlacc_gates: bool,
}

/// Issue 11's gates on TLACC: no collision, the paper's MPC speed within 0.3 m/s, the cap
/// changing at most 1% of commands, at most 10% of the figure protocol's episodes above
/// [`ROUGH_JERK_RMS`], and Figure 6's change into the free lane before the gap reaches d_safe.
fn meets_gates(r: &Row) -> bool {
    r.collisions == 0
        && (r.avg_speed - r.paper_speed).abs() <= 0.3
        && r.cap_intervention_rate <= 0.01
        && r.figure_rough_share <= 0.10
        && r.free_lane_change_gap.is_some_and(|g| g > 25.0)
}

/// An episode whose jerk RMS exceeds this is not Figure 5's "smooth motion", m/s³ (issue 11's
/// gate).
const ROUGH_JERK_RMS: f64 = 1.5;

/// Distance to the paper's MPC row and Figures 5-6: 0.3 m/s of speed, the paper's own count of
/// lane changes, one collision in ten, 1% of steps clipped by the cap, 1.5 m/s³ of mean RMS jerk
/// and 1% of the figure protocol's episodes above [`ROUGH_JERK_RMS`] each count as 1; a setting
/// that does not change into a free lane before the gap to the slow leader drops below d_safe
/// (Figure 6: "before reaching the 25 m distance") counts as a collision.
fn score(
    s: &Summary,
    paper_speed: f64,
    paper_changes: f64,
    figure_rough_share: f64,
    free_lane_change_gap: Option<f64>,
) -> f64 {
    let d_safe = 25.0;
    (s.avg_speed.mean - paper_speed).abs() / 0.3
        + (s.lane_changes_total as f64 - paper_changes).abs() / paper_changes
        + 10.0 * s.collisions as f64
        + s.behaviour.cap_intervention_rate / 0.01
        + s.behaviour.jerk_rms_mean / 1.5
        + figure_rough_share / 0.01
        + if free_lane_change_gap.is_some_and(|g| g >= d_safe) {
            0.0
        } else {
            10.0
        }
}

/// Figure 6 on an otherwise empty road (flow 0, the typical start behind the slow leader, the
/// same episode as `crates/eval/tests/typical_scenario.rs`): the gap observed on the step
/// before TLACC's first change into the free lane, or `None` when it never changes.
fn free_lane_change_gap(setting: Setting) -> Result<Option<f64>, String> {
    let mut env_cfg = EnvConfig::with_density(0.0);
    setting.apply(&mut env_cfg);
    Start::SlowLeader.apply(&mut env_cfg);
    let mut env = LaneChangeEnv::new(env_cfg, 5).map_err(|e| e.to_string())?;
    let mut tlacc = TlaccController::new(&env_cfg).map_err(|e| e.to_string())?;
    let mut obs = env.observation();
    loop {
        let gap = obs.d_p;
        let step = env
            .step(tlacc.act(&obs).map_err(|e| e.to_string())?)
            .map_err(|e| e.to_string())?;
        if step.info.lane_changed {
            return Ok(Some(gap));
        }
        if step.terminated || step.truncated {
            return Ok(None);
        }
        obs = step.obs;
    }
}

fn evaluate(
    args: &Args,
    env: &EnvConfig,
    labels: (&'static str, &'static str, &'static str),
    figure_rough_share: Option<f64>,
    free_lane_change_gap: Option<f64>,
) -> Result<Row, String> {
    let density = env.sim.flow.rate;
    let seeds: Vec<u64> = (0..args.episodes)
        .map(|i| episode_seed(args.seed, density, i))
        .collect();
    let make = || controllers::build(ControllerKind::Tlacc, env, None);
    let res = run_episodes(env, &make, &seeds, args.threads).map_err(|e| e.to_string())?;
    let s = Summary::from_episodes(&res).map_err(|e| e.to_string())?;
    let key = Density::new(density).map_err(|e| e.to_string())?;
    let paper =
        paper_row(ControllerKind::Tlacc.into(), key).ok_or(format!("no paper row at {density}"))?;
    let paper_changes = paper.lane_changes as f64 * args.episodes as f64 / 100.0;
    let rough_episodes = res.iter().filter(|r| r.jerk_rms > ROUGH_JERK_RMS).count();
    // The figure protocol's own row is its own reference.
    let figure_rough_share =
        figure_rough_share.unwrap_or(rough_episodes as f64 / res.len().max(1) as f64);
    // Table 3's consistency with eq. 15 under this reading: scale it so that TLACC costs what the
    // paper's MPC costs here, then bound the paper's rows from their own figures.
    let collision_part = env.reward.collision * s.collisions as f64 / s.episodes.max(1) as f64;
    let scale_to_paper_mpc =
        env.reward.scale_per_s * paper.reward / (s.reward.mean - collision_part);
    let scaled = RewardConfig {
        scale_per_s: scale_to_paper_mpc,
        ..env.reward
    };
    let distance = env.sim.road.length - env.scenario.ego_position;
    let bound = |p: &PaperRow| {
        scaled.cost_lower_bound(
            p.avg_speed,
            p.lane_changes as f64 / 100.0,
            distance,
            env.sim.road.lane_width,
            env.sim.dt,
        )
    };
    let pasac =
        paper_row(ControllerId::PASAC, key).ok_or(format!("no paper PASAC row at {density}"))?;
    let (bound_paper_pasac, bound_paper_mpc) = (bound(pasac), bound(paper));
    let mut row = Row {
        gap_cost: labels.0,
        first_input: labels.1,
        min_change_interval_s: env.mpc.min_change_interval_s,
        terminal_lookahead_s: env.mpc.tlacc.mpc.terminal_lookahead_s,
        max_jerk: env.mpc.tlacc.mpc.max_jerk,
        leader_speed_filter_s: env.mpc.leader_speed_filter_s,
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
        rough_episodes,
        free_lane_change_gap,
        figure_rough_share,
        paper_speed: paper.avg_speed,
        paper_lane_changes: paper_changes,
        score: score(
            &s,
            paper.avg_speed,
            paper_changes,
            figure_rough_share,
            free_lane_change_gap,
        ),
        scale_to_paper_mpc,
        bound_paper_pasac,
        paper_pasac_cost: -pasac.reward,
        bound_paper_mpc,
        paper_mpc_cost: -paper.reward,
        paper_rows_reachable: -pasac.reward >= bound_paper_pasac
            && -paper.reward >= bound_paper_mpc,
        tlacc_gates: false,
    };
    row.tlacc_gates = meets_gates(&row);
    Ok(row)
}

fn run(args: &Args) -> Result<(), String> {
    if args.episodes == 0 {
        return Err("--episodes must be at least 1".into());
    }
    let mut rows = Vec::new();
    let mut best: Option<(f64, EnvConfig, Setting, Labels)> = None;
    for setting in settings() {
        let free_gap = free_lane_change_gap(setting)?;
        // Start::ALL begins with the figure's protocol, whose rough share scores every start.
        let mut figure_rough_share = None;
        for start in Start::ALL {
            let mut env = EnvConfig::with_density(TABLE3_DENSITY.get());
            setting.apply(&mut env);
            start.apply(&mut env);
            env.validate().map_err(|e| e.to_string())?;
            let labels = (
                gap_name(setting.gap),
                bound_name(setting.bound),
                start.name(),
            );
            let row = evaluate(args, &env, labels, figure_rough_share, free_gap)?;
            figure_rough_share.get_or_insert(row.figure_rough_share);
            eprintln!(
                "{:>15} {:>9} hold {} terminal {} jerk {} filter {} {:>21}: {:.2} m/s, {:>3} \
                 changes, {} collisions, jerk rms {:.2} ({} rough), pass {:.2}, cap {:.4}, \
                 score {:.2}",
                labels.0,
                labels.1,
                setting.hold,
                setting.lookahead,
                setting.max_jerk,
                setting.filter,
                labels.2,
                row.avg_speed,
                row.lane_changes,
                row.collisions,
                row.jerk_rms_mean,
                row.rough_episodes,
                row.pass_rate,
                row.cap_intervention_rate,
                row.score
            );
            if best.as_ref().is_none_or(|(s, ..)| row.score < *s) {
                best = Some((row.score, env, setting, labels));
            }
            rows.push(row);
        }
    }
    let (_, best_env, best_setting, labels) = best.ok_or("no setting ran")?;
    let best_free_gap = free_lane_change_gap(best_setting)?;
    eprintln!(
        "closest to the paper's MPC at 0.11: gap_cost {}, first_input {}, min_change_interval_s \
         {}, terminal_lookahead_s {}, max_jerk {}, leader_speed_filter_s {}, start {}",
        labels.0,
        labels.1,
        best_env.mpc.min_change_interval_s,
        best_env.mpc.tlacc.mpc.terminal_lookahead_s,
        best_env.mpc.tlacc.mpc.max_jerk,
        best_env.mpc.leader_speed_filter_s,
        labels.2
    );
    let best_row = rows
        .iter()
        .filter(|r| r.density == TABLE3_DENSITY.get())
        .min_by(|a, b| a.score.total_cmp(&b.score))
        .ok_or("no row")?;
    let scale = best_env.reward.scale(best_env.sim.dt);
    eprintln!(
        "its mean cost {:.4} at scale {scale}; the paper's MPC cost {} at 0.11 needs scale {:.4} \
         ({:.4} per second)",
        best_row.reward,
        paper_row(ControllerKind::Tlacc.into(), TABLE3_DENSITY).map_or(f64::NAN, |p| p.reward),
        scale
            * paper_row(ControllerKind::Tlacc.into(), TABLE3_DENSITY)
                .map_or(f64::NAN, |p| p.reward)
            / best_row.reward,
        scale
            * paper_row(ControllerKind::Tlacc.into(), TABLE3_DENSITY)
                .map_or(f64::NAN, |p| p.reward)
            / best_row.reward
            / best_env.sim.dt,
    );
    for &d in &args.check_densities {
        let mut env = best_env;
        env.sim.flow.rate = d;
        let row = evaluate(args, &env, labels, None, best_free_gap)?;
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
