//! `sim/step_0.20`: one iteration = one step of an env-like loop at 0.20 veh/s: the ego holds
//! 13.89 m/s with a simple rule, its six neighbours are read every step, and an episode that ends
//! is reset inside the loop (its warm-up included: 70 s prefilled, 10 s simulated), so resets are
//! amortised.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use lanechange::traffic_sim::{EgoEpisode, FlowConfig, ScenarioConfig, SimConfig};

fn step_loop(c: &mut Criterion) {
    let cfg = SimConfig {
        flow: FlowConfig {
            rate: 0.20,
            ..FlowConfig::default()
        },
        ..SimConfig::default()
    };
    let mut ep = EgoEpisode::new(cfg, ScenarioConfig::default(), 1).expect("valid config");
    let mut seed = 1u64;
    let mut group = c.benchmark_group("sim");
    group.throughput(Throughput::Elements(1));
    group.bench_function("step_0.20", |b| {
        b.iter(|| {
            let n = ep.neighbours().expect("ego on the road");
            let ego = ep.ego().expect("ego on the road");
            let sensed = n.own.leader.gap
                + n.own.follower.gap
                + n.left.map_or(0.0, |l| l.leader.gap + l.follower.gap)
                + n.right.map_or(0.0, |r| r.leader.gap + r.follower.gap);
            black_box(sensed);
            // Hold 13.89 m/s, brake when the leader is close.
            let accel = if n.own.leader.gap < 15.0 {
                -3.0
            } else {
                (13.89 - ego.speed) * 2.0
            };
            let status = ep.step(accel, None).expect("running episode");
            if status.is_over() {
                seed += 1;
                ep.reset(seed).expect("valid scenario");
            }
        })
    });
    group.finish();
}

criterion_group!(benches, step_loop);
criterion_main!(benches);
