//! Surrounding traffic never collides among itself, at the paper's three densities, over many
//! seeds (with the ego in the traffic doing arbitrary things).

use proptest::prelude::*;
use traffic_sim::{EgoEpisode, FlowConfig, ScenarioConfig, SimConfig};

fn check(seed: u64, rate: f64, steps: usize) -> Result<(), TestCaseError> {
    let cfg = SimConfig {
        flow: FlowConfig {
            rate,
            ..FlowConfig::default()
        },
        ..SimConfig::default()
    };
    let sc = ScenarioConfig {
        warm_up: 40.0,
        time_limit: 1e4,
        ..ScenarioConfig::default()
    };
    let mut ep = EgoEpisode::new(cfg, sc, seed).unwrap();
    if let Some(g) = ep.sim().min_traffic_gap() {
        prop_assert!(g >= 0.0, "seed {seed}: gap {g} after warm-up");
    }
    for k in 0..steps {
        // The ego brakes and accelerates in waves, changing lanes now and then.
        let a = if (k / 40) % 2 == 0 { 1.0 } else { -3.0 };
        let lane = ep.ego().unwrap().lane;
        let target = (k % 150 == 75).then_some(1 - lane);
        let status = ep.step(a, target).unwrap();
        if let Some(g) = ep.sim().min_traffic_gap() {
            prop_assert!(
                g >= 0.0,
                "seed {seed} rate {rate} step {k}: traffic gap {g}"
            );
        }
        if status.is_over() {
            ep.reset(seed.wrapping_add(k as u64)).unwrap();
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]
    #[test]
    fn traffic_never_collides_at_0_05(seed in any::<u64>()) { check(seed, 0.05, 6000)?; }
    #[test]
    fn traffic_never_collides_at_0_11(seed in any::<u64>()) { check(seed, 0.11, 6000)?; }
    #[test]
    fn traffic_never_collides_at_0_20(seed in any::<u64>()) { check(seed, 0.20, 6000)?; }
}
