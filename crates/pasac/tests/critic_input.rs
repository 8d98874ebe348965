//! `CriticInput::Executed` and `ExecutedCode`: the critic sees the executed action and nothing
//! else.
//!
//! Expectation by construction of the input, not from a run: two batches whose actions have
//! the same argmax and the same executed parameter, but different other weights and other
//! actions' parameters, give the same Q values and the same critic gradients. Under the paper's
//! `CriticInput::Weights` the same two batches differ, so the test can fail. Under
//! `ExecutedCode` two actions with the same code are the same action to the critic, which
//! `Executed`'s one-hot tells apart.

mod common;

use pasac::replay::Batch;
use pasac::{Agent, Bound, CriticInput, HybridActionSpace, PasacConfig};

const OBS: usize = 2;
const K: usize = 3;
const BATCH: usize = 4;

fn space() -> HybridActionSpace {
    let b = || vec![Bound::new(-1.0, 1.0)];
    HybridActionSpace::new(K, vec![], vec![b(), b(), b()]).unwrap()
}

/// Actions in actor-output form, `[p0, p1, p2 | w0, w1, w2]`: row `r` executes action `r % 3`
/// with parameter 0.25 * r - 0.4; `other` sets every other weight and parameter.
fn batch(other: f32) -> Batch {
    let mut actions = Vec::new();
    for r in 0..BATCH {
        let k = r % K;
        let mut row = [other; 2 * K];
        row[k] = 0.25 * r as f32 - 0.4;
        row[K + k] = 0.9;
        actions.extend(row);
    }
    Batch {
        size: BATCH,
        obs: (0..BATCH * OBS).map(|i| 0.1 * i as f32 - 0.3).collect(),
        actions,
        rewards: vec![0.5, -1.0, 0.25, 0.0],
        next_obs: (0..BATCH * OBS).map(|i| 0.05 * i as f32).collect(),
        not_done: vec![1.0, 1.0, 0.0, 1.0],
    }
}

/// `space()` with actions 0 and 1 described alike.
fn coded_space() -> HybridActionSpace {
    space()
        .with_action_codes(vec![vec![1.0, 0.0], vec![1.0, 0.0], vec![0.0, 1.0]])
        .unwrap()
}

/// `batch(other)` with every row's executed action 0 moved to action 1 (weight and parameter).
fn batch_zero_as_one(other: f32) -> Batch {
    let mut b = batch(other);
    for row in b.actions.chunks_exact_mut(2 * K) {
        if row[K] == 0.9 {
            row.swap(0, 1);
            row.swap(K, K + 1);
        }
    }
    b
}

fn q_and_critic_grads(input: CriticInput, b: &Batch) -> (f32, f32, f32, Vec<Vec<f32>>) {
    q_and_critic_grads_in(input, space(), b)
}

fn q_and_critic_grads_in(
    input: CriticInput,
    space: HybridActionSpace,
    b: &Batch,
) -> (f32, f32, f32, Vec<Vec<f32>>) {
    let config = PasacConfig {
        hidden: vec![8, 8],
        critic_input: input,
        ..Default::default()
    };
    let mut agent = Agent::new(config, OBS, space, common::device(), 3).unwrap();
    let eps: Vec<f32> = (0..BATCH * 2 * K)
        .map(|i| ((i * 7) % 5) as f32 * 0.3 - 0.6)
        .collect();
    let (stats, grads) = agent.update_on_batch(b, &eps).unwrap();
    (stats.q1_mean, stats.q2_mean, stats.q_loss, grads.critic)
}

#[test]
fn executed_critic_ignores_other_weights_and_other_actions_parameters() {
    let (a, b) = (batch(-0.7), batch(0.3));
    let qa = q_and_critic_grads(CriticInput::Executed, &a);
    let qb = q_and_critic_grads(CriticInput::Executed, &b);
    assert_eq!(qa, qb);
}

