//! The training configs committed under `configs/` parse as `TrainConfig` and say what their
//! names say, so that RESULTS.md's commands keep working.

use lanechange::eval::train::TrainConfig;

#[test]
fn bootstrap_alpha_config_parses_and_differs_from_table_2_only_where_named() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/configs/bootstrap-alpha0.005.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let cfg: TrainConfig = toml::from_str(&text).unwrap();
    let table2 = TrainConfig::default();
    assert!(cfg.bootstrap_at_road_end && !table2.bootstrap_at_road_end);
    assert_eq!(cfg.pasac.alpha, 0.005);
    assert_eq!(table2.pasac.alpha, 0.05);
    let mut back = cfg.clone();
    back.bootstrap_at_road_end = false;
    back.pasac.alpha = 0.05;
    assert_eq!(back, table2);
}
