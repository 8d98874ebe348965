//! What only the learner sees travels with its checkpoint: the observation reading and the action
//! reading of `train_config.json` feed a loaded policy as it was trained, so two rows trained
//! under different readings are both fed correctly in one comparison.

use lanechange_eval::controllers::{Controller, PasacController};
use lanechange_eval::env::{EnvConfig, OBS_DIM, ObsReading, ObsScale, Observation};
use lanechange_eval::train::{ActionReading, TrainConfig, learner_action_space};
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
