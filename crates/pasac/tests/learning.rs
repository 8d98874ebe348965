//! It must learn: PASAC on [`TwoStepReach`], a hybrid-action task with a known optimum.
//!
//! Task: start at `x0 ~ U(-1.6, 1.6)`; two moves, each a discrete direction (left / right) with
//! a shared continuous magnitude in [0, 1]; reward `1 - |x|` after the second move (terminal),
//! 0 after the first, so the first move is learned through the bootstrapped value V of the
//! second. Optimal return: exactly 1 from every start; a uniform random policy scores about 0.1.
//!
//! Threshold: after at most `MAX_STEPS` environment steps (one gradient step each, the default
//! configuration: Table 2 hyperparameters, 2 x 64 hidden), the deterministic policy's mean return over 200
//! fixed evaluation episodes is at least 0.9 (90% of the optimum), for at least 2 of 3 seeds.
//! Training stops early for a seed once an evaluation (every `EVAL_EVERY` steps) reaches it.

mod common;

use std::ops::ControlFlow;

use pasac::toy::TwoStepReach;
use pasac::{Agent, PasacConfig, evaluate, train};

const MAX_STEPS: u64 = 12_000;
const EVAL_EVERY: u64 = 1_000;
const THRESHOLD: f32 = 0.9 * TwoStepReach::OPTIMAL_RETURN;

fn run(config: PasacConfig, seed: u64) -> (f32, u64) {
    let mut agent = Agent::new(
        config,
        2,
        TwoStepReach::action_space(),
        common::device(),
        seed,
    )
    .unwrap();
    let mut env = TwoStepReach::new(seed);
    let mut best = f32::NEG_INFINITY;
    while agent.env_steps() < MAX_STEPS {
        train(
            &mut agent,
            &mut env,
            EVAL_EVERY,
            |_| None,
            |_, _| ControlFlow::<()>::Continue(()),
        )
        .unwrap();
        let score = evaluate(&mut agent, &mut TwoStepReach::new(10_000), 200, 2, |_| None).unwrap();
        best = best.max(score);
        if score >= THRESHOLD {
            return (score, agent.env_steps());
        }
    }
    (best, agent.env_steps())
}

#[test]
fn random_policy_is_far_from_the_optimum() {
    // Warm-up actions are uniform: a fresh agent's `act` is the random policy.
    let mut agent = Agent::new(
        PasacConfig {
            hidden: vec![8],
            ..Default::default()
        },
        2,
        TwoStepReach::action_space(),
        common::device(),
        0,
    )
    .unwrap();
    let mut env = TwoStepReach::new(5);
    let (mut obs, mut next) = ([0.0; 2], [0.0; 2]);
    let mut total = 0.0;
    for _ in 0..250 {
        pasac::Environment::reset(&mut env, None, &mut obs).unwrap();
        for _ in 0..2 {
            let a = agent.act(&obs).unwrap();
            total += pasac::Environment::step(&mut env, &a, &mut next)
                .unwrap()
                .reward;
            obs = next;
        }
    }
    assert!(
        total / 250.0 < 0.4,
        "random policy scored {}",
        total / 250.0
    );
}

#[test]
fn learns_two_step_reach_to_90_percent_of_optimum() {
    learns_with(PasacConfig::default());
}

#[test]
fn learns_two_step_reach_with_the_executed_action_critic() {
    learns_with(PasacConfig {
        critic_input: pasac::CriticInput::Executed,
        ..Default::default()
    });
}

fn learns_with(config: PasacConfig) {
    let mut passed = 0;
    let mut report = Vec::new();
    for seed in [1, 2, 3] {
        let (score, steps) = run(config.clone(), seed);
        report.push(format!("seed {seed}: {score:.3} after {steps} steps"));
        if score >= THRESHOLD {
            passed += 1;
        }
    }
    eprintln!("{}", report.join("; "));
    assert!(
        passed >= 2,
        "fewer than 2 of 3 seeds reached {THRESHOLD}: {report:?}"
    );
}
