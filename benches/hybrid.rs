//! The hybrid-action benchmarks' speed: one environment step of Platform (an action lasts many
//! 0.05 s sub-steps) and of Hard Move at n = 4 and 10; and PASAC training throughput on Hard
//! Move at each number of discrete actions K = 2^n (16, 64, 256, 1024) and on Platform (K = 3),
//! as environment steps per second with one update per step, so the cost of a large discrete set
//! is visible; and the same at K = 16 and 256 with the executed-action critic
//! (`critic_input = "executed"`, `configs/hybrid/hard-move-executed.toml`), and at K = 16, 256
//! and 1024 with the compact critic and tied parameter outputs (`critic_input =
//! "executed-code"`, `param_heads = "coded"`, `configs/hybrid/hard-move-code-tied.toml`), and
//! at K = 16 and 256 with that pair and ten soft Q networks instead of two (`critics = 10`,
//! `configs/hybrid/hard-move-code-tied-h0-anneal-q10.toml`'s networks).
//!
//! `cargo bench --bench hybrid`

use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use hybrid_envs::hard_move::HardMove;
use hybrid_envs::pasac_adapter::{HardMoveEnv, PlatformEnv, hard_move_space, platform_space};
use hybrid_envs::platform::{Platform, PlatformAction};
use pasac::{Agent, CriticInput, Environment, HybridActionSpace, ParamHeads, PasacConfig};

fn env_steps(c: &mut Criterion) {
    let mut g = c.benchmark_group("hybrid_env");
    let mut p = Platform::new(1);
    p.reset(None);
    let mut k = 0usize;
    g.bench_function("platform_step", |b| {
        b.iter(|| {
            k = (k + 1) % 3;
            let param = [5.0, 200.0, 150.0][k];
            match p.step(PlatformAction::from_index(k).unwrap(), param) {
                Ok(s) if !(s.terminal || s.truncated) => black_box(s.reward),
                _ => {
                    p.reset(None);
                    0.0
                }
            }
        })
    });
    for n in [4usize, 10] {
        let mut h = HardMove::new(n, 1).unwrap();
        h.reset(None);
        let actions = h.num_actions();
        let mut k = 0usize;
        g.bench_function(BenchmarkId::new("hard_move_step", n), |b| {
            b.iter(|| {
                k = (k + 7) % actions;
                match h.step(k, 0.5) {
                    Ok(s) if !(s.success || s.truncated) => black_box(s.reward),
                    _ => {
                        h.reset(None);
                        0.0
                    }
                }
            })
        });
    }
    g.finish();
}

/// `steps` environment steps of training after a filled warm-up, on a fresh agent.
fn train_steps<E: Environment>(agent: &mut Agent, env: &mut E, steps: u64) {
    pasac::train(
        agent,
        env,
        steps,
        |_| None,
        |_, _| ControlFlow::<()>::Continue(()),
    )
    .expect("training runs");
}

/// An agent with the networks and batch of `configs/hybrid/*.toml` (hidden 64 x 64, batch 128).
fn agent(
    space: HybridActionSpace,
    obs: usize,
    (critic_input, param_heads, critics): (CriticInput, ParamHeads, usize),
) -> Agent {
    let config = PasacConfig {
        critic_input,
        param_heads,
        critics,
        learning_starts: 200,
        hidden: vec![64, 64],
        batch_size: 128,
        buffer_size: 100_000,
        ..PasacConfig::default()
    };
    #[allow(deprecated)]
    let device = pasac::Device::ndarray();
    Agent::new(config, obs, space, device, 0).expect("agent")
}

fn training(c: &mut Criterion) {
    let mut g = c.benchmark_group("hybrid_train");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    const STEPS: u64 = 100;
    type Nets = (CriticInput, ParamHeads, usize);
    const PAPER: Nets = (CriticInput::Weights, ParamHeads::PerAction, 2);
    const EXECUTED: Nets = (CriticInput::Executed, ParamHeads::PerAction, 2);
    const CODE_TIED: Nets = (CriticInput::ExecutedCode, ParamHeads::Coded, 2);
    const CODE_TIED_Q10: Nets = (CriticInput::ExecutedCode, ParamHeads::Coded, 10);
    g.throughput(Throughput::Elements(STEPS));
    {
        let mut env = PlatformEnv::new(1, Some(200));
        let mut a = agent(platform_space(), 9, PAPER);
        train_steps(&mut a, &mut env, 300);
        g.bench_function(BenchmarkId::new("platform", 3), |b| {
            b.iter(|| train_steps(&mut a, &mut env, STEPS))
        });
    }
    let runs = [4usize, 6, 8, 10]
        .map(|n| ("hard_move_k", n, PAPER))
        .into_iter()
        .chain([4usize, 8].map(|n| ("hard_move_executed_k", n, EXECUTED)))
        .chain([4usize, 8, 10].map(|n| ("hard_move_code_tied_k", n, CODE_TIED)))
        .chain([4usize, 8].map(|n| ("hard_move_code_tied_q10_k", n, CODE_TIED_Q10)));
    for (name, n, input) in runs {
        let mut env = HardMoveEnv::new(n, 1).unwrap();
        let mut a = agent(hard_move_space(n).unwrap(), 4, input);
        train_steps(&mut a, &mut env, 300);
        g.bench_function(BenchmarkId::new(name, 1usize << n), |b| {
            b.iter(|| train_steps(&mut a, &mut env, STEPS))
        });
    }
    g.finish();
}

criterion_group!(benches, env_steps, training);
criterion_main!(benches);
