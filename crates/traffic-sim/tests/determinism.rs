//! One seed drives all randomness: same seed and actions, bit-identical trajectories.

use traffic_sim::{EgoEpisode, ScenarioConfig, SimConfig};

/// A deterministic but varied action sequence (no RNG shared with the simulator).
fn action(k: u64) -> (f64, Option<usize>) {
    let a = ((k * 7919) % 71) as f64 / 10.0 - 4.5;
    let change = k % 97 == 13;
    (a, change.then_some(0))
}

fn run(seed: u64) -> Vec<(u64, f64, f64, usize)> {
    let mut ep = EgoEpisode::new(SimConfig::default(), ScenarioConfig::default(), seed).unwrap();
    let mut out = Vec::new();
    for k in 0..600 {
        let (a, change) = action(k);
        let lane = ep.ego().unwrap().lane;
        let target = change.map(|_| 1 - lane);
        if ep.step(a, target).unwrap().is_over() {
            break;
        }
        for v in ep.sim().vehicles() {
            out.push((v.id, v.pos, v.speed, v.lane));
        }
    }
    out
}

fn bits(t: &[(u64, f64, f64, usize)]) -> Vec<(u64, u64, u64, usize)> {
    t.iter()
        .map(|&(i, x, v, l)| (i, x.to_bits(), v.to_bits(), l))
        .collect()
}

#[test]
fn same_seed_same_bits_different_seed_differs() {
    let a = run(42);
    let b = run(42);
    assert!(!a.is_empty());
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&run(43)));
}

#[test]
fn reset_replays_the_episode_from_seed_and_actions() {
    let mut ep = EgoEpisode::new(SimConfig::default(), ScenarioConfig::default(), 5).unwrap();
    let mut first = Vec::new();
    for round in 0..2 {
        ep.reset(5).unwrap();
        let mut traj = Vec::new();
        for k in 0..300 {
            let (a, change) = action(k);
            let lane = ep.ego().unwrap().lane;
            if ep.step(a, change.map(|_| 1 - lane)).unwrap().is_over() {
                break;
            }
            let e = ep.ego().unwrap();
            traj.push((e.pos.to_bits(), e.speed.to_bits(), e.lane));
        }
        if round == 0 {
            first = traj;
        } else {
            assert_eq!(first, traj);
        }
    }
}
