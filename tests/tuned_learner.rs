//! A cheap regression test of the learner on the lane-change task (issue 27): 24,000 steps of
//! round 2's tuned config (`configs/tuned.toml`, the default row's until session 30) on a fixed
//! seed must teach the greedy policy the speed term. Round 25's config, the default row's since,
//! drives on the MPC, which holds the set speed from the first step, so it has no speed term to
//! learn and is not the learner this test pins. On the empty road from 12.89 m/s, the untrained policy (its action is the change of
//! acceleration, about 0 at initialisation) stays near 12.89 m/s, 1 m/s below the set speed for
//! the whole road; a policy that has learned the speed term closes most of that gap.

use lanechange::eval::controllers::PasacController;
use lanechange::eval::env::EnvConfig;
use lanechange::eval::probe::settle;
use lanechange::eval::train::{TrainConfig, train};

/// Mean `|v - v_safe|` over the empty-road run from 12.89 m/s, m/s.
fn mean_speed_error(checkpoint: &std::path::Path, env: &EnvConfig) -> f64 {
    let mut pasac = PasacController::load(checkpoint, env).unwrap();
    let v_safe = env.reward.weights.v_safe;
    let s = settle(&mut pasac, env, 12.89, v_safe, 0.1).unwrap();
    s.speeds.iter().map(|v| (v - v_safe).abs()).sum::<f64>() / s.speeds.len() as f64
}

#[test]
fn twenty_four_thousand_steps_of_the_tuned_config_learn_the_speed_term() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/configs/tuned.toml"))
        .unwrap();
    let mut cfg: TrainConfig = toml::from_str(&text).unwrap();
    cfg.steps = 24_000;
    cfg.seed = 11;
    cfg.checkpoint_every = 1_000;
    let out = std::env::temp_dir().join(format!("lanechange-tuned-{}", std::process::id()));
    train(&cfg, &out, |_| {}, |_| {}).unwrap();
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
