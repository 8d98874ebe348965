//! `TrainConfig::change_margin` (round 27): the evaluated policy asks to change lanes only when
//! the change's weight exceeds keeping's by more than the margin. Expectations by hand: a
//! margin can only turn a change into a keep, never the reverse, and a margin near 1 (every
//! weight is in [0, 1]) keeps the lane wherever the argmax would change it.

use std::path::{Path, PathBuf};

use lanechange::eval::controllers::{Controller, PasacController};
use lanechange::eval::env::{EnvConfig, LaneChangeEnv};
use lanechange::eval::train::{TrainConfig, trained_config};
use lanechange::traffic_sim::{LeaderDesiredSpeed, StartProtocol};

/// Round 25's first checkpoint (the default `pasac-tuned` row's), which changes lanes behind a
/// slow leader (`tests/tuned_checkpoints.rs`).
fn checkpoint() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("checkpoints/tuned-r25/seed2501/final.pasac")
}

/// The checkpoint fed as it was trained, with `margin`.
fn with_margin(env: &EnvConfig, margin: f64) -> PasacController {
    let mut cfg = trained_config(&checkpoint()).unwrap().unwrap();
    assert_eq!(cfg.change_margin, 0.0, "trained without a margin");
    cfg.change_margin = margin;
    cfg.validate().unwrap();
    PasacController::load(&checkpoint(), env)
        .unwrap()
        .with_learner(&cfg)
}

#[test]
fn a_margin_near_one_keeps_the_lane_behind_the_slow_leader_where_the_argmax_changes() {
    let mut cfg = EnvConfig::with_density(0.0);
    cfg.scenario.start = StartProtocol::Typical;
    cfg.scenario.leader.desired_speed = LeaderDesiredSpeed::Start;
    let changes = |margin: f64| {
        let mut pasac = with_margin(&cfg, margin);
        let mut env = LaneChangeEnv::new(cfg, 5).unwrap();
        let mut obs = env.observation();
        let mut changes = 0;
        loop {
            let s = env.step(pasac.act(&obs).unwrap()).unwrap();
            changes += usize::from(s.info.lane_changed);
            obs = s.obs;
            if s.terminated || s.truncated {
                return changes;
            }
        }
    };
    assert!(changes(0.0) >= 1);
    assert_eq!(changes(0.999), 0);
}

#[test]
fn on_the_same_observations_a_margin_only_removes_change_requests() {
    // Both policies see the observations of the argmax policy's own episodes: their holds and
    // MPCs read the same steps, so the requests differ only where the margin decides.
    let env_cfg = EnvConfig::with_density(0.2);
    let mut argmax = with_margin(&env_cfg, 0.0);
    let mut margin = with_margin(&env_cfg, 0.3);
    let (mut both, mut removed) = (0, 0);
    for seed in 0..8 {
        let mut env = LaneChangeEnv::new(env_cfg, seed).unwrap();
        argmax.reset();
        margin.reset();
        let mut obs = env.observation();
        loop {
            let a = argmax.act(&obs).unwrap();
            let m = margin.act(&obs).unwrap();
            assert_eq!(
                a.accel, m.accel,
                "seed {seed}: the margin changed the acceleration"
            );
            assert!(
                a.change_lane || !m.change_lane,
                "seed {seed}: the margin asked for a change the argmax did not"
            );
            both += usize::from(a.change_lane && m.change_lane);
            removed += usize::from(a.change_lane && !m.change_lane);
            let s = env.step(a).unwrap();
            obs = s.obs;
            if s.terminated || s.truncated {
                break;
            }
        }
    }
    // Both kinds occur on these episodes, so the test reads the margin at all.
    assert!(both > 0 && removed > 0, "kept {both}, removed {removed}");
}

#[test]
fn the_margin_is_refused_outside_0_to_1_by_name_and_omitted_from_json_while_0() {
    for bad in [1.0, -0.1, f64::NAN, f64::INFINITY] {
        let cfg = TrainConfig {
            change_margin: bad,
            ..TrainConfig::default()
        };
        let err = cfg.validate().unwrap_err().to_string();
        assert!(err.contains("change_margin"), "{bad}: {err}");
    }
    let json = serde_json::to_string(&TrainConfig::default()).unwrap();
    assert!(!json.contains("change_margin"), "{json}");
    let with = TrainConfig {
        change_margin: 0.25,
        ..TrainConfig::default()
    };
    let back: TrainConfig = serde_json::from_str(&serde_json::to_string(&with).unwrap()).unwrap();
    assert_eq!(back.change_margin, 0.25);
}
