//! Issue 27's behaviour tests of the committed `pasac-tuned` row (every checkpoint of the default
//! row, one per training seed, as `compare` evaluates them): on the empty road it settles on the
//! set speed from either side, and behind the typical start's slow leader with the adjacent lane
//! free it changes lanes and passes. Both expectations are the task's, derived by hand: the
//! empty road costs nothing but the speed and jerk terms, so the set speed (13.89 m/s) held
//! still is the optimum; behind a leader 1 m/s slower, staying costs 0.32 a step in the speed
//! term for the rest of the road, a change 4.45 once.
//!
//! `TUNED_CHECKPOINTS=GLOB` runs the same tests on a candidate row instead (relative to the
//! repository root), as a round's rule asks before the row may become the default:
//! `TUNED_CHECKPOINTS='checkpoints/tuned-r8/seed*/final.pasac' cargo test --release --test
//! tuned_checkpoints`. Each test checks every checkpoint and names each one that fails. A
//! matched `.toml` file is an ensemble's manifest (round 20): it drives as one policy, and the
//! critics' test reads each of its members.

use std::path::{Path, PathBuf};

use lanechange::eval::controllers::{PasacController, load_pasac};
use lanechange::eval::ensemble::{EnsembleManifest, is_manifest};
use lanechange::eval::env::{EnvConfig, LaneChangeEnv};
use lanechange::eval::probe::{behind_leader, settle};
use lanechange::eval::rows::{default_rows, glob};
use lanechange::traffic_sim::{EpisodeStatus, LeaderDesiredSpeed, StartProtocol};

fn tuned_checkpoints() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    if let Ok(pattern) = std::env::var("TUNED_CHECKPOINTS") {
        let found = glob(&root.join(&pattern)).unwrap();
        assert!(
            !found.is_empty(),
            "TUNED_CHECKPOINTS={pattern} matches no file"
        );
        return found;
    }
    let rows = default_rows(root).unwrap();
    let row = rows
        .into_iter()
        .find(|r| r.id.name() == "pasac-tuned")
        .expect("the pasac-tuned row's checkpoints are committed");
    assert_eq!(row.checkpoints.len(), 5, "five training seeds");
    row.checkpoints
}

#[test]
fn every_tuned_checkpoint_settles_within_0_1_m_s_of_the_set_speed_within_10_s_from_either_side() {
    let env = EnvConfig::default();
    let v_safe = env.reward.weights.v_safe;
    let mut failures = Vec::new();
    for ckpt in tuned_checkpoints() {
        let mut pasac = load_pasac(&ckpt, &env).unwrap();
        for from in [12.89, 14.89] {
            let s = settle(pasac.as_mut(), &env, from, v_safe, 0.1).unwrap();
            let t = s.settle_time.unwrap_or(f64::INFINITY);
            if t.is_nan() || t > 10.0 {
                failures.push(format!(
                    "{}: from {from} m/s it stays within 0.1 m/s of {v_safe} only from {t} s (last 10 s at {:.3} m/s)",
                    ckpt.display(),
                    s.settled_speed
                ));
            }
        }
    }
    assert_all_pass(&failures);
}

/// Every checkpoint is checked before the test fails, so that its message names each one that
/// fails, not only the first.
fn assert_all_pass(failures: &[String]) {
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn every_tuned_checkpoint_changes_lanes_and_passes_a_slow_leader_with_the_adjacent_lane_free() {
    // The typical start on an otherwise empty road: the ego at 13.89 m/s, 30 m behind a leader
    // that keeps 12.89 m/s, the other lane empty.
    let mut cfg = EnvConfig::with_density(0.0);
    cfg.scenario.start = StartProtocol::Typical;
    cfg.scenario.leader.desired_speed = LeaderDesiredSpeed::Start;
    let mut failures = Vec::new();
    for ckpt in tuned_checkpoints() {
        let mut pasac = load_pasac(&ckpt, &cfg).unwrap();
        let mut env = LaneChangeEnv::new(cfg, 5).unwrap();
        assert!((env.observation().d_p - 30.0).abs() < 1e-9);
        pasac.reset();
        let mut obs = env.observation();
        let mut changes = 0;
        let status = loop {
            let s = env.step(pasac.act(&obs).unwrap()).unwrap();
            changes += usize::from(s.info.lane_changed);
            obs = s.obs;
            if s.terminated || s.truncated {
                break s.info.status;
            }
        };
        if matches!(status, EpisodeStatus::Collision(_)) {
            failures.push(format!("{}: collided", ckpt.display()));
        } else if changes == 0 {
            failures.push(format!("{}: never changed lanes", ckpt.display()));
        } else if env.passed_initial_leader().unwrap() != Some(true) {
            failures.push(format!(
                "{}: did not pass the slow leader ({changes} changes)",
                ckpt.display()
            ));
        }
    }
    assert_all_pass(&failures);
}

#[test]
fn every_tuned_checkpoints_critics_value_a_change_above_keeping_10_m_behind_a_slow_leader() {
    // Round 1's seed 201, whose cold discrete head stopped trying changes, valued it 21 below
    // keeping there and never passed (results/README.md, "The probe"). By hand: 10 m behind a
    // leader 1 m/s slower with the other lane free, keeping costs 15 m of gap shortfall (0.22 a
    // step each) until the ego has braked away the closing speed, then 0.32 a step in the speed
    // term; a change costs 4.45 once.
    let env = EnvConfig::default();
    let mut failures = Vec::new();
    let members = tuned_checkpoints().into_iter().flat_map(|c| {
        if is_manifest(&c) {
            EnsembleManifest::read(&c).unwrap().members
        } else {
            vec![c]
        }
    });
    for ckpt in members {
        let mut pasac = PasacController::load(&ckpt, &env).unwrap();
        let rows = behind_leader(&mut pasac, &env, 12.89, &[10.0]).unwrap();
        let r = &rows[0];
        if r.q_change.is_nan() || r.q_keep.is_nan() || r.q_change <= r.q_keep {
            failures.push(format!(
                "{}: Q(change) {} <= Q(keep) {}",
                ckpt.display(),
                r.q_change,
                r.q_keep
            ));
        }
    }
    assert_all_pass(&failures);
}
