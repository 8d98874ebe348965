//! `ActionReading::MpcResidual`: the learner's continuous action corrects the current lane's MPC
//! (the ACC row's controller), and its lane decision is its own. Checked against the ACC row's
//! own episodes, which the reading must reproduce when the learner adds nothing.

use lanechange_eval::controllers::{AccController, Controller, PasacController};
use lanechange_eval::env::{Action, EnvConfig, LaneChangeEnv, OBS_DIM};
use lanechange_eval::probe::{free_road_observation, sweep};
use lanechange_eval::train::{
    ActionDecoder, ActionReading, PasacEnv, TrainConfig, learner_action_space,
};
use pasac::{Agent, Device, Environment, HybridAction, PasacConfig};

const RESIDUAL: ActionReading = ActionReading::MpcResidual {
    max_residual: 0.5,
    dead_zone: 0.0,
    solve_every: 1,
};

/// The learner's environment under the reading with the action `u` and no change request
/// against the ACC row on the same seed: every reward and observation equal, step by step, for
/// `u = 0`. So the reading hands the learner the MPC's driving itself, not an approximation.
#[test]
fn the_residual_zero_drives_exactly_as_the_acc_row() {
    let env = EnvConfig::default();
    // Seed 7 meets a leader the MPC brakes for at 4.3 m/s² (found by driving the ACC row).
    let seed = 7;
    let mut learner =
        PasacEnv::new(LaneChangeEnv::new(env, seed).unwrap(), true).with_action_reading(RESIDUAL);
    let mut plain = LaneChangeEnv::new(env, seed).unwrap();
    let mut acc = AccController::new(&env).unwrap();
    let mut obs = vec![0.0; OBS_DIM];
    learner.reset(Some(seed), &mut obs).unwrap();
    let mut o = plain.reset(seed).unwrap();
    acc.reset();
    let action = HybridAction::zeros(&learner_action_space(&env, &RESIDUAL).unwrap());
    let mut next = vec![0.0; OBS_DIM];
    let mut braked = false;
    for step in 0..10_000 {
        let out = learner.step(&action, &mut next).unwrap();
        let a = acc.act(&o).unwrap();
        braked |= a.accel < -1.0;
        let s = plain.step(a).unwrap();
        assert_eq!(out.reward, s.reward as f32, "step {step}");
        assert_eq!(next, s.obs.normalized(&env.obs).to_vec(), "step {step}");
        o = s.obs;
        if s.terminated || s.truncated {
            break;
        }
    }
    // The episode met traffic the MPC had to brake for, so the check is not the free road's.
    assert!(braked, "the MPC never braked: the episode checks nothing");
}

/// The command is the MPC's own at the same state plus `u`, clipped to the ego's bounds, and
/// `action_for` inverts it.
#[test]
fn the_command_is_the_mpcs_plus_the_residual_clipped_to_the_ego_bounds() {
    let env = EnvConfig::default();
    // 2 m/s below the set speed on the free road: the MPC accelerates.
    let obs = free_road_observation(&env, 11.89, 0.0).unwrap();
    let mpc = AccController::new(&env).unwrap().act(&obs).unwrap().accel;
    assert!(mpc > 0.1, "the MPC commands {mpc} below the set speed");
    let mut decoder = ActionDecoder::new(RESIDUAL, &env);
    for u in [-0.5, -0.2, 0.0, 0.3] {
        decoder.reset();
        let a = decoder.accel(u, &obs).unwrap();
        assert!((a - (mpc + u)).abs() < 1e-12, "u {u}: {a} vs {}", mpc + u);
        decoder.reset();
        assert!((decoder.action_for(a, &obs).unwrap() - u).abs() < 1e-12);
    }
    decoder.reset();
    assert_eq!(decoder.accel(10.0, &obs).unwrap(), env.sim.ego.a_max);
    decoder.reset();
    assert_eq!(decoder.accel(-20.0, &obs).unwrap(), env.sim.ego.a_min);
    assert_eq!(RESIDUAL.bound(&env), (-0.5, 0.5));
}

