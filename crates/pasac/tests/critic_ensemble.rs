//! `PasacConfig::critics`: an ensemble of soft Q networks whose minimum drives the actor.
//!
//! Expectations from the losses' definitions (crate docs), worked by hand on networks whose
//! outputs are constants: every critic's last layer has zero weights, so `Q_i(s, a) = c_i` for
//! any input, and the target V's likewise, so `V_target(s') = 0.5`. Then the critics' loss is the
//! mean over critics and rows of `(c_i - y)^2` with `y = r + gamma * not_done * 0.5`, and the
//! actor's loss is `alpha * mean log pi - min_i c_i`: the minimum over all five, not over the
//! first two. [`Agent::q_values_into`] and [`Agent::state_value`] read the same networks.

mod common;

use burn::module::Param;
use burn::tensor::{Tensor, TensorData};
use common::small;
use pasac::nets::{Mlp, Networks};
use pasac::{Agent, CriticReduction, PasacConfig, UpdateStats};

const C: [f32; 5] = [3.0, 2.0, 1.5, -0.5, 4.0];
const V_NEXT: f32 = 0.5;

fn ensemble(critics: usize) -> Agent {
    small::agent(PasacConfig {
        critics,
        learn_alpha: false,
        alpha: 0.2,
        ..Default::default()
    })
}

/// The agent's networks with constant critics `C` and a constant target V.
fn constant_outputs(agent: &Agent) -> Networks {
    let mut nets = agent.networks().clone();
    let device = agent.device().clone();
    let last = nets.critic.layers.last_mut().unwrap();
    let [n, d_in, _] = last.weight.dims();
    last.weight = Param::from_tensor(Tensor::from_data(
        TensorData::new(vec![0.0f32; n * d_in], [n, d_in, 1]),
        &device,
    ));
    last.bias = Param::from_tensor(Tensor::from_data(
        TensorData::new(C[..n].to_vec(), [n, 1, 1]),
        &device,
    ));
    constant_output(&mut nets.value_target, V_NEXT, &device);
    nets
}

/// Zeroes a one-output MLP's last weights and sets its bias to `value`: the network outputs
/// `value` for every input.
fn constant_output(m: &mut Mlp, value: f32, device: &burn::tensor::Device) {
    let last = m.layers.last_mut().unwrap();
    let [d_in, _] = last.weight.dims();
    last.weight = Param::from_tensor(Tensor::from_data(
        TensorData::new(vec![0.0f32; d_in], [d_in, 1]),
        device,
    ));
    last.bias = Param::from_tensor(Tensor::from_data(TensorData::new(vec![value], [1]), device));
}

/// One update of an agent under `config` with the constant critics `C` (and V constant at
/// `value` when given), on the shared batch and noise.
fn constant_step(config: PasacConfig, value: Option<f32>) -> UpdateStats {
    let mut agent = small::agent(config);
    let mut nets = constant_outputs(&agent);
    if let Some(v) = value {
        let device = agent.device().clone();
        constant_output(&mut nets.value, v, &device);
    }
    agent.set_networks(nets).unwrap();
    agent
        .update_on_batch(&small::batch(), &small::eps())
        .unwrap()
        .0
}

/// A config with `critics` constant critics and a fixed temperature `alpha`.
fn fixed_alpha(critics: usize, alpha: f32) -> PasacConfig {
    PasacConfig {
        critics,
        learn_alpha: false,
        alpha,
        ..Default::default()
    }
}

fn assert_near(what: &str, got: f32, hand: f32) {
    assert!(
        (got - hand).abs() <= 1e-5,
        "{what}: {got} against the hand value {hand}"
    );
}

#[test]
fn five_critics_train_each_and_the_actor_follows_their_minimum() {
    let mut agent = ensemble(5);
    assert_eq!(agent.networks().critic.len(), 5);
    let nets = constant_outputs(&agent);
    agent.set_networks(nets).unwrap();
    let batch = small::batch();
    let (stats, _) = agent.update_on_batch(&batch, &small::eps()).unwrap();

    let gamma = agent.config().gamma;
    let y: Vec<f32> = batch
        .rewards
        .iter()
        .zip(&batch.not_done)
        .map(|(r, nd)| r + gamma * nd * V_NEXT)
        .collect();
    let q_loss = C
        .iter()
        .flat_map(|c| y.iter().map(move |y| (c - y) * (c - y)))
        .sum::<f32>()
        / (C.len() * y.len()) as f32;
    assert!(
        (stats.q_loss - q_loss).abs() <= 1e-5,
        "q_loss {} against the hand value {q_loss}",
        stats.q_loss
    );
    assert_eq!((stats.q1_mean, stats.q2_mean), (C[0], C[1]));
    // -0.5 is the fourth critic's: the twin's minimum would be 2.0.
    let actor_loss = -0.2 * stats.entropy - (-0.5);
    assert!(
        (stats.actor_loss - actor_loss).abs() <= 1e-5,
        "actor_loss {} against the hand value {actor_loss}",
        stats.actor_loss
    );
}

