//! `sumo/step_0.20`: `sim/step_0.20`'s loop on real SUMO over TraCI (feature `sumo`): the ego
//! holds 13.89 m/s with a simple rule, its six neighbours are read every step (from the
//! subscriptions that come back with the step), and an episode that ends is reset inside the loop
//! (TraCI `load`, then the 80 s warm-up in one `simulationStep` call), so resets are amortised.
//!
//! `scripts/install-sumo.sh && cargo bench --features sumo --bench sumo`

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use lanechange::traffic_sim::sumo::{SumoBackend, SumoOptions};
use lanechange::traffic_sim::{EgoEpisode, FlowConfig, ScenarioConfig, SimConfig};

fn step_loop(c: &mut Criterion) {
    let cfg = SimConfig {
        flow: FlowConfig {
            rate: 0.20,
            ..FlowConfig::default()
        },
        ..SimConfig::default()
    };
    let backend = SumoBackend::launch(cfg, &SumoOptions::default(), 1).expect("SUMO installed");
    let mut ep = EgoEpisode::with_backend(backend, ScenarioConfig::default(), 1).expect("episode");
    let mut seed = 1u64;
    let mut group = c.benchmark_group("sumo");
    group.throughput(Throughput::Elements(1));
    group.sample_size(20);
    group.bench_function("step_0.20", |b| {
        b.iter(|| {
            let n = ep.neighbours().expect("ego on the road");
            let ego = ep.ego().expect("ego on the road");
            black_box(n.own.follower.gap + n.left.map_or(0.0, |l| l.leader.gap));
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
