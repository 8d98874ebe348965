//! The main job: PASAC against TLACC-MPC (and the ACC-only and rule-based baselines) under the same
//! reward and the same traffic, reproducing the paper's Tables 3-4 and Figures 3-6.
//!
//! ```text
//! cargo run --release --example compare
//! cargo run --release --example compare -- --controllers tlacc,acc --densities 0.11 --episodes 20
//! cargo run --release --example compare -- --config configs/eval/typical-start.toml --controllers tlacc --densities 0.11
//! cargo run --release --example compare -- --config configs/eval/capped-gaps.toml --safety-checks off --checkpoint checkpoints/no-safety-checks/seed1/final.pasac
//! ```
//!
//! Writes into `--out` (default `results/`, `results/sumo/` with `--backend sumo`; a folder
//! whose `results.json` holds a run with other settings is refused unless `--overwrite`; every
//! file is staged and renamed into place at the end, `results.json` last): `table3.csv`, `table4.csv`, `results.json` (schema in
//! `lanechange_eval::report`), `fig3_training.png`, `fig4_speed.png`, `fig5_accel_jerk.png`,
//! `fig6_gap_lateral.png`, `timings.json` (this run's decision times, kept out of
//! `results.json` so that a rerun leaves it unchanged), the figures' episode as a clip, `typical_scenario.gif` (PASAC above, TLACC below, a frame every
//! 0.2 s), and the figures' data: `typical_scenario.csv` (Figs. 4-6; PASAC is the
//! first checkpoint, MPC is TLACC) and `training_curves.csv` (Fig. 3). PASAC checkpoints default to `checkpoints/seed*/final.pasac` (made by
//! `cargo run --release --example train`); `--train` trains them first.

mod output;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use lanechange::eval::env::{BackendKind, EnvConfig, LaneChangeEnv};
use lanechange::eval::metrics::{SeedAggregate, Summary, paired_differences};
use lanechange::eval::plots::{self, Fig6Options, NamedTrace, TrainingRun};
use lanechange::eval::record::{EpisodeResult, TrainLogRow};
use lanechange::eval::report::{
    self, CheckpointRecord, DensitySeeds, ResultsFile, Settings, TableOptions,
};
use lanechange::eval::rows::{PasacRow, default_rows, parse_rows};
use lanechange::eval::runner::{episode_seed, run_episode, run_episodes};
use lanechange::eval::train::{TrainConfig, read_log, train};
use lanechange::eval::video;
use lanechange::eval::{ControllerId, ControllerKind, Density};
use lanechange::eval::{controllers, ensemble};
use lanechange::traffic_sim::{SafetyChecks, StartProtocol};

#[derive(Parser)]
#[command(about = "Compare PASAC with TLACC-MPC and baselines (the paper's Tables 3-4, Figs. 3-6)")]
struct Args {
    /// Controllers, comma separated (pasac, tlacc, acc, rule; mpc is tlacc).
    #[arg(long, default_value = "pasac,tlacc,acc,rule", value_delimiter = ',')]
    controllers: Vec<ControllerKind>,
    /// Traffic densities in veh/s, comma separated.
    #[arg(long, default_value = "0.11,0.05,0.20", value_delimiter = ',')]
    densities: Vec<f64>,
    /// Test episodes per controller and density.
    #[arg(long, default_value_t = 100)]
    episodes: usize,
    /// PASAC rows, comma separated: `NAME=GLOB` (a row named NAME, `pasac` or `pasac-<suffix>`,
    /// one checkpoint per training seed) or a plain path or glob (the `pasac` row). Default:
    /// every row of `lanechange_eval::rows::DEFAULT_ROWS` whose checkpoints exist (`pasac` from
    /// checkpoints/seed*/final.pasac, `pasac-tuned` from checkpoints/tuned-r25/seed*/final.pasac).
    #[arg(long, value_delimiter = ',')]
    checkpoint: Vec<String>,
    /// Output directory (default `results/` for the embedded backend, `results/sumo/` for SUMO).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write over a `results.json` in `--out` whose settings differ from this run's (refused
    /// otherwise, before any work).
    #[arg(long)]
    overwrite: bool,
    /// TOML file with `EnvConfig` fields (road, traffic, reward, scenario, `[mpc]`, ...).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Base seed of the evaluation episodes.
    #[arg(long, default_value_t = 2024)]
    seed: u64,
    /// Worker threads.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Train three PASAC seeds (300,000 steps each) into checkpoints/ first.
    #[arg(long)]
    train: bool,
    /// Traffic simulator: `embedded` (default) or `sumo` (needs `--features sumo`).
    #[arg(long, default_value = "embedded")]
    backend: BackendKind,
    /// Episodes per density for the long-run collision rate of PASAC and MPC (the first
    /// `--episodes` of them are the table's); 0 or at most `--episodes` skips it.
    #[arg(long, default_value_t = 500)]
    collision_episodes: usize,
    /// SUMO's TraCI safety checks on every controller's commands (the ego's speed capped at the
    /// Krauss safe speed, lane changes into unsafe gaps dropped): `on` (the default, as SUMO
    /// runs a TraCI-driven vehicle by default) or `off` (every command carried out as given). Overrides
    /// `safety` in `--config`.
    #[arg(long, value_parser = ["on", "off"])]
    safety_checks: Option<String>,
}

