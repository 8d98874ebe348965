//! `lanechange_eval::train` runs on `pasac::train` (one loop for the workspace). Regression:
//! that move must not change training. The reference here is the loop `train` had before it,
//! written out step by step with the agent's own `act` / `observe` / `update`: the same episode
//! seeds, the road end stored as the config says, so the same agent must come out bit for bit.

use lanechange_eval::env::{Action, LaneChangeEnv, OBS_DIM};
use lanechange_eval::train::{TrainConfig, action_space, train, training_episode_seed};
use pasac::{Agent, Device, HybridAction, Transition};

fn tiny(bootstrap_at_road_end: bool) -> TrainConfig {
    let mut cfg = TrainConfig {
        steps: 900,
        seed: 3,
        checkpoint_every: 400,
        bootstrap_at_road_end,
        ..TrainConfig::default()
    };
    cfg.pasac.hidden = vec![16, 16];
    cfg.pasac.batch_size = 32;
    cfg.pasac.learning_starts = 200;
    // Short episodes, so that several end (and reset with their own seeds) within the run.
    cfg.env.scenario.time_limit = 20.0;
    cfg
}

/// The pre-refactor loop of `lanechange_eval::train`, without its file output.
fn reference(cfg: &TrainConfig) -> (Agent, u64) {
    #[allow(deprecated)]
    let mut agent = Agent::new(
        cfg.pasac.clone(),
        OBS_DIM,
        action_space(&cfg.env).unwrap(),
        Device::ndarray(),
        cfg.seed,
    )
    .unwrap();
    let scale = cfg.env.obs;
    let mut env = LaneChangeEnv::new(cfg.env, training_episode_seed(cfg.seed, 0)).unwrap();
    let mut episode = 0;
    let mut obs = env
        .reset(training_episode_seed(cfg.seed, episode))
        .unwrap()
        .normalized(&scale);
    let mut action = HybridAction::zeros(agent.action_space());
    for _ in 0..cfg.steps {
        agent.act_into(&obs, &mut action).unwrap();
        let s = env
            .step(Action {
                accel: f64::from(action.continuous[0]),
                change_lane: action.discrete == 1,
            })
            .unwrap();
        let next = s.obs.normalized(&scale);
        let road_end = cfg.bootstrap_at_road_end
            && matches!(s.info.status, traffic_sim::EpisodeStatus::ReachedEnd);
        agent
            .observe(Transition {
                obs: &obs,
                action: &action,
                reward: s.reward as f32,
                next_obs: &next,
                terminated: s.terminated && !road_end,
                truncated: s.truncated || road_end,
            })
            .unwrap();
        for _ in 0..agent.config().gradient_steps {
            if agent.update().unwrap().is_none() {
                break;
            }
        }
        obs = next;
        if s.terminated || s.truncated {
            episode += 1;
            obs = env
                .reset(training_episode_seed(cfg.seed, episode))
                .unwrap()
                .normalized(&scale);
        }
    }
    (agent, episode)
}

#[test]
fn regression_unified_training_loop_trains_the_same_agent() {
    for bootstrap in [true, false] {
        let cfg = tiny(bootstrap);
        let dir = std::env::temp_dir().join(format!(
            "lanechange-training-loop-{}-{bootstrap}",
            std::process::id()
        ));
        let out = train(&cfg, &dir, |_| {}, |_| {}).unwrap();
        let (mut expected, episodes) = reference(&cfg);
        assert!(
            episodes >= 3,
            "{episodes} episodes: too few to test the seeding"
        );
        assert_eq!(out.episodes, episodes);
        #[allow(deprecated)]
        let mut got = Agent::load(&out.checkpoint, Device::ndarray()).unwrap();
        assert_eq!(got.updates(), expected.updates());
        assert_eq!(got.env_steps(), expected.env_steps());
        for x in [[0.3f32; OBS_DIM], [1.0; OBS_DIM], [0.0; OBS_DIM]] {
            let (a, b) = (
                got.act_deterministic(&x).unwrap(),
                expected.act_deterministic(&x).unwrap(),
            );
            assert_eq!(a.discrete, b.discrete);
            assert_eq!(a.continuous[0].to_bits(), b.continuous[0].to_bits());
        }
        // The periodic checkpoint came through the callback.
        assert!(dir.join("checkpoint_400.pasac").exists());
        assert!(dir.join("checkpoint_800.pasac").exists());
        let log = lanechange_eval::train::read_log(&out.log).unwrap();
        assert_eq!(log.len() as u64, episodes);
        std::fs::remove_dir_all(&dir).ok();
    }
}

/// What only the learner sees, through `PasacEnv`: its rewards are the environment's times
/// `reward_scale`, and under `ActionReading::AccelChange` its action `u` commands `a_ego + u`
/// (clipped to the ego's bounds). Checked step by step against the plain environment on the same
/// seed commanded by hand.
#[test]
fn pasac_env_scales_rewards_and_reads_the_action_as_the_learner_was_configured() {
    use lanechange_eval::train::{ActionReading, PasacEnv};
    use pasac::Environment;
    let cfg = lanechange_eval::env::EnvConfig::default();
    let reading = ActionReading::AccelChange { max_change: 0.5 };
    let mut plain = LaneChangeEnv::new(cfg, 11).unwrap();
    let mut learner = PasacEnv::new(LaneChangeEnv::new(cfg, 11).unwrap(), true)
        .with_reward_scale(10.0)
        .with_action_reading(reading);
    let mut obs = [0.0f32; OBS_DIM];
    learner.reset(Some(11), &mut obs).unwrap();
    let mut o = plain.reset(11).unwrap();
    let mut next = [0.0f32; OBS_DIM];
    // Accelerate by 0.5 a step past a_max = 2.6 (the clip), then brake by 0.5 a step.
    let us = [0.5f32; 8].into_iter().chain([-0.5f32; 4]);
    for u in us {
        let a = (o.a_ego + f64::from(u)).clamp(cfg.sim.ego.a_min, cfg.sim.ego.a_max);
        let by_hand = plain
            .step(Action {
                accel: a,
                change_lane: false,
            })
            .unwrap();
        let action = HybridAction {
            discrete: 0,
            continuous: vec![u],
            weights: vec![1.0, 0.0],
        };
        let out = learner.step(&action, &mut next).unwrap();
        assert_eq!(out.reward, (by_hand.reward * 10.0) as f32);
        assert_eq!(learner.inner().observation(), by_hand.obs);
        o = by_hand.obs;
    }
    assert!(
        (o.a_ego - (cfg.sim.ego.a_max - 2.0)).abs() < 1e-9,
        "{}",
        o.a_ego
    );
    // A bad factor or bound is an error naming the field, before any training.
    let mut bad = TrainConfig {
        reward_scale: 0.0,
        ..TrainConfig::default()
    };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("reward_scale")
    );
    bad.reward_scale = 1.0;
    bad.action = ActionReading::AccelChange { max_change: -1.0 };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("action.accel_change.max_change")
    );
}
