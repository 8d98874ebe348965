//! `PasacConfig::actor_average_tau`: a Polyak average of the actor for the greedy policy.
//!
//! Expectations from the definition `average <- tau * actor + (1 - tau) * average`, starting
//! at the initial actor, worked by hand from the actor's own parameters after each update: with
//! `tau = 0.5` after two updates the average is `a2 / 2 + a1 / 4 + a0 / 4`; with `tau = 1` it is
//! the actor. The average must not change training: the actor, critics and V follow the same
//! path with and without it.

mod common;

use common::small::{self, mlp_params, params};
use pasac::{Agent, PasacConfig};

fn averaged(tau: Option<f32>) -> Agent {
    small::agent(PasacConfig {
        actor_average_tau: tau,
        ..Default::default()
    })
}

fn update(agent: &mut Agent) {
    agent
        .update_on_batch(&small::batch(), &small::eps())
        .unwrap();
}

fn average(agent: &Agent) -> Vec<f32> {
    mlp_params(agent.networks().actor_average.as_ref().unwrap())
}

fn greedy(agent: &mut Agent, obs: &[f32]) -> (usize, Vec<f32>) {
    let a = agent.act_deterministic(obs).unwrap();
    (a.discrete, [a.continuous, a.weights].concat())
}

#[test]
fn the_average_is_the_hand_worked_polyak_sum_of_the_actors() {
    let mut agent = averaged(Some(0.5));
    let mut actors = vec![mlp_params(&agent.networks().actor)];
    assert_eq!(
        average(&agent),
        actors[0],
        "the average starts at the actor"
    );
    for _ in 0..2 {
        update(&mut agent);
        actors.push(mlp_params(&agent.networks().actor));
    }
    assert_ne!(actors[2], actors[1]);
    for (i, &avg) in average(&agent).iter().enumerate() {
        let want = 0.5 * actors[2][i] + 0.25 * actors[1][i] + 0.25 * actors[0][i];
        assert!((avg - want).abs() <= 1e-6, "{i}: {avg} against {want}");
    }
}

#[test]
fn the_average_does_not_change_training() {
    let (mut plain, mut avg) = (averaged(None), averaged(Some(0.1)));
    for _ in 0..3 {
        update(&mut plain);
        update(&mut avg);
    }
    assert_eq!(params(&plain), params(&avg));
    assert!(plain.networks().actor_average.is_none());
}

#[test]
fn the_greedy_policy_reads_the_average() {
    let obs = [0.4, -0.2];
    let mut fresh = averaged(None);
    let before = greedy(&mut fresh, &obs);
    // tau = 1: the average is the actor, so the greedy policy is the plain agent's.
    let (mut plain, mut one) = (averaged(None), averaged(Some(1.0)));
    // A tiny tau: the average stays (to f32 rounding) at the initial actor.
    let mut slow = averaged(Some(1e-9));
    for _ in 0..5 {
        update(&mut plain);
        update(&mut one);
        update(&mut slow);
    }
    let mut online = pasac::HybridAction::zeros(slow.action_space());
    slow.act_deterministic_online_into(&obs, &mut online)
        .unwrap();
    let plain_greedy = greedy(&mut plain, &obs);
    assert_eq!(
        (
            online.discrete,
            [online.continuous, online.weights].concat()
        ),
        plain_greedy,
        "the online greedy action ignores the average"
    );
    assert_eq!(average(&one), mlp_params(&one.networks().actor));
    assert_eq!(greedy(&mut one, &obs), greedy(&mut plain, &obs));
    let (after, still) = (greedy(&mut plain, &obs), greedy(&mut slow, &obs));
    assert_ne!(
        after.1, before.1,
        "five updates move the actor's greedy parameters"
    );
    for (s, b) in still.1.iter().zip(&before.1) {
        assert!((s - b).abs() <= 1e-6, "{s} against the initial {b}");
    }
}

#[test]
fn the_average_survives_a_checkpoint() {
    let mut agent = averaged(Some(0.3));
    for _ in 0..3 {
        update(&mut agent);
    }
    let bytes = agent.to_checkpoint_bytes().unwrap();
    let mut back = Agent::from_checkpoint_bytes(&bytes, common::device()).unwrap();
    assert_eq!(average(&back), average(&agent));
    let obs = [0.1, 0.7];
    assert_eq!(greedy(&mut back, &obs), greedy(&mut agent, &obs));
}

#[test]
fn bad_taus_are_rejected_by_name() {
    for tau in [0.0, -0.5, 1.5, f32::NAN] {
        let config = PasacConfig {
            actor_average_tau: Some(tau),
            ..Default::default()
        };
        assert_eq!(config.validate().unwrap_err().field, "actor_average_tau");
    }
}