/// Controllers whose collision rate is also measured over `--collision-episodes`: the two the
/// paper compares (the baselines would double the run time).
const LONG_RUN: [ControllerKind; 2] = [ControllerKind::Pasac, ControllerKind::Tlacc];

/// The `train_config.json` that `train` wrote beside `checkpoint`: `None` without one, an error
/// naming the file when it does not parse.
fn trained_config(checkpoint: &Path) -> Option<Result<TrainConfig, String>> {
    lanechange::eval::train::trained_config(checkpoint)
        .map_err(|e| e.to_string())
        .transpose()
}

/// A checkpoint trained with other safety checks than the evaluation's is legitimate (to see
/// what the checks do to a policy) but easy to do by accident: say so. `train` writes
/// `train_config.json` beside its checkpoints; without one there is nothing to compare.
fn warn_if_trained_otherwise(checkpoint: &Path, env: &EnvConfig) {
    // The observation reading is the learner's own: the policy is fed as it was trained.
    let differs = |trained: &EnvConfig| {
        EnvConfig {
            obs: env.obs,
            ..*trained
        } != *env
    };
    match trained_config(checkpoint) {
        Some(Ok(cfg)) if differs(&cfg.env) && cfg.env.safety == env.safety => eprintln!(
            "note: {} was trained under another environment than it is evaluated in (its \
             train_config.json)",
            checkpoint.display()
        ),
        Some(Ok(cfg)) if cfg.env.safety != env.safety => eprintln!(
            "warning: {} was trained with safety checks {:?} but is evaluated with {:?} \
             (--safety-checks)",
            checkpoint.display(),
            cfg.env.safety,
            env.safety
        ),
        Some(Ok(_)) | None => {}
        Some(Err(e)) => eprintln!("warning: {e}"),
    }
}

