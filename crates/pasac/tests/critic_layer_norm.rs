//! `PasacConfig::critic_layer_norm`: the value networks' hidden layers normalised before their
//! ReLU. Expectation by hand from the agent's own parameters (the option adds none): V(s) is
//! `relu(LN(s W1 + b1)) W2 + b2` with `LN(h) = (h - mean h) / sqrt(var h + 1e-5)`.

mod common;

use common::small::{self, first_update, mlp_params};
use pasac::PasacConfig;

/// V of the small agent's one-hidden-layer value network by hand, normed or not.
fn value_by_hand(params: &[f32], obs: &[f32], norm: bool) -> f32 {
    let (d_in, h) = (small::OBS, 8);
    let (w1, rest) = params.split_at(d_in * h);
    let (b1, rest) = rest.split_at(h);
    let (w2, b2) = rest.split_at(h);
    let pre: Vec<f32> = (0..h)
        .map(|j| b1[j] + (0..d_in).map(|i| obs[i] * w1[i * h + j]).sum::<f32>())
        .collect();
    let hidden: Vec<f32> = if norm {
        let mean = pre.iter().sum::<f32>() / h as f32;
        let var = pre.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / h as f32;
        pre.iter()
            .map(|x| (x - mean) / (var + 1e-5).sqrt())
            .collect()
    } else {
        pre
    };
    b2[0]
        + hidden
            .iter()
            .zip(w2)
            .map(|(x, w)| x.max(0.0) * w)
            .sum::<f32>()
}

#[test]
fn the_value_network_is_normed_before_each_relu_and_its_parameters_are_unchanged() {
    let mut plain = small::agent(PasacConfig::default());
    let mut normed = small::agent(PasacConfig {
        critic_layer_norm: true,
        ..Default::default()
    });
    let params = mlp_params(&plain.networks().value);
    assert_eq!(params, mlp_params(&normed.networks().value));
    let mut differ = false;
    for obs in [[0.3f32, -0.7], [-1.2, 0.4], [2.0, 1.5]] {
        let (p, n) = (
            plain.state_value(&obs).unwrap(),
            normed.state_value(&obs).unwrap(),
        );
        assert!(
            (p - value_by_hand(&params, &obs, false)).abs() < 1e-5,
            "{p}"
        );
        assert!((n - value_by_hand(&params, &obs, true)).abs() < 1e-5, "{n}");
        differ |= (p - n).abs() > 1e-3;
    }
    assert!(differ, "the norm must change V somewhere");
}

#[test]
fn a_normed_update_is_finite_and_not_the_plain_one() {
    let plain = first_update(PasacConfig::default());
    let normed = first_update(PasacConfig {
        critic_layer_norm: true,
        ..Default::default()
    });
    for x in [normed.q_loss, normed.v_loss, normed.actor_loss] {
        assert!(x.is_finite(), "{normed:?}");
    }
    assert!(
        (plain.q_loss - normed.q_loss).abs() > 1e-6,
        "{plain:?} {normed:?}"
    );
    assert!(
        (plain.v_loss - normed.v_loss).abs() > 1e-6,
        "{plain:?} {normed:?}"
    );
}
