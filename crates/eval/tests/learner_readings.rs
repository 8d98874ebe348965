//! What only the learner sees travels with its checkpoint: the observation reading and the action
//! reading of `train_config.json` feed a loaded policy as it was trained, so two rows trained
//! under different readings are both fed correctly in one comparison.

use lanechange_eval::controllers::{Controller, PasacController};
use lanechange_eval::env::{EnvConfig, OBS_DIM, ObsReading, ObsScale, Observation};
use lanechange_eval::train::{ActionReading, Potential, TrainConfig, learner_action_space};
use pasac::{Agent, Device, PasacConfig};

fn observation() -> Observation {
    Observation {
        d_p: 30.0,
        d_f: 150.0,
        d_tp: 200.0,
        d_tf: 12.0,
        v_tp: 15.0,
        v_tf: 13.0,
        v_ego: 14.39,
        a_ego: -0.75,
        v_p: 12.89,
        v_f: 14.39,
        ..Observation::default()
    }
}

#[test]
fn the_centred_reading_is_the_deviation_from_the_set_point_by_hand() {
    let x = observation().normalized(&ObsScale::centred());
    // Gaps (min(d, 100) - 25) / 25, relative speeds / 2, speed error / 1, accel / 1.5.
    let by_hand = [0.2, 3.0, 3.0, -0.52, 0.305, -0.695, 0.5, -0.5, -0.75, 0.0];
    for (i, (&a, b)) in x.iter().zip(by_hand).enumerate() {
        assert!((f64::from(a) - b).abs() < 1e-6, "input {i}: {a} vs {b}");
    }
    // The default reading is unchanged: everything divided by its scale.
    let d = observation().normalized(&ObsScale::default());
    assert!((f64::from(d[0]) - 0.3).abs() < 1e-6 && (f64::from(d[6]) - 14.39 / 15.0).abs() < 1e-6);
}

/// The speed loop of the round-5 and round-6 configs (critically damped at 1 rad/s) with
/// `gap_gain`.
fn speed_loop(gap_gain: f64) -> ActionReading {
    loop_with(gap_gain, 0.0, 0.0)
}

/// The same loop, stiffer near the set point: `near_gain` inside `+-near_band` m/s.
fn stiff_loop(near_gain: f64, near_band: f64) -> ActionReading {
    loop_with(0.0, near_gain, near_band)
}

fn loop_with(gap_gain: f64, near_gain: f64, near_band: f64) -> ActionReading {
    ActionReading::SpeedLoop {
        max_change: 0.5,
        gain: 0.5,
        lag_s: 0.5,
        gap_gain,
        near_gain,
        near_band,
    }
}

/// Each `action = ...` TOML value fails validation with an error naming its field.
fn assert_refused_by_name(cases: &[(&str, &str)]) {
    for (action, field) in cases {
        let cfg: TrainConfig = toml::from_str(&format!("action = {action}")).unwrap();
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
}

/// The ego's speed after each of `steps` steps on the empty road from `from` m/s, commanded by
/// `reading` under the constant learner output `u`.
fn speeds_under_the_loop(reading: ActionReading, u: f64, from: f64, steps: usize) -> Vec<f64> {
    use lanechange_eval::env::{Action, LaneChangeEnv};
    use lanechange_eval::probe::empty_road;
    let cfg = empty_road(&EnvConfig::default(), from);
    let mut env = LaneChangeEnv::new(cfg, 1).unwrap();
    env.reset(1).unwrap();
    (0..steps)
        .map(|_| {
            let accel = reading.accel(u, &env.observation(), &cfg).unwrap();
            let s = env
                .step(Action {
                    accel,
                    change_lane: false,
                })
                .unwrap();
            s.obs.v_ego
        })
        .collect()
}

fn save(dir: &std::path::Path, cfg: Option<&TrainConfig>) -> std::path::PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let env = EnvConfig::default();
    let reading = cfg.map_or(ActionReading::Accel, |c| c.action);
    #[allow(deprecated)]
    let agent = Agent::new(
        PasacConfig {
            hidden: vec![8],
            ..Default::default()
        },
        OBS_DIM,
        learner_action_space(&env, &reading).unwrap(),
        Device::ndarray(),
        7,
    )
    .unwrap();
    let path = dir.join("final.pasac");
    agent.save(&path).unwrap();
    if let Some(c) = cfg {
        std::fs::write(
            dir.join("train_config.json"),
            serde_json::to_string_pretty(c).unwrap(),
        )
        .unwrap();
    }
    path
}

