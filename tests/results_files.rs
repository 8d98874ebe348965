//! The committed data behind RESULTS.md's figures and tables (`results/`) has the layout users
//! re-plot from and says what RESULTS.md says of it: read back, checked against the paper's
//! typical scenario and against each other.

use std::collections::BTreeMap;

use lanechange::eval::report::read_results_json;

fn path(p: &str) -> String {
    format!("{}/{p}", env!("CARGO_MANIFEST_DIR"))
}

/// One row of `results/typical_scenario.csv`.
#[derive(Debug, serde::Deserialize)]
struct TypicalRow {
    controller: String,
    time_s: f64,
    speed: f64,
    #[allow(dead_code)]
    accel: f64,
    #[allow(dead_code)]
    jerk: f64,
    gap_leader: f64,
    lateral: f64,
    lane: usize,
    lane_change: u8,
}

#[test]
fn typical_scenario_csv_shows_the_mpc_overtaking_at_d_safe() {
    let mut rdr = csv::Reader::from_path(path("results/typical_scenario.csv")).unwrap();
    let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header,
        [
            "controller",
            "time_s",
            "speed",
            "accel",
            "jerk",
            "gap_leader",
            "lateral",
            "lane",
            "lane_change"
        ]
    );
    let mut by: BTreeMap<String, Vec<TypicalRow>> = BTreeMap::new();
    for r in rdr.deserialize() {
        let r: TypicalRow = r.unwrap();
        by.entry(r.controller.clone()).or_default().push(r);
    }
    // The figures follow the tuned PASAC row when it is evaluated (its first seed).
    assert_eq!(by.keys().collect::<Vec<_>>(), ["MPC", "PASAC-tuned"]);
    for rows in by.values() {
        // One row per 0.1 s step from 0.1 s, and a lane change is a move of one lane width.
        for (i, r) in rows.iter().enumerate() {
            assert!((r.time_s - 0.1 * (i + 1) as f64).abs() < 1e-6, "{r:?}");
            assert!(
                (r.lateral - (1.6 + 3.2 * r.lane as f64)).abs() < 1e-9,
                "{r:?}"
            );
            if i > 0 {
                assert_eq!(r.lane_change == 1, r.lane != rows[i - 1].lane, "{r:?}");
            }
        }
    }
    // The MPC starts 30 m behind the 12.89 m/s leader (the first row is after one step at a
    // closing speed of 1 m/s), changes lanes once before the gap reaches d_safe (and not above
    // the 26.62 m derived in crates/eval/tests/typical_scenario.rs), then holds the limit.
    let mpc = &by["MPC"];
    assert!((mpc[0].gap_leader - 29.9).abs() < 0.05, "{:?}", mpc[0]);
    let changes: Vec<usize> = (0..mpc.len())
        .filter(|&i| mpc[i].lane_change == 1)
        .collect();
    assert_eq!(changes.len(), 1);
    let before = mpc[changes[0] - 1].gap_leader;
    assert!(
        (25.0..=26.62).contains(&before),
        "changed with {before} m to go"
    );
    assert!(mpc[changes[0]..].iter().all(|r| r.speed >= 13.5));
}

#[test]
fn training_curves_csv_holds_every_episode_of_the_tuned_rows_five_runs() {
    let mut rdr = csv::Reader::from_path(path("results/training_curves.csv")).unwrap();
    let mut last: BTreeMap<String, (u64, u64)> = BTreeMap::new();
    for r in rdr.records() {
        let r = r.unwrap();
        let (run, step, episode) = (
            r[0].to_string(),
            r[1].parse::<u64>().unwrap(),
            r[2].parse::<u64>().unwrap(),
        );
        let prev = last.insert(run, (step, episode)).unwrap_or((0, 0));
        assert!(step > prev.0 && episode == prev.1 + 1);
    }
    assert_eq!(
        last.keys().collect::<Vec<_>>(),
        ["seed2501", "seed2502", "seed2503", "seed2504", "seed2505"]
    );
    // Each run's log ends with its last finished episode, within one episode of 100,000
    // decisions (configs/tuned-round25.toml; an episode is about 230 decisions).
    for &(step, _) in last.values() {
        assert!(step <= 100_000 && step > 99_000, "{step}");
    }
}

#[test]
fn results_json_episodes_carry_the_behaviour_fields_and_their_checkpoint() {
    let r = read_results_json(std::path::Path::new(&path("results/results.json"))).unwrap();
    let env = r.settings.env.expect("the run's EnvConfig is recorded");
    assert_eq!(env, lanechange::eval::env::EnvConfig::default());
    for e in &r.episodes {
        assert!(e.jerk_rms.is_finite() && e.jerk_rms >= 0.0);
        assert!(e.cap_interventions <= e.steps);
        if e.lane_changes < 2 {
            assert_eq!(e.min_lane_change_interval_s, None);
        } else {
            assert!(e.min_lane_change_interval_s.unwrap() > 0.0);
        }
        let pasac = e.controller.kind() == lanechange::eval::ControllerKind::Pasac;
        let terms = e
            .reward_terms
            .expect("every episode carries its reward by term");
        assert!((terms.total() - e.total_reward).abs() < 1e-9, "{e:?}");
        assert_eq!(pasac, e.checkpoint.is_some(), "{e:?}");
        assert_eq!(pasac, e.checkpoint_sha256.is_some(), "{e:?}");
    }
}
