//! Cheap regression tests of the learner on the lane-change task (issue 27), each a short
//! training run on a fixed seed:
//! - the default row's config (`configs/tuned-round25.toml`: the learner's acceleration a
//!   correction of the current lane's MPC, its lane decision its own) at 20,000 decisions must
//!   learn to leave slow leaders: the speed term on validation traffic falls well below the MPC
//!   alone's, which is what its untrained policy drives (inside the dead zone, keeping its lane);
//! - round 2's config (`configs/tuned.toml`, the default row's until session 30; its action the
//!   change of acceleration) at 24,000 steps must learn the speed term on the empty road. On the
//!   empty road from 12.89 m/s its untrained policy (an action about 0 at initialisation) stays
//!   near 12.89 m/s, 1 m/s below the set speed for the whole road; a policy that has learned the
//!   speed term closes most of that gap.

use lanechange::eval::controllers::{Controller, PasacController};
use lanechange::eval::env::EnvConfig;
use lanechange::eval::probe::settle;
use lanechange::eval::runner::{episode_seed, run_episodes};
use lanechange::eval::train::{TrainConfig, train};

/// `configs/<name>` at `steps`, trained on `seed` with a checkpoint every 1,000 into a fresh
/// temporary folder.
fn train_config(name: &str, steps: u64, seed: u64) -> std::path::PathBuf {
    let path = format!("{}/configs/{name}", env!("CARGO_MANIFEST_DIR"));
    let mut cfg: TrainConfig = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    cfg.steps = steps;
    cfg.seed = seed;
    cfg.checkpoint_every = 1_000;
    let out = std::env::temp_dir().join(format!(
        "lanechange-learner-{}-{}",
        name.replace(['/', '.'], "-"),
        std::process::id()
    ));
    train(&cfg, &out, |_| {}, |_| {}).unwrap();
    out
}

/// The mean speed term and total reward of `checkpoint` over 20 validation episodes at 0.11
/// veh/s (base seed 777, as the tuning's; never the test seeds).
fn validation_speed_term(checkpoint: &std::path::Path, env: &EnvConfig) -> (f64, f64) {
    let seeds: Vec<u64> = (0..20).map(|i| episode_seed(777, 0.11, i)).collect();
    let make = || -> lanechange::eval::error::Result<Box<dyn Controller>> {
        Ok(Box::new(PasacController::load(checkpoint, env)?))
    };
    let episodes = run_episodes(env, &make, &seeds, 2).unwrap();
    let n = episodes.len() as f64;
    (
        episodes.iter().map(|e| e.terms.speed).sum::<f64>() / n,
        episodes.iter().map(|e| e.total_reward).sum::<f64>() / n,
    )
}

/// Regression test of the default row's learner: 20,000 decisions on seed 11 (about 45 s in
/// release on one core). Measured when written: the speed term -71.21 at 1,000 decisions (the
/// MPC alone's, to the digit), -47.50 at 20,000; below -63.5 at every checkpoint from 12,000 on.
#[test]
fn twenty_thousand_decisions_of_the_tuned_config_learn_to_leave_slow_leaders() {
    let out = train_config("tuned-round25.toml", 20_000, 11);
    let env = EnvConfig::default();
    let (early_speed, _) = validation_speed_term(&out.join("checkpoint_1000.pasac"), &env);
    let (late_speed, late_total) = validation_speed_term(&out.join("final.pasac"), &env);
    let _ = std::fs::remove_dir_all(&out);
    // The terms are costs (<= 0): falling means closer to 0.
    assert!(
        early_speed < -50.0,
        "the early policy already holds the set speed behind the slow leaders: {early_speed}"
    );
    assert!(
        late_speed > 0.8 * early_speed,
        "speed term {early_speed} at 1k decisions, {late_speed} at 20k"
    );
    assert!(late_total.is_finite());
}

/// Mean `|v - v_safe|` over the empty-road run from 12.89 m/s, m/s.
fn mean_speed_error(checkpoint: &std::path::Path, env: &EnvConfig) -> f64 {
    let mut pasac = PasacController::load(checkpoint, env).unwrap();
    let v_safe = env.reward.weights.v_safe;
    let s = settle(&mut pasac, env, 12.89, v_safe, 0.1).unwrap();
    s.speeds.iter().map(|v| (v - v_safe).abs()).sum::<f64>() / s.speeds.len() as f64
}

#[test]
fn twenty_four_thousand_steps_of_the_tuned_config_learn_the_speed_term() {
    let out = train_config("tuned.toml", 24_000, 11);
    let env = EnvConfig::default();
    // The first checkpoint is at step 1,000, after only 500 updates.
    let early = mean_speed_error(&out.join("checkpoint_1000.pasac"), &env);
    let late = mean_speed_error(&out.join("final.pasac"), &env);
    let _ = std::fs::remove_dir_all(&out);
    assert!(
        early > 0.5,
        "the early policy is already near the set speed: {early}"
    );
    assert!(
        late < 0.5 * early,
        "speed error {early} m/s at 1k steps, {late} at 24k"
    );
}