#[test]
fn compact_critic_ignores_other_weights_and_other_actions_parameters() {
    let (a, b) = (batch(-0.7), batch(0.3));
    for space in [space(), coded_space()] {
        let qa = q_and_critic_grads_in(CriticInput::ExecutedCode, space.clone(), &a);
        let qb = q_and_critic_grads_in(CriticInput::ExecutedCode, space, &b);
        assert_eq!(qa, qb);
    }
}

#[test]
fn compact_critic_sees_actions_with_the_same_code_as_one() {
    let (a, b) = (batch(-0.7), batch_zero_as_one(-0.7));
    assert_ne!(a.actions, b.actions);
    let qa = q_and_critic_grads_in(CriticInput::ExecutedCode, coded_space(), &a);
    let qb = q_and_critic_grads_in(CriticInput::ExecutedCode, coded_space(), &b);
    assert_eq!(qa, qb);
    // The one-hot (no codes, or `Executed`) tells actions 0 and 1 apart.
    let qa = q_and_critic_grads_in(CriticInput::ExecutedCode, space(), &a);
    let qb = q_and_critic_grads_in(CriticInput::ExecutedCode, space(), &b);
    assert_ne!(qa.0, qb.0);
    let qa = q_and_critic_grads_in(CriticInput::Executed, coded_space(), &a);
    let qb = q_and_critic_grads_in(CriticInput::Executed, coded_space(), &b);
    assert_ne!(qa.0, qb.0);
}

#[test]
fn compact_critic_is_narrower_and_round_trips_through_a_checkpoint() {
    let config = PasacConfig {
        hidden: vec![8, 8],
        critic_input: CriticInput::ExecutedCode,
        ..Default::default()
    };
    let mut agent = Agent::new(config, OBS, coded_space(), common::device(), 5).unwrap();
    // Critic input: 2 observations + 1 parameter slot + a code of 2 (not 2 + 6).
    assert_eq!(agent.networks().critic.layers[0].weight.dims(), [2, 5, 8]);
    let bytes = agent.to_checkpoint_bytes().unwrap();
    let mut back = Agent::from_checkpoint_bytes(&bytes, common::device()).unwrap();
    assert_eq!(back.action_space(), &coded_space());
    assert_eq!(back.to_checkpoint_bytes().unwrap(), bytes);
    let obs = [0.2, -0.1];
    assert_eq!(
        agent.act_deterministic(&obs).unwrap(),
        back.act_deterministic(&obs).unwrap()
    );
}

#[test]
fn weights_critic_sees_them() {
    let (a, b) = (batch(-0.7), batch(0.3));
    let qa = q_and_critic_grads(CriticInput::Weights, &a);
    let qb = q_and_critic_grads(CriticInput::Weights, &b);
    assert_ne!(qa.0, qb.0);
    assert_ne!(qa.3, qb.3);
}

#[test]
fn config_reads_the_critic_input_and_rejects_a_bad_temperature() {
    let c: PasacConfig = serde_json::from_str(
        r#"{"critic_input": "executed", "straight_through_temperature": 0.5}"#,
    )
    .unwrap();
    assert_eq!(c.critic_input, CriticInput::Executed);
    assert_eq!(c.straight_through_temperature, 0.5);
    // The default is the paper's input, and a default config writes neither field, so configs
    // recorded before they existed write back byte for byte.
    let json = serde_json::to_string(&PasacConfig::default()).unwrap();
    assert!(!json.contains("critic_input") && !json.contains("straight_through"));
    let written = serde_json::to_string(&c).unwrap();
    assert!(written.contains(r#""critic_input":"executed""#));
    let compact: PasacConfig =
        serde_json::from_str(r#"{"critic_input": "executed-code"}"#).unwrap();
    assert_eq!(compact.critic_input, CriticInput::ExecutedCode);
    let bad = PasacConfig {
        straight_through_temperature: 0.0,
        ..Default::default()
    };
    assert_eq!(
        bad.validate().unwrap_err().field,
        "straight_through_temperature"
    );
}