fn run(args: &Args) -> Result<(), String> {
    let densities: Vec<Density> = args
        .densities
        .iter()
        .map(|&d| Density::new(d).map_err(|e| format!("--densities: {e}")))
        .collect::<Result<_, _>>()?;
    if args.episodes == 0 {
        return Err("--episodes must be at least 1".into());
    }
    let base: EnvConfig = match &args.config {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            toml::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))?
        }
        None => EnvConfig::default(),
    };
    let mut base = base;
    base.backend = args.backend;
    match args.safety_checks.as_deref() {
        Some("on") => base.safety = SafetyChecks::on(),
        Some(_) => base.safety = SafetyChecks::default(),
        None => {}
    }
    for &d in &args.densities {
        let mut cfg = base;
        cfg.sim.flow.rate = d;
        cfg.validate().map_err(|e| format!("density {d}: {e}"))?;
    }
    if args.train {
        for seed in 1..=3u64 {
            let out = PathBuf::from(format!("checkpoints/seed{seed}"));
            let cfg = TrainConfig {
                seed,
                env: base,
                ..TrainConfig::default()
            };
            eprintln!("training seed {seed} into {}", out.display());
            train(&cfg, &out, |_| {}, |_| {}).map_err(|e| e.to_string())?;
        }
    }
    let mut pasac_rows = if args.checkpoint.is_empty() {
        let here = default_rows(Path::new("")).map_err(|e| e.to_string())?;
        if here.is_empty() {
            // Run from another directory: the committed checkpoints of the package it was
            // built from, said aloud.
            let root = Path::new(env!("CARGO_MANIFEST_DIR"));
            let there = default_rows(root).map_err(|e| e.to_string())?;
            if !there.is_empty() {
                eprintln!(
                    "note: no checkpoints/ here; using those under {}",
                    root.display()
                );
            }
            there
        } else {
            here
        }
    } else {
        parse_rows(&args.checkpoint).map_err(|e| format!("--checkpoint: {e}"))?
    };
    let mut kinds = args.controllers.clone();
    if kinds.contains(&ControllerKind::Pasac) {
        if pasac_rows.is_empty() {
            eprintln!(
                "note: no PASAC checkpoint found (checkpoints/seed*/final.pasac); run with --train or `cargo run --release --example train`; skipping pasac"
            );
            kinds.retain(|&n| n != ControllerKind::Pasac);
        }
        for c in pasac_rows.iter().flat_map(|r| &r.checkpoints) {
            controllers::load_pasac(c, &base).map_err(|e| format!("{}: {e}", c.display()))?;
            if ensemble::is_manifest(c) {
                let manifest = ensemble::EnsembleManifest::read(c).map_err(|e| e.to_string())?;
                for m in &manifest.members {
                    warn_if_trained_otherwise(m, &base);
                }
            } else {
                warn_if_trained_otherwise(c, &base);
            }
        }
    } else {
        pasac_rows.clear();
    }
    // Every row the run evaluates, in the tables' order, each with its checkpoints (`None` for
    // the MPC controllers).
    let mut rows: Vec<(ControllerId, Vec<Option<PathBuf>>)> = Vec::new();
    for &kind in &kinds {
        if kind == ControllerKind::Pasac {
            rows.extend(
                pasac_rows
                    .iter()
                    .map(|r| (r.id, r.checkpoints.iter().cloned().map(Some).collect())),
            );
        } else {
            rows.push((kind.into(), vec![None]));
        }
    }
    let names: Vec<ControllerId> = rows.iter().map(|(id, _)| *id).collect();
    let checkpoints: Vec<PathBuf> = pasac_rows
        .iter()
        .flat_map(|r| r.checkpoints.iter().cloned())
        .collect();
    let out = args.out.clone().unwrap_or_else(|| match args.backend {
        BackendKind::Embedded => PathBuf::from("results"),
        BackendKind::Sumo => PathBuf::from("results/sumo"),
    });
    if !args.overwrite {
        let first_seed = densities
            .first()
            .map(|d| episode_seed(args.seed, d.get(), 0));
        let ours = output::identity(&serde_json::json!({
            "episodes": args.episodes,
            "densities": densities,
            "controllers": names,
            "traffic_backend": args.backend.name(),
            "safety_checks": base.safety,
            "env": base,
            "eval_seeds": [{"seeds": [first_seed]}],
            "checkpoints": checkpoints
                .iter()
                .map(|c| serde_json::json!({"path": c.display().to_string()}))
                .collect::<Vec<_>>(),
        }));
        output::refuse_other_run(&out, &ours)?;
    }
    // Every file goes to the staging folder and into `out` at the end, results.json last.
    let staging = output::Staging::new(&out)?;
    let stage = staging.dir();
    let jobs = densities.len() * rows.iter().map(|(_, c)| c.len()).sum::<usize>();
    let bar = ProgressBar::new(jobs as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} runs  {elapsed}  {msg}")
            .map_err(|e| e.to_string())?,
    );
    let mut all: Vec<EpisodeResult> = Vec::new();
    let mut long_run: Vec<EpisodeResult> = Vec::new();
    let mut per_seed: Vec<Summary> = Vec::new();
    for &density in &densities {
        let mut env = base;
        env.sim.flow.rate = density.get();
        let seeds: Vec<u64> = (0..args.episodes)
            .map(|i| episode_seed(args.seed, density.get(), i))
            .collect();
        for (name, ckpts) in &rows {
            for ckpt in ckpts.iter().map(Option::as_deref) {
                bar.set_message(format!("{name} at {density} veh/s"));
                let make = || controllers::build(name.kind(), &env, ckpt);
                let mut res =
                    run_episodes(&env, &make, &seeds, args.threads).map_err(|e| e.to_string())?;
                let ckpt_name = ckpt.map(|p| p.display().to_string());
                for r in &mut res {
                    r.checkpoint.clone_from(&ckpt_name);
                    r.controller = *name;
                }
                if name.kind() == ControllerKind::Pasac {
                    per_seed.push(Summary::from_episodes(&res).map_err(|e| e.to_string())?);
                }
                if LONG_RUN.contains(&name.kind()) && args.collision_episodes > args.episodes {
                    bar.set_message(format!("{name} at {density} veh/s, long run"));
                    let extra: Vec<u64> = (args.episodes..args.collision_episodes)
                        .map(|i| episode_seed(args.seed, density.get(), i))
                        .collect();
                    let mut more = run_episodes(&env, &make, &extra, args.threads)
                        .map_err(|e| e.to_string())?;
                    for r in &mut more {
                        r.checkpoint.clone_from(&ckpt_name);
                        r.controller = *name;
                    }
                    long_run.extend(res.iter().chain(&more).map(|r| EpisodeResult {
                        decision_ns: Vec::new(),
                        trace: None,
                        ..r.clone()
                    }));
                }
                all.extend(res);
                bar.inc(1);
            }
        }
    }
    bar.finish_and_clear();
    let summaries = lanechange::eval::metrics::summarize(&all);
    let opts = TableOptions {
        paired: paired_differences(&all, report::MPC_CONTROLLER),
        ..TableOptions::default()
    };
    if densities.contains(&report::TABLE3_DENSITY) {
        println!(
            "Table 3: {} test episodes at 0.11 veh/s\n{}",
            args.episodes,
            report::render_table3(&summaries, report::TABLE3_DENSITY, &opts)
        );
        report::write_table3_csv(
            &stage.join("table3.csv"),
            &summaries,
            report::TABLE3_DENSITY,
            &opts,
        )
        .map_err(|e| e.to_string())?;
    }
    let t4: Vec<Density> = densities
        .iter()
        .copied()
        .filter(|&d| d != report::TABLE3_DENSITY)
        .collect();
    if !t4.is_empty() {
        println!(
            "Table 4: generalisation, {} episodes per density\n{}",
            args.episodes,
            report::render_table4(&summaries, &t4, &opts)
        );
        report::write_table4_csv(&stage.join("table4.csv"), &summaries, &t4, &opts)
            .map_err(|e| e.to_string())?;
    }
    let mut aggregates = Vec::new();
    for row in &pasac_rows {
        for &d in &densities {
            let group: Vec<Summary> = per_seed
                .iter()
                .filter(|s| s.density == d && s.controller == row.id)
                .cloned()
                .collect();
            if group.len() > 1 {
                aggregates.push(SeedAggregate::from_summaries(&group).map_err(|e| e.to_string())?);
            }
        }
    }
    if !aggregates.is_empty() {
        println!(
            "PASAC across {} training seeds\n{}",
            checkpoints.len(),
            report::render_seed_table(&aggregates, &summaries, &opts)
        );
    }
    let collision_rates = report::collision_rows(&long_run);
    if !collision_rates.is_empty() {
        println!(
            "Collision rate over {} episodes per density (PASAC pooled over its training seeds)\n{}",
            args.collision_episodes,
            report::render_collision_table(&collision_rates)
        );
    }
    println!(
        "Behaviour (PASAC pooled over its training seeds)\n{}",
        report::render_behaviour_table(&summaries)
    );
    println!(
        "Mean episode reward by term (PASAC pooled over its training seeds)\n{}",
        report::render_terms_table(&all)
    );
    let compute = report::compute_rows(&all);
    println!(
        "Per-decision compute time (this run)\n{}",
        report::render_compute_table(&compute)
    );
    let checkpoint_records = checkpoints
        .iter()
        .map(|c| {
            let seed = trained_config(c).and_then(Result::ok).map(|cfg| cfg.seed);
            CheckpointRecord::from_file(c, seed).map_err(|e| e.to_string())
        })
        .collect::<Result<Vec<_>, _>>()?;
    let settings = Settings {
        eval_seeds: densities
            .iter()
            .map(|&density| DensitySeeds {
                density,
                seeds: (0..args.episodes)
                    .map(|i| episode_seed(args.seed, density.get(), i))
                    .collect(),
            })
            .collect(),
        // The seed each checkpoint was trained with, from its `train_config.json`.
        training_seeds: checkpoint_records
            .iter()
            .filter_map(|c| c.training_seed)
            .collect(),
        episodes: args.episodes,
        densities: densities.clone(),
        controllers: names.clone(),
        backend: "ndarray".into(),
        traffic_backend: args.backend.name().into(),
        safety_checks: base.safety,
        collision_episodes: if collision_rates.is_empty() {
            0
        } else {
            args.collision_episodes
        },
        checkpoints: checkpoint_records,
        env: Some(base),
    };
    let mut results = ResultsFile::new(settings, &all, aggregates);
    results.collision_rates = collision_rates;
    // Timings differ from run to run: they go to `timings.json` (not committed), so that
    // rerunning a committed command leaves `results.json` as it was.
    let timings = results.take_timings();
    report::write_results_json(&stage.join("results.json"), &results).map_err(|e| e.to_string())?;
    let timings_path = stage.join("timings.json");
    let json = serde_json::to_string_pretty(&timings).map_err(|e| e.to_string())?;
    std::fs::write(&timings_path, json).map_err(|e| format!("{}: {e}", timings_path.display()))?;
    // The figures follow one PASAC row: the tuned one when it is evaluated, else the first.
    let shown = pasac_rows
        .iter()
        .find(|r| r.id.name() == "pasac-tuned")
        .or(pasac_rows.first());
    figures(args, stage, &base, shown, &summaries)?;
    staging.commit()?;
    eprintln!(
        "wrote tables, results.json and figures to {}",
        out.display()
    );
    Ok(())
}

