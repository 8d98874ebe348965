//! Rendering and encoding a 700-step episode as a GIF (issue 29: under 1 s on one core): the
//! scenes are recorded once (TLACC, the typical start), then every iteration renders all 700
//! frames of one panel and encodes them into memory.
//!
//! `cargo bench --bench render`; BENCHMARKS.md, "Renderer and clips", has the figures.

use criterion::{Criterion, criterion_group, criterion_main};
use lanechange::eval::ControllerKind;
use lanechange::eval::controllers::build;
use lanechange::eval::env::{EnvConfig, LaneChangeEnv};
use lanechange::eval::render::{Layout, render};
use lanechange::eval::video::{record, write_clip};
use lanechange::traffic_sim::StartProtocol;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut cfg = EnvConfig::default();
    cfg.scenario.start = StartProtocol::Typical;
    let seed = 3_123_621_641_968;
    let mut env = LaneChangeEnv::new(cfg, seed).expect("env");
    let mut ctrl = build(ControllerKind::Tlacc, &cfg, None).expect("tlacc");
    let scenes = record(&mut env, ctrl.as_mut(), seed, 1, Some(700)).expect("scenes");
    assert_eq!(
        scenes.len(),
        700,
        "the typical episode lasts 700 steps or more"
    );
    let layout = Layout::default();
    let mut group = c.benchmark_group("render");
    group.sample_size(10);
    group.bench_function("frame", |b| {
        b.iter(|| black_box(render(&scenes[350], &layout)))
    });
    group.bench_function("episode_700_steps_gif", |b| {
        b.iter(|| {
            let mut bytes = Vec::with_capacity(1 << 20);
            let runs = [scenes.clone()];
            write_clip(&mut bytes, &layout, &cfg, 1, &runs).expect("encodes");
            black_box(bytes.len())
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
