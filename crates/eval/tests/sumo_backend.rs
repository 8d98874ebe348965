//! Cross-validation of the two traffic backends: TLACC over the same 20 episode seeds at the
//! training density, in the embedded simulator and in real SUMO (feature `sumo`; install SUMO
//! with `scripts/install-sumo.sh`).
//!
//! The two backends do not produce the same traffic from a seed (SUMO draws from its own random
//! streams and its traffic changes lanes with LC2013, not MOBIL), so the comparison is between
//! the episode statistics, with tolerances justified in `results/capped-gaps/README.md` ("Both backends"). On the
//! embedded simulator six sets of 20 seeds gave TLACC mean speeds of 13.135-13.211 m/s and 0-3 lane
//! changes per set. The ego's speed is pinned by the 12.89 m/s leader placed in front of it, so the
//! backends' means must agree within 0.3 m/s (2%, four times that range, leaving room for SUMO's
//! own traffic). Lane changes are rare counts at 0.11 veh/s, so their totals are compared by a
//! stated test rather than a tolerance: the exact conditional test for two Poisson rates over
//! the same number of episodes (given `n` changes in all, the embedded backend's count is
//! Binomial(n, 1/2) if the rates are equal), two-sided, rejecting at p < 0.01. Both
//! with SUMO's TraCI safety checks on the ego (the environment's default) and without them; the
//! spread above was measured without them. With them, six sets of 20 seeds (`compare
//! --controllers tlacc --densities 0.11 --episodes 20 --seed S`, S = 2024, 1..5) gave
//! 12.96-13.04 m/s and 0-2 changes, so the same tolerances hold.
//!
//! Those spreads were measured under the readings of sessions 1-3 (every episode from the typical
//! start, gaps capped, the MPC not told about the cap: `configs/eval/capped-gaps.toml`), so the
//! test runs under them; the calibrated default starts the ego in traffic, where neither the
//! pinned speed nor the rarity of lane changes holds.
#![cfg(feature = "sumo")]

use lanechange_eval::controllers;
use lanechange_eval::env::{BackendKind, EnvConfig, FirstInputBound};
use lanechange_eval::reward::GapCost;
use traffic_sim::{LeaderDesiredSpeed, StartProtocol};

/// The readings of `configs/eval/capped-gaps.toml` on `env`.
fn capped_gaps(mut env: EnvConfig) -> EnvConfig {
    env.reward.gap_cost = GapCost::Capped;
    env.reward.scale_per_s = 0.04;
    env.reward.skip_change_penalty_at_acc_spacing = true;
    env.scenario.start = StartProtocol::Typical;
    env.scenario.leader.desired_speed = LeaderDesiredSpeed::Start;
    env.mpc.first_input = FirstInputBound::Free;
    env.mpc.min_change_interval_s = 0.0;
    env
}
use lanechange_eval::runner::{episode_seed, run_episodes};
use traffic_sim::SafetyChecks;

#[test]
fn tlacc_has_the_same_statistics_on_sumo_and_embedded() {
    for safety in [SafetyChecks::on(), SafetyChecks::default()] {
        same_statistics(safety);
    }
}

fn same_statistics(safety: SafetyChecks) {
    let seeds: Vec<u64> = (0..20).map(|i| episode_seed(2024, 0.11, i)).collect();
    let mut stats = Vec::new();
    for backend in [BackendKind::Embedded, BackendKind::Sumo] {
        let mut cfg = capped_gaps(EnvConfig::with_density(0.11));
        cfg.backend = backend;
        cfg.safety = safety;
        let make = || controllers::build(lanechange_eval::ControllerKind::Tlacc, &cfg, None);
        let res = run_episodes(&cfg, &make, &seeds, 2).unwrap();
        let n = res.len() as f64;
        let collisions = res.iter().filter(|r| r.collided).count();
        let speed = res.iter().map(|r| r.avg_speed).sum::<f64>() / n;
        let changes: usize = res.iter().map(|r| r.lane_changes).sum();
        let reached = res.iter().filter(|r| !r.collided && !r.truncated).count();
        println!(
            "{} ({safety:?}): collisions {collisions}, speed {speed:.3}, lane changes {changes}, \
             reached end {reached}",
            backend.name()
        );
        assert_eq!(collisions, 0, "{} collisions", backend.name());
        assert_eq!(
            reached,
            20,
            "{}: every episode reaches the road end",
            backend.name()
        );
        stats.push((speed, changes));
    }
    let ((se, ce), (ss, cs)) = (stats[0], stats[1]);
    assert!(
        (se - ss).abs() < 0.3,
        "{safety:?}: mean speed embedded {se} vs sumo {ss}"
    );
    let p = equal_rates_p(ce, cs);
    assert!(
        p >= 0.01,
        "{safety:?}: lane changes embedded {ce} vs sumo {cs}: p = {p} for equal rates"
    );
}

/// Two-sided p-value of the exact conditional test that two Poisson counts over the same
/// exposure have the same rate: `2 P(X <= min(a, b))`, `X ~ Binomial(a + b, 1/2)`, at most 1.
fn equal_rates_p(a: usize, b: usize) -> f64 {
    let n = a + b;
    let mut term = 1.0f64; // C(n, 0)
    let mut tail = 0.0;
    for i in 0..=a.min(b) {
        if i > 0 {
            term *= (n - i + 1) as f64 / i as f64;
        }
        tail += term;
    }
    (2.0 * tail / 2f64.powi(n as i32)).min(1.0)
}

#[test]
fn equal_rates_p_by_hand() {
    // 2 vs 6 (the spread once seen): 2 (1 + 8 + 28) / 256.
    assert!((equal_rates_p(2, 6) - 74.0 / 256.0).abs() < 1e-15);
    // 0 vs 7 passes at 0.01 (2 / 128), 0 vs 8 does not (2 / 256).
    assert!((equal_rates_p(0, 7) - 2.0 / 128.0).abs() < 1e-15);
    assert!(equal_rates_p(0, 8) < 0.01);
    assert_eq!(equal_rates_p(0, 0), 1.0);
    assert_eq!(equal_rates_p(5, 5), 1.0);
}