#[test]
fn the_stateless_functions_refuse_the_mpc_reading_by_name() {
    let env = EnvConfig::default();
    let obs = free_road_observation(&env, 13.89, 0.0).unwrap();
    let e = RESIDUAL.accel(0.0, &obs, &env).unwrap_err().to_string();
    assert!(
        e.contains("mpc_residual") && e.contains("ActionDecoder"),
        "{e}"
    );
    let e = RESIDUAL
        .action_for(0.0, &obs, &env)
        .unwrap_err()
        .to_string();
    assert!(e.contains("mpc_residual"), "{e}");
    // The other readings are stateless and keep their functions.
    assert!(ActionReading::Accel.accel(0.3, &obs, &env).is_ok());
}

#[test]
fn a_bad_residual_bound_is_refused_by_name() {
    for bad in ["0.0", "-0.5", "nan", "inf"] {
        let cfg: TrainConfig = toml::from_str(&format!(
            "action = {{ mpc_residual = {{ max_residual = {bad} }} }}"
        ))
        .unwrap();
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("action.mpc_residual.max_residual"), "{bad}: {e}");
    }
    for bad in ["-0.1", "0.5", "0.7", "nan"] {
        let cfg: TrainConfig = toml::from_str(&format!(
            "action = {{ mpc_residual = {{ max_residual = 0.5, dead_zone = {bad} }} }}"
        ))
        .unwrap();
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("action.mpc_residual.dead_zone"), "{bad}: {e}");
    }
    let good: TrainConfig =
        toml::from_str("action = { mpc_residual = { max_residual = 0.5 } }").unwrap();
    good.validate().unwrap();
    assert_eq!(good.action, RESIDUAL);
}

/// With a dead zone the correction is the output shrunk toward 0 by it: nothing inside the
/// zone, `u - dead_zone` above it (by hand: 0.4 - 0.25 = 0.15), and `action_for` inverts it
/// outside the zone.
#[test]
fn the_dead_zone_shrinks_the_output_toward_zero() {
    let env = EnvConfig::default();
    let obs = free_road_observation(&env, 11.89, 0.0).unwrap();
    let mpc = AccController::new(&env).unwrap().act(&obs).unwrap().accel;
    let zoned = ActionReading::MpcResidual {
        max_residual: 0.5,
        dead_zone: 0.25,
        solve_every: 1,
    };
    let mut decoder = ActionDecoder::new(zoned, &env);
    for (u, correction) in [
        (0.0, 0.0),
        (0.2, 0.0),
        (-0.25, 0.0),
        (0.4, 0.15),
        (-0.5, -0.25),
    ] {
        decoder.reset();
        let a = decoder.accel(u, &obs).unwrap();
        assert!(
            (a - (mpc + correction)).abs() < 1e-12,
            "u {u}: {a} vs {}",
            mpc + correction
        );
        if correction != 0.0 {
            decoder.reset();
            assert!((decoder.action_for(a, &obs).unwrap() - u).abs() < 1e-12);
        }
    }
    decoder.reset();
    assert_eq!(decoder.action_for(mpc, &obs).unwrap(), 0.0);
}

fn controller(cfg: &TrainConfig) -> PasacController {
    let env = EnvConfig::default();
    #[allow(deprecated)]
    let agent = Agent::new(
        PasacConfig {
            hidden: vec![8],
            ..Default::default()
        },
        OBS_DIM,
        learner_action_space(&env, &cfg.action).unwrap(),
        Device::ndarray(),
        7,
    )
    .unwrap();
    PasacController::from_agent(agent, &env)
        .unwrap()
        .with_learner(cfg)
}