/// Figs. 3-6: the training curves and the typical scenario (seed of the first 0.11 episode).
fn figures(
    args: &Args,
    out: &Path,
    base: &EnvConfig,
    shown: Option<&PasacRow>,
    summaries: &[Summary],
) -> Result<(), String> {
    let checkpoints = shown.map_or(&[][..], |r| r.checkpoints.as_slice());
    // The paper names its typical initial condition for the illustrated episode: the figures
    // start there whatever protocol the tables' episodes use.
    let mut env_cfg = *base;
    env_cfg.sim.flow.rate = report::TABLE3_DENSITY.get();
    env_cfg.scenario.start = StartProtocol::Typical;
    let seed = episode_seed(args.seed, report::TABLE3_DENSITY.get(), 0);
    let mut env = LaneChangeEnv::new(env_cfg, seed).map_err(|e| e.to_string())?;
    let mut traces: Vec<(String, EpisodeResult)> = Vec::new();
    let mut which: Vec<(ControllerId, Option<&Path>)> = vec![(ControllerId::TLACC, None)];
    if let (Some(row), Some(c)) = (shown, checkpoints.first()) {
        which.insert(0, (row.id, Some(c.as_path())));
    }
    let which_again = which.clone();
    for (id, ckpt) in which {
        let mut ctrl = controllers::build(id.kind(), &env_cfg, ckpt).map_err(|e| e.to_string())?;
        let r = run_episode(&mut env, ctrl.as_mut(), seed, true).map_err(|e| e.to_string())?;
        traces.push((id.label(), r));
    }
    let named: Vec<NamedTrace<'_>> = traces
        .iter()
        .filter_map(|(n, r)| {
            r.trace
                .as_deref()
                .map(|steps| NamedTrace { name: n, steps })
        })
        .collect();
    write_typical_csv(&out.join("typical_scenario.csv"), &traces)?;
    typical_clip(
        &out.join("typical_scenario.gif"),
        &env_cfg,
        seed,
        &which_again,
    )?;
    plots::plot_speed(&out.join("fig4_speed.png"), &named).map_err(|e| e.to_string())?;
    plots::plot_accel_jerk(&out.join("fig5_accel_jerk.png"), &named).map_err(|e| e.to_string())?;
    plots::plot_gap_and_lateral(
        &out.join("fig6_gap_lateral.png"),
        &named,
        &Fig6Options::default(),
    )
    .map_err(|e| e.to_string())?;
    let logs: Vec<(String, Vec<_>)> = checkpoints
        .iter()
        .filter_map(|c| {
            let log = c.parent()?.join("train_log.csv");
            let rows = read_log(&log).ok()?;
            Some((
                c.parent()?.file_name()?.to_string_lossy().into_owned(),
                rows,
            ))
        })
        .collect();
    write_training_csv(&out.join("training_curves.csv"), &logs)?;
    if !logs.is_empty() {
        let runs: Vec<TrainingRun<'_>> = logs
            .iter()
            .map(|(l, rows)| TrainingRun { label: l, rows })
            .collect();
        let mpc = summaries
            .iter()
            .find(|s| s.controller == report::MPC_CONTROLLER && s.density == report::TABLE3_DENSITY)
            .map(|s| s.reward.mean);
        plots::plot_training_curve(&out.join("fig3_training.png"), &runs, mpc, 20)
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Frames of `typical_scenario.gif`: one every this many steps (0.2 s).
const CLIP_STRIDE: usize = 2;

/// `typical_scenario.gif`: the figures' episode as a top-down clip, the PASAC row above, TLACC
/// below.
fn typical_clip(
    path: &Path,
    env_cfg: &EnvConfig,
    seed: u64,
    which: &[(ControllerId, Option<&Path>)],
) -> Result<(), String> {
    let mut panels = which
        .iter()
        .map(|(id, ckpt)| {
            let ctrl = controllers::build(id.kind(), env_cfg, *ckpt).map_err(|e| e.to_string())?;
            Ok((id.label(), ctrl))
        })
        .collect::<Result<Vec<_>, String>>()?;
    video::write_episode_clip(path, env_cfg, seed, CLIP_STRIDE, &mut panels)
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// `typical_scenario.csv`: the data of Figures 4-6, one row per step and controller.
fn write_typical_csv(path: &Path, traces: &[(String, EpisodeResult)]) -> Result<(), String> {
    let mut w = csv::Writer::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    w.write_record([
        "controller",
        "time_s",
        "speed",
        "accel",
        "jerk",
        "gap_leader",
        "lateral",
        "lane",
        "lane_change",
    ])
    .map_err(|e| e.to_string())?;
    for (name, r) in traces {
        for s in r.trace.iter().flatten() {
            w.write_record([
                name.clone(),
                format!("{:.1}", s.t),
                s.speed.to_string(),
                s.accel.to_string(),
                s.jerk.to_string(),
                s.gap_leader.to_string(),
                s.lateral.to_string(),
                s.lane.to_string(),
                u8::from(s.lane_change).to_string(),
            ])
            .map_err(|e| e.to_string())?;
        }
    }
    w.flush().map_err(|e| e.to_string())
}

/// `training_curves.csv`: the data of Figure 3, every training episode of every run.
fn write_training_csv(path: &Path, logs: &[(String, Vec<TrainLogRow>)]) -> Result<(), String> {
    let mut w = csv::Writer::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    w.write_record([
        "run",
        "step",
        "episode",
        "episode_reward",
        "episode_steps",
        "q_loss",
        "v_loss",
        "policy_loss",
        "entropy",
        "q_mean",
        "collided",
    ])
    .map_err(|e| e.to_string())?;
    for (run, rows) in logs {
        for r in rows {
            w.write_record([
                run.clone(),
                r.step.to_string(),
                r.episode.to_string(),
                r.episode_reward.to_string(),
                r.episode_steps.to_string(),
                r.q_loss.to_string(),
                r.v_loss.to_string(),
                r.policy_loss.to_string(),
                r.entropy.to_string(),
                r.q_mean.to_string(),
                u8::from(r.collided).to_string(),
            ])
            .map_err(|e| e.to_string())?;
        }
    }
    w.flush().map_err(|e| e.to_string())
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
