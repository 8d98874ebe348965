//! A policy ensemble acts on the median of its members' commands and the majority of their lane
//! decisions, each member fed as it was trained; it is read wherever a checkpoint is, and a run
//! with `members` > 1 trains one on a single stream of experience; one with `snapshots` > 1
//! lists its last checkpoints as one.

use std::path::{Path, PathBuf};

use lanechange_eval::ControllerKind;
use lanechange_eval::controllers::{self, Controller, PasacController};
use lanechange_eval::ensemble::{Combine, EnsembleController, EnsembleManifest};
use lanechange_eval::env::{EnvConfig, LaneChangeEnv, OBS_DIM, Observation};
use lanechange_eval::runner::run_episode;
use lanechange_eval::train::{
    ActionReading, StateOptions, StepControl, TrainConfig, learner_action_space, member_seed,
    train, train_until, train_with,
};
use pasac::{Agent, Device, PasacConfig};

/// A freshly initialised member (seed `seed`) saved under `dir`, with `cfg` beside it.
fn member(dir: &Path, seed: u64, cfg: Option<&TrainConfig>) -> PathBuf {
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
        seed,
    )
    .unwrap();
    let path = dir.join("final.pasac");
    agent.save(&path).unwrap();
    if let Some(c) = cfg {
        std::fs::write(
            dir.join("train_config.json"),
            serde_json::to_string(c).unwrap(),
        )
        .unwrap();
    }
    path
}

/// Observations spread over the gaps and speeds a policy meets.
fn observations() -> Vec<Observation> {
    let mut out = Vec::new();
    for i in 0..40 {
        let k = f64::from(i);
        out.push(Observation {
            d_p: 5.0 + 4.0 * k,
            d_f: 150.0 - 3.0 * k,
            d_tp: 10.0 + 7.0 * (k % 9.0),
            d_tf: 8.0 + 11.0 * (k % 5.0),
            v_tp: 10.0 + 0.2 * k,
            v_tf: 15.0 - 0.15 * k,
            v_ego: 9.0 + 0.25 * k,
            a_ego: -2.0 + 0.1 * k,
            v_p: 14.0 - 0.1 * k,
            v_f: 12.0 + 0.05 * k,
            ..Observation::default()
        });
    }
    out
}

#[test]
fn the_ensemble_commands_the_members_median_and_changes_lanes_on_their_majority() {
    let root = std::env::temp_dir().join(format!("lanechange-ensemble-t-{}", std::process::id()));
    let env = EnvConfig::default();
    let paths: Vec<PathBuf> = (0..3)
        .map(|k| member(&root.join(format!("m{k}")), 11 + k, None))
        .collect();
    let manifest = root.join("ensemble.toml");
    std::fs::write(
        &manifest,
        "members = [\"m0/final.pasac\", \"m1/final.pasac\", \"m2/final.pasac\"]\n",
    )
    .unwrap();
    let mut ensemble = EnsembleController::load(&manifest, &env).unwrap();
    assert_eq!(ensemble.len(), 3);
    let mut alone: Vec<PasacController> = paths
        .iter()
        .map(|p| PasacController::load(p, &env).unwrap())
        .collect();
    let (mut split_votes, mut spread) = (0, 0.0_f64);
    for obs in observations() {
        let got = ensemble.act(&obs).unwrap();
        let acts: Vec<_> = alone.iter_mut().map(|m| m.act(&obs).unwrap()).collect();
        let mut a: Vec<f64> = acts.iter().map(|x| x.accel).collect();
        a.sort_by(f64::total_cmp);
        assert_eq!(got.accel, a[1], "the middle of {a:?}");
        let votes = acts.iter().filter(|x| x.change_lane).count();
        assert_eq!(got.change_lane, votes >= 2, "{votes} of 3 asked to change");
        split_votes += usize::from(votes == 1 || votes == 2);
        spread = spread.max(a[2] - a[0]);
    }
    // The members disagree, so the test reads the combination and not one member.
    assert!(
        split_votes > 0 && spread > 0.1,
        "{split_votes} split votes, spread {spread}"
    );

    // The mean: the members' commands averaged.
    let members = paths
        .iter()
        .map(|p| PasacController::load(p, &env).unwrap())
        .collect();
    let mut mean = EnsembleController::new(members, Combine::Mean).unwrap();
    let obs = observations()[7];
    let expected: f64 = alone
        .iter_mut()
        .map(|m| m.act(&obs).unwrap().accel)
        .sum::<f64>()
        / 3.0;
    assert!((mean.act(&obs).unwrap().accel - expected).abs() < 1e-12);

    // A manifest is read wherever a checkpoint is, and drives a whole episode.
    let mut built = controllers::build(ControllerKind::Pasac, &env, Some(&manifest)).unwrap();
    let mut lane_env = LaneChangeEnv::new(env, 1).unwrap();
    let result = run_episode(&mut lane_env, built.as_mut(), 3, false).unwrap();
    assert!(result.steps > 0);
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn members_that_decide_on_different_steps_are_refused_by_name() {
    let root = std::env::temp_dir().join(format!("lanechange-ensemble-d-{}", std::process::id()));
    let env = EnvConfig::default();
    let every3 = TrainConfig {
        decision_steps: 3,
        ..TrainConfig::default()
    };
    let a = member(&root.join("a"), 1, Some(&every3));
    let b = member(&root.join("b"), 2, None);
    let members = vec![
        PasacController::load(&a, &env).unwrap(),
        PasacController::load(&b, &env).unwrap(),
    ];
    let err = EnsembleController::new(members, Combine::Median)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("ensemble members") && err.contains("member 1 decides every 1"),
        "{err}"
    );
    let err = EnsembleController::new(Vec::new(), Combine::Median)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("at least one member"), "{err}");
    // A manifest naming a missing member names the member's file.
    let manifest = root.join("ensemble.toml");
    std::fs::write(
        &manifest,
        "members = [\"a/final.pasac\", \"missing.pasac\"]\n",
    )
    .unwrap();
    let err = EnsembleController::load(&manifest, &env)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("missing.pasac"), "{err}");
    std::fs::remove_dir_all(&root).unwrap();
}

