//! `ParamHeads::Coded`: every action's parameter is the dot product of its code and one set of
//! actor outputs.
//!
//! Expectations by construction, not from a run: actions with the same code get the same
//! parameter in every state; a parameter changes as its code does (so the tie can fail); the
//! actor's last layer has the tied width; spaces the tie cannot serve are refused with a typed
//! error.

mod common;

use pasac::{Agent, AgentError, Bound, HybridActionSpace, ParamHeads, PasacConfig};

fn space(codes: Vec<Vec<f32>>) -> HybridActionSpace {
    HybridActionSpace::new(3, vec![], vec![vec![Bound::new(-1.0, 1.0)]; 3])
        .unwrap()
        .with_action_codes(codes)
        .unwrap()
}

/// Two transitions, `[p0, p1, p2 | w0, w1, w2]` actions executing action 0 and action 2, and
/// their reparameterisation noise.
fn batch() -> (pasac::replay::Batch, Vec<f32>) {
    let batch = pasac::replay::Batch {
        size: 2,
        obs: vec![0.1, 0.2, -0.3, 0.4],
        actions: vec![
            0.5, -0.5, 0.1, 0.9, -0.2, 0.0, 0.7, 0.3, 0.2, 0.1, -0.7, 0.8,
        ],
        rewards: vec![1.0, -0.5],
        next_obs: vec![0.0, 0.1, 0.2, 0.3],
        not_done: vec![1.0, 0.0],
    };
    (batch, (0..12).map(|i| 0.1 * i as f32 - 0.6).collect())
}

fn config() -> PasacConfig {
    PasacConfig {
        hidden: vec![8, 8],
        param_heads: ParamHeads::Coded,
        ..Default::default()
    }
}

#[test]
fn actions_with_the_same_code_get_the_same_parameter() {
    // Actions 0 and 1 described alike, action 2 not.
    let mut agent = Agent::new(
        config(),
        2,
        space(vec![vec![1.0, 0.0], vec![1.0, 0.0], vec![0.0, 1.0]]),
        common::device(),
        7,
    )
    .unwrap();
    // Each half of the raw output: (2 code entries + 1 intercept) * 1 parameter + 3 weights.
    assert_eq!(agent.networks().actor.d_out(), 2 * (3 + 3));
    let check = |agent: &mut Agent| {
        for obs in [[0.1, -0.4], [0.9, 0.3], [-0.5, 0.0]] {
            let a = agent.act_deterministic(&obs).unwrap();
            assert_eq!(a.continuous[0], a.continuous[1]);
            assert_ne!(a.continuous[0], a.continuous[2]);
        }
    };
    check(&mut agent);
    // Training moves the tied outputs, never the tie: after updates on a batch that executed
    // actions 0 and 2 only, action 1's parameter still equals action 0's.
    let (batch, eps) = batch();
    let before = agent.act_deterministic(&[0.1, -0.4]).unwrap();
    for _ in 0..5 {
        agent.update_on_batch(&batch, &eps).unwrap();
    }
    assert_ne!(agent.act_deterministic(&[0.1, -0.4]).unwrap(), before);
    check(&mut agent);
}

#[test]
fn coded_heads_round_trip_through_a_checkpoint_and_train() {
    let mut agent = Agent::new(
        config(),
        2,
        space(vec![vec![1.0, 0.0], vec![0.0, 1.0], vec![1.0, 1.0]]),
        common::device(),
        8,
    )
    .unwrap();
    let bytes = agent.to_checkpoint_bytes().unwrap();
    let mut back = Agent::from_checkpoint_bytes(&bytes, common::device()).unwrap();
    assert_eq!(back.to_checkpoint_bytes().unwrap(), bytes);
    let obs = [0.3, 0.2];
    assert_eq!(
        agent.act_deterministic(&obs).unwrap(),
        back.act_deterministic(&obs).unwrap()
    );
    let (batch, eps) = batch();
    let (stats, grads) = agent.update_on_batch(&batch, &eps).unwrap();
    assert!(stats.actor_loss.is_finite() && stats.entropy.is_finite());
    // The tied last layer got a gradient: the actor's last weight tensor is [8, 12].
    let last = grads.actor.len() - 2;
    assert_eq!(grads.actor[last].len(), 8 * 12);
    assert!(grads.actor[last].iter().any(|g| *g != 0.0));
}

#[test]
fn coded_heads_refuse_spaces_without_codes_or_with_uneven_parameters() {
    let b = Bound::new(-1.0, 1.0);
    let plain = HybridActionSpace::new(2, vec![], vec![vec![b], vec![b]]).unwrap();
    let err = Agent::new(config(), 2, plain, common::device(), 1)
        .err()
        .unwrap();
    assert!(matches!(err, AgentError::ParamHeads { .. }), "{err}");
    assert!(err.to_string().contains("action codes"));
    let uneven = HybridActionSpace::new(2, vec![], vec![vec![b], vec![b, b]])
        .unwrap()
        .with_action_codes(vec![vec![0.0], vec![1.0]])
        .unwrap();
    let err = Agent::new(config(), 2, uneven, common::device(), 1)
        .err()
        .unwrap();
    assert!(
        err.to_string().contains("same number of parameters"),
        "{err}"
    );
    let c: PasacConfig = serde_json::from_str(r#"{"param_heads": "coded"}"#).unwrap();
    assert_eq!(c.param_heads, ParamHeads::Coded);
    assert!(
        !serde_json::to_string(&PasacConfig::default())
            .unwrap()
            .contains("param_heads")
    );
}
