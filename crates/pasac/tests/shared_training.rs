//! `train_shared`: several agents on one stream of experience take turns acting by episode,
//! and each stores every transition and takes its own updates.

mod common;

use std::ops::ControlFlow;

use pasac::toy::TwoStepReach;
use pasac::{Agent, Environment, HybridAction, PasacConfig, StepOutcome, TrainError, train_shared};

/// TwoStepReach, recording every action it is given.
struct Recording {
    inner: TwoStepReach,
    actions: Vec<HybridAction>,
}

impl Environment for Recording {
    type Error = std::convert::Infallible;
    fn obs_dim(&self) -> usize {
        self.inner.obs_dim()
    }
    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), Self::Error> {
        self.inner.reset(seed, obs)
    }
    fn step(&mut self, a: &HybridAction, next: &mut [f32]) -> Result<StepOutcome, Self::Error> {
        self.actions.push(a.clone());
        self.inner.step(a, next)
    }
}

fn agent(seed: u64, learning_starts: usize) -> Agent {
    let config = PasacConfig {
        hidden: vec![8],
        learning_starts,
        batch_size: 4,
        random_warmup: true,
        ..Default::default()
    };
    Agent::new(
        config,
        2,
        TwoStepReach::action_space(),
        common::device(),
        seed,
    )
    .unwrap()
}

#[test]
fn agents_take_turns_by_episode_and_every_agent_stores_every_step() {
    // No update within the run: each agent's actions are its own warm-up stream, so the
    // actions of episodes 0 and 2 must be agent 0's first four draws, those of 1 and 3 agent 1's.
    let mut agents = vec![agent(5, 1000), agent(6, 1000)];
    let mut env = Recording {
        inner: TwoStepReach::new(1),
        actions: Vec::new(),
    };
    let out = train_shared(
        &mut agents,
        &mut env,
        8,
        |_| None,
        |_, _| ControlFlow::<()>::Continue(()),
    )
    .unwrap();
    assert_eq!(out.summary.episodes, 4);
    let obs = [0.0, 0.0];
    let draws = |seed| {
        let mut fresh = agent(seed, 1000);
        (0..4).map(|_| fresh.act(&obs).unwrap()).collect::<Vec<_>>()
    };
    let (first, second) = (draws(5), draws(6));
    assert_ne!(first, second);
    let expected: Vec<HybridAction> =
        [&first[0..2], &second[0..2], &first[2..4], &second[2..4]].concat();
    assert_eq!(env.actions, expected);
    for a in &agents {
        assert_eq!((a.env_steps(), a.replay().len()), (8, 8));
    }
}

#[test]
fn every_agent_takes_its_own_updates_and_an_empty_slice_is_refused() {
    let mut agents = vec![agent(1, 10), agent(2, 10), agent(3, 10)];
    let mut env = TwoStepReach::new(2);
    let mut reported = 0;
    let out = train_shared(
        &mut agents,
        &mut env,
        30,
        |_| None,
        |_, e| {
            reported += usize::from(matches!(e, pasac::TrainEvent::Update(_)));
            ControlFlow::<()>::Continue(())
        },
    )
    .unwrap();
    // Updates start once 10 transitions are stored: steps 10..=30 each update all three.
    for a in &agents {
        assert_eq!(a.updates(), 21);
    }
    assert_eq!((out.summary.updates, reported), (63, 63));
    let err = train_shared(
        &mut [],
        &mut env,
        5,
        |_| None,
        |_, _| ControlFlow::<()>::Continue(()),
    )
    .unwrap_err();
    assert!(matches!(err, TrainError::NoAgents), "{err}");
}
