//! The cost of a training state (issue 28): encoding and writing one (temporary file, sync,
//! rename) for the lane-change default (Table 2: a 10,000-transition replay, full), against the
//! training it interrupts: 10,000 steps between states (`StateOptions::default`).
//!
//! `cargo bench --bench train_state`; BENCHMARKS.md, "Training states", has the figures.

use criterion::{Criterion, criterion_group, criterion_main};
use lanechange::eval::env::OBS_DIM;
use lanechange::eval::train::{TrainConfig, learner_action_space};
use lanechange::pasac::{Agent, Device, HybridAction, Transition};
use std::hint::black_box;

fn full_agent() -> Agent {
    let cfg = TrainConfig::default();
    #[allow(deprecated)]
    let device = Device::ndarray();
    let space = learner_action_space(&cfg.env, &cfg.action).expect("the default space");
    let mut agent = Agent::new(cfg.pasac.clone(), OBS_DIM, space, device, 1).expect("an agent");
    let mut obs = vec![0.1f32; OBS_DIM];
    let mut action = HybridAction::zeros(agent.action_space());
    for i in 0..cfg.pasac.buffer_size {
        agent.act_into(&obs, &mut action).expect("acts");
        let next: Vec<f32> = obs.iter().map(|x| x * 0.99 + 0.001 * i as f32).collect();
        agent
            .observe(Transition {
                obs: &obs,
                action: &action,
                reward: -1.0,
                next_obs: &next,
                terminated: false,
                truncated: i % 700 == 699,
            })
            .expect("stored");
        obs = next;
    }
    agent
}

fn bench(c: &mut Criterion) {
    let agent = full_agent();
    let dir = std::env::temp_dir().join(format!("lanechange-bench-state-{}", std::process::id()));
    let states = lanechange::pasac::state::StateDir::new(&dir);
    let extra = vec![b'x'; 64 * 1024]; // about a 300,000-step run's log
    let mut step = 0u64;
    c.bench_function("train_state/encode (Table 2, full replay)", |b| {
        b.iter(|| black_box(lanechange::pasac::state::encode(&agent, &extra).expect("encodes")))
    });
    c.bench_function("train_state/write (encode, sync, rename, prune)", |b| {
        b.iter(|| {
            step += 1;
            black_box(states.write(step, &agent, &extra).expect("written"))
        })
    });
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