#[test]
fn the_twin_is_the_ensemble_of_two() {
    let mut agent = ensemble(2);
    let nets = constant_outputs(&agent);
    agent.set_networks(nets).unwrap();
    let (stats, _) = agent
        .update_on_batch(&small::batch(), &small::eps())
        .unwrap();
    let actor_loss = -0.2 * stats.entropy - 2.0;
    assert!((stats.actor_loss - actor_loss).abs() <= 1e-5);
}

#[test]
fn the_ensemble_survives_a_checkpoint() {
    let mut agent = ensemble(4);
    for _ in 0..2 {
        agent
            .update_on_batch(&small::batch(), &small::eps())
            .unwrap();
    }
    let bytes = agent.to_checkpoint_bytes().unwrap();
    let mut back = Agent::from_checkpoint_bytes(&bytes, common::device()).unwrap();
    assert_eq!(back.config().critics, 4);
    assert_eq!(small::params(&back), small::params(&agent));
    let (a, b) = (
        agent
            .update_on_batch(&small::batch(), &small::eps())
            .unwrap()
            .0,
        back.update_on_batch(&small::batch(), &small::eps())
            .unwrap()
            .0,
    );
    assert_eq!(a, b, "the restored agent takes the same next step");
}

#[test]
fn fewer_than_two_critics_are_rejected_by_name() {
    for critics in [0, 1] {
        let config = PasacConfig {
            critics,
            ..Default::default()
        };
        assert_eq!(config.validate().unwrap_err().field, "critics");
    }
}

#[test]
fn q_values_read_every_critic() {
    let mut agent = ensemble(5);
    let nets = constant_outputs(&agent);
    agent.set_networks(nets).unwrap();
    let obs = [0.3, -0.6];
    let action = agent.act_deterministic(&obs).unwrap();
    let mut q = Vec::new();
    agent.q_values_into(&obs, &action, &mut q).unwrap();
    assert_eq!(q, C.to_vec());
    assert!(agent.q_values_into(&[0.3], &action, &mut q).is_err());
    assert!(
        agent
            .q_values_into(&[f32::NAN, 0.0], &action, &mut q)
            .is_err()
    );
}

#[test]
fn q_values_are_what_an_update_sees_of_a_stored_action() {
    let mut agent = ensemble(3);
    let obs = [0.2, 0.5];
    let mut action = agent.act_deterministic(&obs).unwrap();
    action.continuous[1] = -0.25;
    let mut q = Vec::new();
    agent.q_values_into(&obs, &action, &mut q).unwrap();
    // The stored form of the action: weights back to [-1, 1], parameters already there.
    let unit: Vec<f32> = action
        .continuous
        .iter()
        .copied()
        .chain(action.weights.iter().map(|w| 2.0 * w - 1.0))
        .collect();
    let batch = pasac::replay::Batch {
        size: 1,
        obs: obs.to_vec(),
        actions: unit,
        rewards: vec![0.0],
        next_obs: obs.to_vec(),
        not_done: vec![1.0],
    };
    let eps = vec![0.0; small::ACT];
    let (stats, _) = agent.update_on_batch(&batch, &eps).unwrap();
    assert!(
        (stats.q1_mean - q[0]).abs() <= 1e-6,
        "{} against {}",
        stats.q1_mean,
        q[0]
    );
    assert!(
        (stats.q2_mean - q[1]).abs() <= 1e-6,
        "{} against {}",
        stats.q2_mean,
        q[1]
    );
}

#[test]
fn state_value_is_v() {
    let mut agent = ensemble(2);
    let mut nets = constant_outputs(&agent);
    let device = agent.device().clone();
    constant_output(&mut nets.value, -1.25, &device);
    agent.set_networks(nets).unwrap();
    assert_eq!(agent.state_value(&[0.9, -0.1]).unwrap(), -1.25);
    assert!(agent.state_value(&[0.9]).is_err());
}