#[test]
fn two_rows_with_different_readings_are_each_fed_as_trained() {
    let root = std::env::temp_dir().join(format!("lanechange-readings-{}", std::process::id()));
    let env = EnvConfig::default();
    let mut centred = TrainConfig {
        action: ActionReading::AccelChange { max_change: 0.5 },
        ..TrainConfig::default()
    };
    centred.env.obs = ObsScale::centred();
    let a = save(&root.join("a"), Some(&centred));
    let b = save(&root.join("b"), None);
    let mut pa = PasacController::load(&a, &env).unwrap();
    let mut pb = PasacController::load(&b, &env).unwrap();
    assert_eq!(pa.obs_scale().reading, ObsReading::Centred);
    assert_eq!(pa.action_reading(), centred.action);
    assert_eq!(pb.obs_scale().reading, ObsReading::Scaled);
    assert_eq!(pb.action_reading(), ActionReading::Accel);
    // Each acts as its agent does on its own reading of the observation.
    let o = observation();
    for (ctrl, scale, change) in [
        (&mut pa, ObsScale::centred(), true),
        (&mut pb, ObsScale::default(), false),
    ] {
        let x = o.normalized(&scale);
        let u = f64::from(ctrl.agent_mut().act_deterministic(&x).unwrap().continuous[0]);
        let expected = if change {
            (o.a_ego + u).clamp(env.sim.ego.a_min, env.sim.ego.a_max)
        } else {
            u
        };
        assert_eq!(ctrl.act(&o).unwrap().accel, expected);
    }
    // A train_config.json that does not parse is an error naming it, not a silent default.
    std::fs::write(root.join("b").join("train_config.json"), "{ not json").unwrap();
    let e = PasacController::load(&b, &env).err().unwrap().to_string();
    assert!(e.contains("train_config.json"), "{e}");
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn decision_steps_sum_k_environment_steps_into_one_transition() {
    use lanechange_eval::env::{Action, LaneChangeEnv};
    use lanechange_eval::train::PasacEnv;
    use pasac::{Environment, HybridAction};
    let env = EnvConfig::default();
    let reading = ActionReading::AccelChange { max_change: 0.5 };
    let (k, seed, u) = (4, 31, 0.3_f64);
    let mut learner = PasacEnv::new(LaneChangeEnv::new(env, seed).unwrap(), true)
        .with_action_reading(reading)
        .with_decision_steps(k);
    let mut by_hand = LaneChangeEnv::new(env, seed).unwrap();
    let mut obs = vec![0.0; OBS_DIM];
    learner.reset(Some(seed), &mut obs).unwrap();
    let start = by_hand.reset(seed).unwrap();
    let mut action = HybridAction::zeros(&learner_action_space(&env, &reading).unwrap());
    action.discrete = 1;
    action.continuous[0] = u as f32;
    let mut next = vec![0.0; OBS_DIM];
    let out = learner.step(&action, &mut next).unwrap();
    // By hand: the change requested at the first of the k steps only, the acceleration read
    // again from the ego's own at each, the k rewards summed.
    let mut reward = 0.0;
    let mut last = by_hand.observation();
    for i in 0..k {
        let s = by_hand
            .step(Action {
                accel: reading.accel(u, &by_hand.observation(), &env).unwrap(),
                change_lane: i == 0,
            })
            .unwrap();
        reward += s.reward;
        last = s.obs;
    }
    assert_eq!(out.reward, reward as f32);
    assert_eq!(next, last.normalized(&env.obs).to_vec());
    assert!(!out.terminated && !out.truncated);
    // The change happened, so a second request within the k steps would have shown.
    assert_ne!(last.target_lane, start.target_lane);
}

#[test]
fn a_policy_trained_with_decision_steps_decides_every_k_steps() {
    let root = std::env::temp_dir().join(format!("lanechange-decisions-{}", std::process::id()));
    let env = EnvConfig::default();
    let cfg = TrainConfig {
        action: ActionReading::AccelChange { max_change: 0.5 },
        decision_steps: 3,
        ..TrainConfig::default()
    };
    let path = save(&root, Some(&cfg));
    let mut ctrl = PasacController::load(&path, &env).unwrap();
    assert_eq!(ctrl.decision_steps(), 3);
    assert!(ctrl.is_stateful());
    let mut reference = PasacController::load(&path, &env).unwrap();
    for episode in 0..2 {
        ctrl.reset();
        let mut held = (0.0, 0);
        for t in 0..7 {
            let mut o = observation();
            o.a_ego = -0.75 + 0.2 * f64::from(t) + f64::from(episode);
            o.d_p = 30.0 - f64::from(t);
            let x = o.normalized(ctrl.obs_scale());
            if t % 3 == 0 {
                let a = reference.agent_mut().act_deterministic(&x).unwrap();
                held = (f64::from(a.continuous[0]), a.discrete);
            }
            let got = ctrl.act(&o).unwrap();
            assert_eq!(ctrl.decided(), t % 3 == 0, "step {t}");
            let expected = (o.a_ego + held.0).clamp(env.sim.ego.a_min, env.sim.ego.a_max);
            assert_eq!(got.accel, expected, "episode {episode}, step {t}");
            assert_eq!(got.change_lane, t % 3 == 0 && held.1 == 1, "step {t}");
        }
    }
    // Regression (session 21's note): an episode timed every call, held steps included, so
    // `results.json`'s `decisions` and the decision-time median mixed the two. Only the
    // decisions are timed now: steps 0, 3, 6, ... of the episode.
    let mut lane_env = lanechange_eval::env::LaneChangeEnv::new(env, 11).unwrap();
    let ep = lanechange_eval::runner::run_episode(&mut lane_env, &mut ctrl, 11, false).unwrap();
    assert!(ep.steps > 100, "{}", ep.steps);
    assert_eq!(ep.decision_ns.len(), ep.steps.div_ceil(3));
    // decision_steps 0 is refused by name.
    let bad = TrainConfig {
        decision_steps: 0,
        ..TrainConfig::default()
    };
    let e = bad.validate().unwrap_err().to_string();
    assert!(e.contains("decision_steps"), "{e}");
    let _ = std::fs::remove_dir_all(&root);
}

/// Two learner views of one episode on `env` from `seed`: the plain one and the one `shape`
/// makes of it, both reset.
fn twin_envs(
    env: EnvConfig,
    seed: u64,
    shape: impl FnOnce(lanechange_eval::train::PasacEnv) -> lanechange_eval::train::PasacEnv,
) -> (
    lanechange_eval::train::PasacEnv,
    lanechange_eval::train::PasacEnv,
) {
    use lanechange_eval::env::LaneChangeEnv;
    use lanechange_eval::train::PasacEnv;
    use pasac::Environment;
    let mut plain = PasacEnv::new(LaneChangeEnv::new(env, seed).unwrap(), true);
    let mut shaped = shape(PasacEnv::new(LaneChangeEnv::new(env, seed).unwrap(), true));
    let mut o = vec![0.0; OBS_DIM];
    plain.reset(Some(seed), &mut o).unwrap();
    shaped.reset(Some(seed), &mut o).unwrap();
    (plain, shaped)
}

/// The reward `shaped` stored exceeds `plain`'s by `by_hand`, within `tol`.
fn assert_reward_gap(
    shaped: &pasac::StepOutcome,
    plain: &pasac::StepOutcome,
    by_hand: f64,
    tol: f64,
) {
    let gap = f64::from(shaped.reward - plain.reward);
    assert!(
        (gap - by_hand).abs() < tol,
        "{} - {} vs {by_hand}",
        shaped.reward,
        plain.reward
    );
}

#[test]
fn the_leader_gap_potential_adds_gamma_phi_next_minus_phi_by_hand() {
    use pasac::{Environment, HybridAction};
    // The typical start with its slow leader 15 m ahead: inside d_safe = 25 m.
    let env: EnvConfig =
        toml::from_str("[scenario]\nstart = \"typical\"\n[scenario.leader]\ngap = 15.0\n").unwrap();
    let gap = Potential {
        leader_gap: 1.0,
        gamma: 0.95,
        ..Potential::default()
    };
    let (mut plain, mut shaped) = twin_envs(env, 5, |e| e.with_potential(gap));
    let mut next = vec![0.0; OBS_DIM];
    let action = HybridAction::zeros(&learner_action_space(&env, &ActionReading::Accel).unwrap());
    // phi(d) = -lambda * scale * w1 * max(0, d_safe - d) / (1 - gamma): scale 4.45 /s * 0.1 s,
    // w1 0.5, d_safe 25 (the defaults).
    let phi = |d: f64| -0.445 * 0.5 * (25.0 - d).max(0.0) / 0.05;
    for _ in 0..3 {
        let d0 = shaped.inner().observation().d_p;
        assert!(d0 < 25.0, "{d0}");
        let p = plain.step(&action, &mut next).unwrap();
        let s = shaped.step(&action, &mut next).unwrap();
        let d1 = shaped.inner().observation().d_p;
        let by_hand = 0.95 * phi(d1) - phi(d0);
        assert_reward_gap(&s, &p, by_hand, 1e-3);
    }
}

#[test]
fn the_speed_potential_adds_gamma_phi_next_minus_phi_by_hand() {
    use lanechange_eval::probe::empty_road;
    use pasac::{Environment, HybridAction};
    // An empty road from 12.89 m/s, the learner commanding +1 m/s² (the accel reading): the speed
    // error shrinks each step.
    let env = empty_road(&EnvConfig::default(), 12.89);
    let speed = Potential {
        speed: 2.0,
        gamma: 0.9,
        ..Potential::default()
    };
    let (mut plain, mut shaped) = twin_envs(env, 5, |e| e.with_potential(speed));
    let mut next = vec![0.0; OBS_DIM];
    let mut action =
        HybridAction::zeros(&learner_action_space(&env, &ActionReading::Accel).unwrap());
    action.continuous[0] = 1.0;
    // phi(v) = -lambda * scale * w3 * |v - v_safe| / (1 - gamma): scale 4.45 /s * 0.1 s, w3 0.72,
    // v_safe 13.89 (the defaults).
    let phi = |v: f64| -2.0 * 0.445 * 0.72 * (v - 13.89).abs() / 0.1;
    for _ in 0..3 {
        let v0 = shaped.inner().observation().v_ego;
        let p = plain.step(&action, &mut next).unwrap();
        let s = shaped.step(&action, &mut next).unwrap();
        let v1 = shaped.inner().observation().v_ego;
        assert!(v1 > v0 && v1 < 13.89, "{v0} -> {v1}");
        let by_hand = 0.9 * phi(v1) - phi(v0);
        // Closing 0.1 m/s of error pays 2 * 0.445 * 0.72 * 0.1 / 0.1 = 0.64 at once, plus
        // (1 - gamma) |phi(v1)| (about 0.58 at 0.9 m/s of error).
        assert!(by_hand > 0.5, "{by_hand}");
        assert_reward_gap(&s, &p, by_hand, 1e-3);
    }
}

#[test]
fn the_speed_loop_commands_a_ego_plus_u_plus_its_lag_toward_gain_times_the_error_by_hand() {
    use lanechange_eval::probe::free_road_observation;
    let env = EnvConfig::default();
    let reading = speed_loop(0.0);
    assert_eq!(reading.bound(&env), (-0.5, 0.5));
    // 1 m/s below v_safe, accelerating at 0.2: the loop adds 0.1 / 0.5 * (0.5 * 1.0 - 0.2) = 0.06.
    let obs = free_road_observation(&env, 12.89, 0.2).unwrap();
    let a = reading.accel(0.1, &obs, &env).unwrap();
    assert!((a - 0.36).abs() < 1e-9, "{a}");
    assert!((reading.action_for(0.36, &obs, &env).unwrap() - 0.1).abs() < 1e-9);
    // Clipped to the ego's limits like every reading.
    assert_eq!(reading.accel(10.0, &obs, &env).unwrap(), env.sim.ego.a_max);
    // Bad loops are refused by name.
    assert_refused_by_name(&[
        (
            "{ speed_loop = { max_change = 0.5, gain = 0.0, lag_s = 0.5 } }",
            "gain",
        ),
        (
            "{ speed_loop = { max_change = 0.5, gain = 0.5, lag_s = 0.05 } }",
            "lag_s",
        ),
        (
            "{ speed_loop = { max_change = -1.0, gain = 0.5, lag_s = 0.5 } }",
            "max_change",
        ),
        (
            "{ speed_loop = { max_change = 0.5, gain = 0.5, lag_s = 0.5, gap_gain = -0.1 } }",
            "gap_gain",
        ),
    ]);
}

#[test]
fn the_speed_loop_alone_settles_on_the_set_speed_from_either_side() {
    // gain 0.5 /s, lag 0.5 s: critically damped (4 * 0.5 * 0.5 = 1) at omega = 1 rad/s, so a 1
    // m/s error is (1 + t) e^-t of itself after t s: 0.017 m/s after 6 s, 5e-4 after 10 s.
    for from in [12.89, 14.89] {
        let speeds = speeds_under_the_loop(speed_loop(0.0), 0.0, from, 150);
        let worst_after_8s = speeds[80..]
            .iter()
            .map(|v| (v - 13.89).abs())
            .fold(0.0, f64::max);
        assert!(worst_after_8s < 0.1, "from {from}: {worst_after_8s}");
    }
}

#[test]
fn the_set_point_stiffness_adds_near_gain_times_the_clamped_error_by_hand() {
    use lanechange_eval::probe::free_road_observation;
    let env = EnvConfig::default();
    let reading = stiff_loop(2.0, 0.2);
    // 0.1 m/s below v_safe, inside the band, not accelerating: the target is 0.5 * 0.1 + 2 *
    // 0.1 = 0.25, the loop adds 0.1 / 0.5 * 0.25 = 0.05 (the plain loop 0.01).
    let near = free_road_observation(&env, 13.79, 0.0).unwrap();
    assert!((reading.accel(0.0, &near, &env).unwrap() - 0.05).abs() < 1e-9);
    assert!((speed_loop(0.0).accel(0.0, &near, &env).unwrap() - 0.01).abs() < 1e-9);
    // 1 m/s above, outside: 0.5 * -1 + 2 * -0.2 = -0.9, so -0.18 (the plain loop -0.1).
    let far = free_road_observation(&env, 14.89, 0.0).unwrap();
    assert!((reading.accel(0.0, &far, &env).unwrap() + 0.18).abs() < 1e-9);
    assert!((reading.action_for(-0.08, &far, &env).unwrap() - 0.1).abs() < 1e-9);
    // A bad band is refused by name, and the plain loop writes neither field.
    assert_refused_by_name(&[
        (
            "{ speed_loop = { max_change = 0.5, gain = 0.5, lag_s = 0.5, near_gain = -1.0, near_band = 0.2 } }",
            "near_gain",
        ),
        (
            "{ speed_loop = { max_change = 0.5, gain = 0.5, lag_s = 0.5, near_gain = 2.0 } }",
            "near_band",
        ),
        (
            "{ speed_loop = { max_change = 0.5, gain = 0.5, lag_s = 0.5, near_band = 0.2 } }",
            "near_band",
        ),
    ]);
    let json = serde_json::to_string(&speed_loop(0.0)).unwrap();
    assert!(!json.contains("near_"), "{json}");
}

#[test]
fn a_resting_output_holds_u_lag_over_dt_times_the_loops_gain_off_the_set_speed() {
    // The loop at rest under a constant u_b: a_ego + u_b + dt / lag (gain e - a_ego) = a_ego, so
    // e = -u_b lag / (dt gain): 0.01 * 0.5 / (0.1 * 0.5) = 0.1 m/s above v_safe with the plain
    // loop, 0.01 * 0.5 / (0.1 * 2.5) = 0.02 inside the band with near_gain 2.
    for (near_gain, near_band, offset) in [(0.0, 0.0, 0.1), (2.0, 0.2, 0.02)] {
        let speeds = speeds_under_the_loop(stiff_loop(near_gain, near_band), 0.01, 13.89, 400);
        let held = speeds[399] - 13.89;
        assert!(
            (held - offset).abs() < 2e-3,
            "near_gain {near_gain}: {held} m/s off"
        );
    }
}

#[test]
fn the_gap_law_caps_the_speed_loops_target_behind_a_sensed_leader_by_hand() {
    let env = EnvConfig::default();
    let reading = speed_loop(0.0625);
    // 20 m behind a leader at 11.3 m/s, at 12 m/s, not accelerating: the speed law wants
    // 0.5 * 1.89 = 0.945 m/s², the gap law 0.5 * (11.3 - 12) + 0.0625 * (20 - 25) = -0.6625, so
    // the loop adds 0.1 / 0.5 * -0.6625 = -0.1325 to the learner's u.
    let obs = Observation {
        d_p: 20.0,
        v_p: 11.3,
        v_ego: 12.0,
        a_ego: 0.0,
        ..Observation::default()
    };
    let a = reading.accel(0.1, &obs, &env).unwrap();
    assert!((a - (0.1 - 0.1325)).abs() < 1e-9, "{a}");
    assert!((reading.action_for(a, &obs, &env).unwrap() - 0.1).abs() < 1e-9);
    // No leader sensed (the gap at the sensing range): the speed law alone, 0.2 * 0.945.
    let free = Observation {
        d_p: env.sim.sensing_range,
        v_p: 12.0,
        ..obs
    };
    assert!((reading.accel(0.0, &free, &env).unwrap() - 0.189).abs() < 1e-9);
    // A far leader leaves the speed law in charge as well: 0.5 * 0 + 0.0625 * 75 > 0.945.
    let far = Observation { d_p: 100.0, ..free };
    assert!((reading.accel(0.0, &far, &env).unwrap() - 0.189).abs() < 1e-9);
    // gap_gain 0 is the speed loop as it was, and is not written into train_config.json.
    let plain = speed_loop(0.0);
    assert!((plain.accel(0.1, &obs, &env).unwrap() - (0.1 + 0.189)).abs() < 1e-9);
    let json = serde_json::to_string(&plain).unwrap();
    assert!(!json.contains("gap_gain"), "{json}");
}

#[test]
fn the_gap_law_alone_follows_a_slower_leader_at_d_safe() {
    use lanechange_eval::env::{Action, LaneChangeEnv};
    use traffic_sim::{LeaderDesiredSpeed, StartProtocol};
    // The typical start on an empty road: the ego at 13.89 m/s behind the placed leader, which
    // keeps its 12.89 m/s. At gap_gain = gain^2 / 4 the gap error is critically damped at 0.25
    // rad/s (the lag aside), so after 40 s it holds d_safe = 25 m.
    let mut cfg = EnvConfig::with_density(0.0);
    cfg.scenario.start = StartProtocol::Typical;
    cfg.scenario.leader.desired_speed = LeaderDesiredSpeed::Start;
    let reading = speed_loop(0.0625);
    let mut env = LaneChangeEnv::new(cfg, 3).unwrap();
    let (mut closest, mut late_errors) = (f64::INFINITY, Vec::new());
    for step in 0..600 {
        let obs = env.observation();
        closest = closest.min(obs.d_p);
        if step >= 400 {
            // The placed leader dawdles like all traffic (a few cm/s), so the last 20 s are
            // read against its own speed.
            late_errors.push(((obs.d_p - 25.0).abs(), (obs.v_ego - obs.v_p).abs()));
        }
        let accel = reading.accel(0.0, &obs, &cfg).unwrap();
        let s = env
            .step(Action {
                accel,
                change_lane: false,
            })
            .unwrap();
        assert!(!s.terminated, "the episode ended at {:?}", s.info.status);
    }
    let worst_gap = late_errors.iter().map(|e| e.0).fold(0.0, f64::max);
    let worst_speed = late_errors.iter().map(|e| e.1).fold(0.0, f64::max);
    assert!(worst_gap < 0.5, "gap {worst_gap} m off d_safe");
    assert!(
        worst_speed < 0.1,
        "speed {worst_speed} m/s off the leader's"
    );
    // It closes from the start's gap without undershooting d_safe by more than a metre.
    assert!(closest > 24.0, "closest {closest}");
}

#[test]
fn the_probe_reads_a_shaped_learners_critics_under_our_reward() {
    use lanechange_eval::probe::{free_road_observation, sweep};
    let root = std::env::temp_dir().join(format!("lanechange-shaped-{}", std::process::id()));
    let env = EnvConfig::default();
    let mut shaped = TrainConfig {
        speed_potential: 3.0,
        ..TrainConfig::default()
    };
    shaped.pasac.gamma = 0.97;
    let path = save(&root.join("shaped"), Some(&shaped));
    let mut plain = PasacController::load(&save(&root.join("plain"), None), &env).unwrap();
    let mut ctrl = PasacController::load(&path, &env).unwrap();
    assert_eq!(ctrl.potential(), shaped.potential());
    let (a, b) = (
        sweep(&mut ctrl, &env, &[12.89], &[0.0]).unwrap(),
        sweep(&mut plain, &env, &[12.89], &[0.0]).unwrap(),
    );
    // The same agent (seed 7) both times; the shaped one's value is its critics' plus phi, which
    // 1 m/s below the set speed is -3 * 0.445 * 0.72 * 1.0 / 0.03 = -32.04.
    let phi = -3.0 * 0.445 * 0.72 * (13.89 - 12.89) / 0.03;
    assert!(
        (f64::from(a[0].value - b[0].value) - phi).abs() < 1e-3,
        "{} vs {}",
        a[0].value,
        b[0].value
    );
    assert!((f64::from(a[0].q_keep[0] - b[0].q_keep[0]) - phi).abs() < 1e-3);
    let obs = free_road_observation(&env, 12.89, 0.0).unwrap();
    // gamma is an f32 (0.97 reads 0.9700000286), so phi agrees to about 1e-6 of itself.
    assert!((shaped.potential().phi(&obs, &env) - phi).abs() < 1e-4);
    assert!((ctrl.critic_offset(&obs) - phi).abs() < 1e-4);
    // Critics trained on rewards times 2 hold twice the potential's offset.
    shaped.reward_scale = 2.0;
    let scaled = PasacController::load(&save(&root.join("scaled"), Some(&shaped)), &env).unwrap();
    assert!((scaled.critic_offset(&obs) - 2.0 * phi).abs() < 1e-3);
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn the_critics_at_a_met_state_read_under_our_reward_at_the_greedy_and_the_hardest_braking_action() {
    use lanechange_eval::probe::critics_at;
    use pasac::HybridAction;
    let root = std::env::temp_dir().join(format!("lanechange-critics-at-{}", std::process::id()));
    let env = EnvConfig::default();
    let mut shaped = TrainConfig {
        speed_potential: 3.0,
        leader_gap_potential: 3.0,
        action: ActionReading::AccelChange { max_change: 0.5 },
        ..TrainConfig::default()
    };
    shaped.pasac.gamma = 0.97;
    let mut ctrl = PasacController::load(&save(&root.join("shaped"), Some(&shaped)), &env).unwrap();
    // Riding 13.8 m behind an 11.3 m/s leader at its speed (trace of episode ...240).
    let obs = Observation {
        d_p: 13.8,
        v_p: 11.3,
        v_ego: 11.3,
        ..observation()
    };
    let c = critics_at(&mut ctrl, &obs, &env).unwrap();
    // phi = -3 * 0.445 * (0.5 * 11.2 + 0.72 * 2.59) / 0.03 = -108.76 (gamma read as an f32).
    let phi = -3.0 * 0.445 * (0.5 * (25.0 - 13.8) + 0.72 * (13.89 - 11.3)) / 0.03;
    assert!(
        (ctrl.critic_offset(&obs) - phi).abs() < 1e-2,
        "{}",
        ctrl.critic_offset(&obs)
    );
    // The same numbers straight from the agent: V + phi, and min Q + phi at the greedy u, at
    // u = -0.5 (the bound's low end) and with the change requested.
    let x = obs.normalized(ctrl.obs_scale());
    let agent = ctrl.agent_mut();
    let value = agent.state_value(&x).unwrap();
    let greedy = agent.act_deterministic(&x).unwrap();
    let mut q = Vec::new();
    let mut min_q = |discrete: usize, u: f32| {
        let mut weights = vec![0.0; 2];
        weights[discrete] = 1.0;
        let a = HybridAction {
            discrete,
            weights,
            continuous: vec![u],
        };
        agent.q_values_into(&x, &a, &mut q).unwrap();
        q.iter().copied().fold(f32::INFINITY, f32::min)
    };
    let u = greedy.continuous[0];
    let phi = phi as f32;
    for (got, want) in [
        (c.value, value + phi),
        (c.q_keep, min_q(0, u) + phi),
        (c.q_keep_brake, min_q(0, -0.5) + phi),
        (c.q_change, min_q(1, u) + phi),
    ] {
        assert!((got - want).abs() < 1e-2, "{got} vs {want}");
    }
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn the_cap_excess_cost_charges_each_step_what_the_cap_cut_off() {
    use pasac::{Environment, HybridAction};
    // Full throttle 15 m behind the typical start's 12.89 m/s leader: the safe-speed cap binds
    // within a few steps.
    let env: EnvConfig =
        toml::from_str("[scenario]\nstart = \"typical\"\n[scenario.leader]\ngap = 15.0\n").unwrap();
    let (mut plain, mut charged) = twin_envs(env, 5, |e| e.with_cap_excess_cost(2.0));
    let mut next = vec![0.0; OBS_DIM];
    let mut action =
        HybridAction::zeros(&learner_action_space(&env, &ActionReading::Accel).unwrap());
    action.continuous[0] = 2.6;
    let mut charged_steps = 0;
    for _ in 0..30 {
        let obs = charged.inner().observation();
        // By hand: 2 * 0.445 per m/s² that the cap cuts off the +2.6 m/s² command in 0.1 s.
        let excess = obs
            .speed_cap
            .map_or(0.0, |cap| ((obs.v_ego + 0.26) - cap).max(0.0) / 0.1);
        let p = plain.step(&action, &mut next).unwrap();
        let c = charged.step(&action, &mut next).unwrap();
        let by_hand = -2.0 * 0.445 * excess;
        assert_reward_gap(&c, &p, by_hand, 1e-4);
        charged_steps += usize::from(excess > 0.0);
        if p.terminated || p.truncated {
            break;
        }
    }
    assert!(charged_steps > 0, "the cap never bound");
}

#[test]
fn the_potential_is_bootstrapped_through_a_time_limit() {
    use lanechange_eval::probe::empty_road;
    use pasac::{Environment, HybridAction};
    // 0.3 s of episode: the third step truncates, and the learner bootstraps through it, so the
    // shaping there is gamma phi(s') - phi(s), not -phi(s) as after a terminal step.
    let mut env = empty_road(&EnvConfig::default(), 12.89);
    env.scenario.time_limit = 0.3;
    let p = Potential {
        speed: 1.0,
        gamma: 0.9,
        ..Potential::default()
    };
    let (mut plain, mut shaped) = twin_envs(env, 5, |e| e.with_potential(p));
    let mut next = vec![0.0; OBS_DIM];
    let action = HybridAction::zeros(&learner_action_space(&env, &ActionReading::Accel).unwrap());
    let phi = |v: f64| -0.445 * 0.72 * (v - 13.89).abs() / 0.1;
    let mut truncated = false;
    for _ in 0..5 {
        let v0 = shaped.inner().observation().v_ego;
        let a = plain.step(&action, &mut next).unwrap();
        let b = shaped.step(&action, &mut next).unwrap();
        let v1 = shaped.inner().observation().v_ego;
        let by_hand = 0.9 * phi(v1) - phi(v0);
        assert_reward_gap(&b, &a, by_hand, 1e-3);
        if b.truncated {
            assert!(!b.terminated);
            truncated = true;
            break;
        }
    }
    assert!(truncated, "the time limit never truncated the episode");
}