/// A loaded policy under the reading commands the MPC's acceleration plus its own mean action,
/// step by step through an episode, and counts as stateful (its MPC filters the leader's speed).
#[test]
fn a_policy_under_the_reading_commands_the_mpcs_acceleration_plus_its_own() {
    let env = EnvConfig::default();
    let cfg = TrainConfig {
        action: RESIDUAL,
        ..TrainConfig::default()
    };
    let mut ctrl = controller(&cfg);
    assert!(ctrl.is_stateful());
    let mut twin = controller(&cfg);
    let mut acc = AccController::new(&env).unwrap();
    let mut sim = LaneChangeEnv::new(env, 5).unwrap();
    let mut obs = sim.reset(5).unwrap();
    ctrl.reset();
    acc.reset();
    for _ in 0..150 {
        let x = obs.normalized(ctrl.obs_scale());
        let mean = twin.agent_mut().act_deterministic(&x).unwrap();
        let u = f64::from(mean.continuous[0]);
        let a = ctrl.act(&obs).unwrap();
        let by_hand =
            (acc.act(&obs).unwrap().accel + u).clamp(env.sim.ego.a_min, env.sim.ego.a_max);
        assert!(
            (a.accel - by_hand).abs() < 1e-12,
            "{} vs {by_hand}",
            a.accel
        );
        let s = sim
            .step(Action {
                accel: a.accel,
                change_lane: false,
            })
            .unwrap();
        obs = s.obs;
        if s.terminated || s.truncated {
            break;
        }
    }
}

/// Regression: the probe's sweep reported the first speed's greedy action at every later speed
/// for a policy holding its decision over several steps (t68's three), since it drove one
/// controller through unrelated states as though they were one episode.
#[test]
fn the_sweep_reports_each_speeds_own_greedy_action_for_a_held_decision() {
    let env = EnvConfig::default();
    let cfg = TrainConfig {
        decision_steps: 3,
        action: ActionReading::AccelChange { max_change: 0.5 },
        ..TrainConfig::default()
    };
    let both = sweep(&mut controller(&cfg), &env, &[12.89, 14.89], &[0.0]).unwrap();
    let alone = sweep(&mut controller(&cfg), &env, &[14.89], &[0.0]).unwrap();
    assert_eq!(both[1].greedy_accel, alone[0].greedy_accel);
    assert_ne!(both[0].greedy_accel, both[1].greedy_accel);
}

/// Why `solve_every` is not a default (round 26): with `u = 0` and no change request on the
/// traffic seeds 0-19 at 0.11 veh/s, the MPC solved every third step with its plan followed in
/// between scores -4228 in all against the ACC row's -3351 (printed with `--nocapture`), seed
/// 7 -437 against -131: after braking for a cut-in, each solve raises its first input by the
/// jerk bound and leaves the rest of its plan there, so following the plan releases the brakes
/// at a third of the rate. Should the MPC's plans become drivable, this fails and the field's
/// documentation has to change with it.
#[test]
fn regression_the_plan_followed_between_solves_drives_worse_than_solving_every_step() {
    let env = EnvConfig::default();
    let every3 = ActionReading::MpcResidual {
        max_residual: 0.5,
        dead_zone: 0.0,
        solve_every: 3,
    };
    let episode = |reading: ActionReading, seed: u64| -> f64 {
        let mut learner = PasacEnv::new(LaneChangeEnv::new(env, seed).unwrap(), true)
            .with_action_reading(reading);
        let mut obs = vec![0.0; OBS_DIM];
        learner.reset(Some(seed), &mut obs).unwrap();
        let action = HybridAction::zeros(&learner_action_space(&env, &reading).unwrap());
        let mut total = 0.0;
        loop {
            let out = learner.step(&action, &mut obs).unwrap();
            total += f64::from(out.reward);
            if out.terminated || out.truncated {
                return total;
            }
        }
    };
    let (mut every_step, mut every_third) = (0.0, 0.0);
    for seed in 0..20 {
        let (a, b) = (episode(RESIDUAL, seed), episode(every3, seed));
        eprintln!("seed {seed}: every step {a:.2}, every third step {b:.2}");
        every_step += a;
        every_third += b;
    }
    eprintln!("in all: every step {every_step:.2}, every third step {every_third:.2}");
    assert!(
        every_third < every_step - 0.1 * every_step.abs(),
        "{every_third} against {every_step}"
    );
    assert!(episode(every3, 7) < episode(RESIDUAL, 7) - 100.0);
}