/// Under `actor_q = "mean"` the actor's loss subtracts the critics' mean, here
/// `(3 + 2 + 1.5 - 0.5) / 4 = 1.5` against the minimum's -0.5, while the critics' and V's
/// losses are those of the minimum (V's target keeps it): the same networks, batch and noise
/// under both readings.
#[test]
fn the_mean_reading_moves_the_actor_and_leaves_the_targets() {
    let step = |actor_q| {
        let config = PasacConfig {
            actor_q,
            ..fixed_alpha(4, 0.2)
        };
        constant_step(config, None)
    };
    let (min, mean) = (step(CriticReduction::Min), step(CriticReduction::Mean));
    assert_near(
        "min: actor_loss",
        min.actor_loss,
        -0.2 * min.entropy - (-0.5),
    );
    assert_near(
        "mean: actor_loss",
        mean.actor_loss,
        -0.2 * mean.entropy - 1.5,
    );
    assert_eq!(min.entropy, mean.entropy, "the same sample under both");
    assert_eq!(min.q_loss, mean.q_loss);
    assert_eq!(
        min.v_loss, mean.v_loss,
        "V's target is the minimum under both"
    );
}

#[test]
fn the_mean_reading_reads_from_toml_and_is_omitted_while_min() {
    let config: PasacConfig = toml::from_str("critics = 5\nactor_q = \"mean\"").unwrap();
    assert_eq!(config.actor_q, CriticReduction::Mean);
    let twin = serde_json::to_string(&PasacConfig::default()).unwrap();
    assert!(!twin.contains("actor_q"), "{twin}");
    assert!(toml::from_str::<PasacConfig>("actor_q = \"median\"").is_err());
}

/// The lower bound `mean - stds * std` by hand on `C[..4] = [3, 2, 1.5, -0.5]`: mean 1.5,
/// squared deviations 2.25, 0.25, 0, 4, so the population variance 6.5 / 4 = 1.625 and with
/// `stds = 0.6` the bound 1.5 - 0.6 * 1.274755 = 0.735147; on the twin `[3, 2]` with `stds = 1`
/// it is the minimum, 2.5 - 0.5 = 2.
#[test]
fn the_lower_bound_reading_is_mean_minus_stds_deviations() {
    for (critics, stds, bound) in [(4, 0.6, 0.735_147), (2, 1.0, 2.0), (4, 0.0, 1.5)] {
        let config = PasacConfig {
            actor_q: CriticReduction::LowerBound { stds },
            ..fixed_alpha(critics, 0.2)
        };
        let stats = constant_step(config, None);
        let what = format!("{critics} critics, {stds} stds: actor_loss");
        assert_near(&what, stats.actor_loss, -0.2 * stats.entropy - bound);
    }
}

#[test]
fn the_lower_bound_refuses_a_negative_or_nan_width_by_name() {
    for stds in [-0.1, f32::NAN, f32::INFINITY] {
        let config = PasacConfig {
            actor_q: CriticReduction::LowerBound { stds },
            ..Default::default()
        };
        let e = config.validate().unwrap_err();
        assert_eq!(e.field, "actor_q", "{stds}");
        assert!(e.reason.contains("stds"), "{}", e.reason);
    }
    let config: PasacConfig =
        toml::from_str("critics = 5\nactor_q = { lower-bound = { stds = 0.6 } }").unwrap();
    assert_eq!(config.actor_q, CriticReduction::LowerBound { stds: 0.6 });
}

/// `value_critics = Some(2)` on five constant critics `C`: with alpha 0 and a constant V of -1.25,
/// V's loss is `0.5 * (-1.25 - min(3, 2))^2 = 5.28125` against all five's
/// `0.5 * (-1.25 - (-0.5))^2 = 0.28125`, and the actor still subtracts the minimum of all five.
#[test]
fn value_critics_narrows_vs_target_and_leaves_the_actor() {
    for (value_critics, v_loss) in [(Some(2), 5.28125), (None, 0.28125), (Some(5), 0.28125)] {
        let config = PasacConfig {
            value_critics,
            ..fixed_alpha(5, 0.0)
        };
        let stats = constant_step(config, Some(-1.25));
        assert_near(&format!("{value_critics:?}: v_loss"), stats.v_loss, v_loss);
        assert_near(
            &format!("{value_critics:?}: actor_loss"),
            stats.actor_loss,
            0.5,
        );
    }
}

#[test]
fn value_critics_outside_the_ensemble_is_refused_by_name() {
    for (critics, n) in [(5, 0), (5, 6), (2, 3)] {
        let config = PasacConfig {
            critics,
            value_critics: Some(n),
            ..Default::default()
        };
        assert_eq!(config.validate().unwrap_err().field, "value_critics", "{n}");
    }
}