/// A run small enough for a test: one hidden layer of 8, updates from step 100, 10 s episodes.
fn tiny() -> TrainConfig {
    let mut cfg = TrainConfig::default();
    cfg.pasac.hidden = vec![8];
    cfg.pasac.batch_size = 16;
    cfg.pasac.learning_starts = 100;
    cfg.env.scenario.time_limit = 10.0;
    cfg
}

/// The policy at `path` (a checkpoint or a manifest) loads and drives an episode.
fn plays_an_episode(path: &Path) {
    let env = EnvConfig::default();
    let mut policy = controllers::load_pasac(path, &env).unwrap();
    let mut lane_env = LaneChangeEnv::new(env, 1).unwrap();
    assert!(
        run_episode(&mut lane_env, policy.as_mut(), 5, false)
            .unwrap()
            .steps
            > 0
    );
}

#[test]
fn an_ensemble_run_writes_its_members_and_a_manifest_that_loads() {
    let root = std::env::temp_dir().join(format!("lanechange-ensemble-r-{}", std::process::id()));
    let cfg = TrainConfig {
        steps: 300,
        seed: 3,
        checkpoint_every: 200,
        members: 2,
        ..tiny()
    };
    let out = root.join("run");
    let outcome = train(&cfg, &out, |_| {}, |_| {}).unwrap();
    assert_eq!(outcome.checkpoint, out.join("final.toml"));
    assert!(!out.join("final.pasac").exists());
    for k in 0..2 {
        let dir = out.join(format!("member{k}"));
        for file in ["final.pasac", "checkpoint_200.pasac", "train_config.json"] {
            assert!(dir.join(file).is_file(), "member{k}/{file}");
        }
        // Member k was seeded member_seed(3, k): the first with the run's own seed.
        #[allow(deprecated)]
        let agent = Agent::load(dir.join("final.pasac"), Device::ndarray()).unwrap();
        assert_eq!(agent.seed(), member_seed(3, k));
        assert_eq!(agent.env_steps(), 300);
    }
    assert_ne!(member_seed(3, 1), 3);
    let manifest = EnsembleManifest::read(&outcome.checkpoint).unwrap();
    assert_eq!(
        manifest.members,
        vec![
            out.join("member0/final.pasac"),
            out.join("member1/final.pasac")
        ]
    );
    assert_eq!(manifest.accel, Combine::Median);
    assert!(out.join("checkpoint_200.toml").is_file());
    plays_an_episode(&outcome.checkpoint);

    // Regression: a second run into the same folder left the first run's config beside its
    // members, so they loaded under readings they were not trained with.
    let again = TrainConfig {
        seed: 4,
        ..cfg.clone()
    };
    train(&again, &out, |_| {}, |_| {}).unwrap();
    let text = std::fs::read_to_string(out.join("member1/train_config.json")).unwrap();
    let beside: TrainConfig = serde_json::from_str(&text).unwrap();
    assert_eq!(beside, again);

    // Training states hold one learner: an ensemble run that asks for them is refused by name.
    let opts = StateOptions {
        every: Some(100),
        resume: false,
    };
    let err = train_with(
        &cfg,
        &root.join("states"),
        opts,
        |_| StepControl::Continue,
        |_| {},
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        err.contains("members") && err.contains("2 learners"),
        "{err}"
    );
    let zero = TrainConfig {
        members: 0,
        ..cfg.clone()
    };
    let err = zero.validate().unwrap_err().to_string();
    assert!(err.contains("members"), "{err}");
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_snapshot_run_lists_its_last_checkpoints_and_trains_as_one_learner() {
    let root = std::env::temp_dir().join(format!("lanechange-ensemble-s-{}", std::process::id()));
    let cfg = TrainConfig {
        steps: 400,
        seed: 5,
        checkpoint_every: 100,
        snapshots: 3,
        ensemble_accel: Combine::Mean,
        ..tiny()
    };
    let out = root.join("run");
    let outcome = train(&cfg, &out, |_| {}, |_| {}).unwrap();
    assert_eq!(outcome.checkpoint, out.join("final.toml"));
    let manifest = EnsembleManifest::read(&outcome.checkpoint).unwrap();
    let names = [
        "checkpoint_200.pasac",
        "checkpoint_300.pasac",
        "final.pasac",
    ];
    assert_eq!(
        manifest.members,
        names.iter().map(|n| out.join(n)).collect::<Vec<_>>()
    );
    assert_eq!(manifest.accel, Combine::Mean);
    plays_an_episode(&outcome.checkpoint);

    // The field changes what is written, not what is learned: one snapshot, the same bytes.
    let single = TrainConfig {
        snapshots: 1,
        ..cfg.clone()
    };
    let alone = train(&single, &root.join("alone"), |_| {}, |_| {}).unwrap();
    assert_eq!(alone.checkpoint, root.join("alone/final.pasac"));
    assert!(!root.join("alone/final.toml").exists());
    for name in names {
        assert_eq!(
            std::fs::read(out.join(name)).unwrap(),
            std::fs::read(root.join("alone").join(name)).unwrap(),
            "{name}"
        );
    }

    // Regression: a one-snapshot run into the snapshot run's folder left its `final.toml`, which
    // `scripts/tuning-trial.sh` and `revalidate.py` read first, so the old ensemble stood in for
    // the new run.
    train(&single, &out, |_| {}, |_| {}).unwrap();
    assert!(!out.join("final.toml").exists());

    // A run stopped at step 250 wrote the checkpoints at 100 and 200: the manifest lists those.
    let stopped = train_until(
        &cfg,
        &root.join("stopped"),
        |step| {
            if step == 250 {
                std::ops::ControlFlow::Break(())
            } else {
                std::ops::ControlFlow::Continue(())
            }
        },
        |_| {},
    )
    .unwrap();
    assert_eq!(stopped.stopped_at, Some(250));
    let manifest = EnsembleManifest::read(&stopped.checkpoint).unwrap();
    let stop = root.join("stopped");
    assert_eq!(
        manifest.members,
        vec![
            stop.join("checkpoint_100.pasac"),
            stop.join("checkpoint_200.pasac"),
            stop.join("final.pasac")
        ]
    );

    // Refused by name: no snapshots, no checkpoints to list, too few steps for them, and a
    // snapshot ensemble of several learners.
    for (bad, words) in [
        (
            TrainConfig {
                snapshots: 0,
                ..cfg.clone()
            },
            "must be >= 1",
        ),
        (
            TrainConfig {
                checkpoint_every: 0,
                ..cfg.clone()
            },
            "checkpoint_every must be > 0",
        ),
        (
            TrainConfig {
                checkpoint_every: 200,
                ..cfg.clone()
            },
            "got checkpoint_every 200 and steps 400",
        ),
        (
            TrainConfig {
                members: 2,
                ..cfg.clone()
            },
            "needs members = 1",
        ),
    ] {
        let err = bad.validate().unwrap_err().to_string();
        assert!(err.contains("snapshots") && err.contains(words), "{err}");
    }
    std::fs::remove_dir_all(&root).unwrap();
}
