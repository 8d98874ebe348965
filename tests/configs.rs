//! The training configs committed under `configs/` parse as `TrainConfig` and say what their
//! names say, so that RESULTS.md's commands keep working.

use lanechange::eval::train::TrainConfig;
use lanechange::traffic_sim::SafetyChecks;

fn load(name: &str) -> TrainConfig {
    let path = format!("{}/configs/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    toml::from_str(&text).unwrap()
}

#[test]
fn bootstrap_alpha_config_parses_and_differs_from_table_2_only_where_named() {
    let cfg = load("bootstrap-alpha0.005.toml");
    let table2 = TrainConfig::default();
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
fn no_safety_checks_config_differs_from_the_default_only_in_the_checks() {
    let cfg = load("no-safety-checks.toml");
    let default = TrainConfig::default();
    assert_eq!(default.env.safety, SafetyChecks::on());
    assert_eq!(cfg.env.safety, SafetyChecks::default());
    let mut back = cfg.clone();
    back.env.safety = default.env.safety;
    assert_eq!(back, default);
}
