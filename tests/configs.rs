//! The configs committed under `configs/` parse (training configs as `TrainConfig`, `configs/eval/`
//! as `EnvConfig`) and say what their names say, so that RESULTS.md's commands keep working.

use lanechange::eval::env::{EnvConfig, FirstInputBound};
use lanechange::eval::reward::GapCost;
use lanechange::eval::train::TrainConfig;
use lanechange::traffic_sim::{LeaderDesiredSpeed, SafetyChecks, StartProtocol};

fn text(name: &str) -> String {
    let path = format!("{}/configs/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap()
}

fn load(name: &str) -> TrainConfig {
    toml::from_str(&text(name)).unwrap()
}

fn load_env(name: &str) -> EnvConfig {
    toml::from_str(&text(name)).unwrap()
}

/// The readings of sessions 1-3, written out field by field from RESULTS.md's description.
fn capped_gaps_env() -> EnvConfig {
    let mut env = EnvConfig::default();
    env.reward.gap_cost = GapCost::Capped;
    env.reward.gap_cap = 25.0;
    env.reward.scale_per_s = 0.04;
    env.reward.skip_change_penalty_at_acc_spacing = true;
    env.scenario.start = StartProtocol::Typical;
    env.scenario.leader.gap = 30.0;
    env.scenario.leader.speed = 12.89;
    env.scenario.leader.desired_speed = LeaderDesiredSpeed::Start;
    env.mpc.first_input = FirstInputBound::Free;
    env.mpc.min_change_interval_s = 0.0;
    without_smoothing(env)
}

/// The MPC readings added after the first calibration, switched off: the leader's measured
/// speed, no terminal cost, no jerk bound (sessions 1-6).
fn without_smoothing(mut env: EnvConfig) -> EnvConfig {
    env.mpc.leader_speed_filter_s = 0.0;
    env.mpc.tlacc.mpc.terminal_lookahead_s = 0.0;
    env.mpc.tlacc.mpc.max_jerk = 0.0;
    env
}

/// The first calibrated default (sessions 4-6), under which checkpoints/first-calibration/ were
/// trained.
fn first_calibration_env() -> EnvConfig {
    let mut env = without_smoothing(EnvConfig::default());
    env.reward.scale_per_s = 3.38;
    env
}

#[test]
fn first_calibration_config_is_the_sessions_4_to_6_default() {
    assert_eq!(
        load_env("eval/first-calibration.toml"),
        first_calibration_env()
    );
    assert_ne!(first_calibration_env(), EnvConfig::default());
}

#[test]
fn bad_mpc_reading_values_are_errors_naming_the_field() {
    for (text, field) in [
        (
            "[mpc]\nleader_speed_filter_s = -1.0\n",
            "mpc.leader_speed_filter_s",
        ),
        ("[mpc.tlacc.mpc]\nmax_jerk = -2.5\n", "max_jerk"),
    ] {
        let env: EnvConfig = toml::from_str(text).unwrap();
        let err = env.validate().unwrap_err().to_string();
        assert!(err.contains(field), "{text}: {err}");
    }
}

fn capped_gaps_training() -> TrainConfig {
    TrainConfig {
        env: capped_gaps_env(),
        bootstrap_at_road_end: false,
        ..TrainConfig::default()
    }
}

#[test]
fn capped_gaps_configs_are_the_previous_reading() {
    assert_eq!(load_env("eval/capped-gaps.toml"), capped_gaps_env());
    assert_eq!(load("capped-gaps.toml"), capped_gaps_training());
    // And they differ from today's default, which the checkpoints in checkpoints/seed* use.
    assert_ne!(capped_gaps_env(), EnvConfig::default());
}

#[test]
fn typical_start_config_selects_the_slow_leader_and_nothing_else() {
    let env = load_env("eval/typical-start.toml");
    let mut expected = EnvConfig::default();
    expected.scenario.start = StartProtocol::Typical;
    expected.scenario.leader.desired_speed = LeaderDesiredSpeed::Start;
    expected.scenario.leader.speed = 12.89;
    expected.scenario.leader.gap = 30.0;
    assert_eq!(env, expected);
    assert_eq!(EnvConfig::default().scenario.start, StartProtocol::Traffic);
}

#[test]
fn bootstrap_alpha_config_differs_from_the_previous_table_2_only_where_named() {
    let cfg = load("bootstrap-alpha0.005.toml");
    let table2 = capped_gaps_training();
    assert!(cfg.bootstrap_at_road_end && !table2.bootstrap_at_road_end);
    assert_eq!(cfg.pasac.alpha, 0.005);
    assert_eq!(table2.pasac.alpha, 0.05);
    // It was trained without the safety checks.
    assert_eq!(cfg.env.safety, SafetyChecks::default());
    let mut back = cfg.clone();
    back.bootstrap_at_road_end = false;
    back.pasac.alpha = 0.05;
    back.env.safety = table2.env.safety;
    assert_eq!(back, table2);
}

#[test]
fn no_safety_checks_config_differs_from_the_previous_reading_only_in_the_checks() {
    let cfg = load("no-safety-checks.toml");
    let previous = capped_gaps_training();
    assert_eq!(previous.env.safety, SafetyChecks::on());
    assert_eq!(cfg.env.safety, SafetyChecks::default());
    let mut back = cfg.clone();
    back.env.safety = previous.env.safety;
    assert_eq!(back, previous);
}

#[test]
fn a_typo_at_any_level_is_an_error() {
    for bad in [
        "[reward]\nw_0 = 5",
        "[reward.weights]\nw9 = 1",
        "[obs]\ngapp = 1",
        "[scenario]\nstrat = \"typical\"",
        "[scenario.leader]\nspeeed = 1",
        "[sim.road]\nlenght = 5",
        "[mpc]\nfirst = \"free\"",
        "[mpc.tlacc.mpc]\nhorizn = 5",
    ] {
        let err = toml::from_str::<EnvConfig>(bad).unwrap_err().to_string();
        assert!(err.contains("unknown field"), "{bad}: {err}");
    }
}

fn recorded(dir: &str) -> TrainConfig {
    let path = format!(
        "{}/checkpoints/{dir}/train_config.json",
        env!("CARGO_MANIFEST_DIR")
    );
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

#[test]
fn committed_checkpoints_record_the_reading_they_were_trained_under() {
    for s in 1..=3 {
        let cfg = recorded(&format!("seed{s}"));
        assert_eq!(cfg.env, EnvConfig::default(), "seed{s}");
        assert_eq!(cfg.seed, s);
        assert!(cfg.bootstrap_at_road_end);
        assert_eq!(
            recorded(&format!("first-calibration/seed{s}")).env,
            first_calibration_env()
        );
        assert_eq!(
            recorded(&format!("capped-gaps/seed{s}")).env,
            capped_gaps_env()
        );
        let mut unchecked = capped_gaps_env();
        unchecked.safety = SafetyChecks::default();
        assert_eq!(
            recorded(&format!("no-safety-checks/seed{s}")).env,
            unchecked
        );
    }
    for s in 4..=6 {
        let cfg = recorded(&format!("replication/seed{s}"));
        assert_eq!((cfg.env, cfg.seed), (capped_gaps_env(), s));
    }
}

#[test]
fn regression_a_partial_scenario_table_keeps_the_environments_start() {
    // `ScenarioConfig::default()` is the typical start; the environment's default starts in
    // traffic. A table that changes another field must not switch the protocol silently.
    let env: EnvConfig = toml::from_str("[scenario]\nclearance = 20.0").unwrap();
    assert_eq!(env.scenario.start, StartProtocol::Traffic);
    assert_eq!(env.scenario.clearance, 20.0);
    let env: EnvConfig = toml::from_str("[scenario.leader]\ngap = 40.0").unwrap();
    assert_eq!(env.scenario.start, StartProtocol::Traffic);
    assert_eq!(env.scenario.leader.gap, 40.0);
    assert_eq!(env.scenario.leader.speed, 12.89);
    let train: TrainConfig = toml::from_str("[env.scenario]\ntime_limit = 60.0").unwrap();
    assert_eq!(train.env.scenario.start, StartProtocol::Traffic);
    // Unknown fields are still refused inside the table.
    assert!(toml::from_str::<EnvConfig>("[scenario]\nstrat = 1").is_err());
}

#[test]
fn learner_fields_config_lists_every_learner_field_at_its_default() {
    let cfg = load("learner-fields.toml");
    assert_eq!(cfg, TrainConfig::default());
    let text = text("learner-fields.toml");
    for field in [
        "reward_scale",
        "action",
        "change_hold_s",
        "change_margin",
        "decision_steps",
        "leader_gap_potential",
        "speed_potential",
        "speed_potential_width",
        "follower_gap_potential",
        "cap_excess_cost",
        "speed_loop",
        "alpha_discrete",
        "target_entropy_discrete",
        "n_step",
        "reading",
    ] {
        assert!(
            text.contains(field),
            "{field} is not in configs/learner-fields.toml"
        );
    }
}

#[test]
fn tuning_configs_parse_validate_and_the_tuned_ones_are_their_trials() {
    let dir = format!("{}/configs/tuning", env!("CARGO_MANIFEST_DIR"));
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let cfg: TrainConfig = toml::from_str(&std::fs::read_to_string(&path).unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        cfg.validate().unwrap();
        // Each trial says why in its header.
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("# Tuning t"), "{}", path.display());
        n += 1;
    }
    // Round 1's t01-t12, round 2's t13-t24, round 3's t25-t33 and round 4's t34 on.
    assert_eq!(n, 101);
    // Each tuned config is its trial at its steps (round 3's within Table 2's 300,000
    // environment steps); only the checkpoint interval may differ.
    for (tuned, trial, steps) in [
        ("tuned.toml", "tuning/t16-t11-warm-discrete.toml", 150_000),
        (
            "tuned-round3.toml",
            "tuning/t27-t26-gamma0.97.toml",
            100_000,
        ),
        ("tuned-round1.toml", "tuning/t11-t10-hold3.toml", 150_000),
        (
            "ensemble-members.toml",
            "tuning/t68-t51-actor-average.toml",
            100_000,
        ),
        (
            "tuned-round25.toml",
            "tuning/t95-t94-dead-zone.toml",
            100_000,
        ),
    ] {
        let (tuned, trial) = (load(tuned), load(trial));
        assert_eq!(tuned.steps, steps);
        assert!(tuned.steps * u64::from(tuned.decision_steps) <= 300_000);
        assert_eq!(
            TrainConfig {
                steps: trial.steps,
                checkpoint_every: trial.checkpoint_every,
                ..tuned
            },
            trial
        );
    }
}
