//! Tables 3-4 as aligned text, CSV and JSON, beside the paper's numbers.
//!
//! * [`render_table3`], [`render_table4`]: the paper's layouts (Table 4 grouped by density),
//!   columns controller, collision %, average speed ± 95% CI, lane changes (total over the
//!   episodes), reward ± 95% CI and reward difference % against the MPC baseline, each of our
//!   rows followed by the paper's row for the same controller and density ([`PAPER_TABLE3`],
//!   [`PAPER_TABLE4`]).
//! * [`render_seed_table`]: a controller across training seeds ([`SeedAggregate`]).
//! * [`render_compute_table`]: per-decision compute time ([`ComputeRow`]).
//! * [`write_table3_csv`], [`write_table4_csv`] (columns: [`TableRow`]) and
//!   [`write_results_json`] (schema: [`ResultsFile`]).

use std::borrow::Cow;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::metrics::{
    DecisionTimeStats, SeedAggregate, Summary, find_summary, reward_difference_pct, summarize,
    wilson_interval,
};
use crate::record::EpisodeResult;

/// Why a report could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// Creating, writing or reading a file failed.
    #[error("cannot access {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Writing a CSV file failed.
    #[error("cannot write CSV {}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: ::csv::Error,
    },
    /// Writing or parsing a JSON file failed.
    #[error("JSON error in {}: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: serde_json::Error,
    },
}

/// The training density, that of the paper's Table 3, veh/s.
pub const TABLE3_DENSITY: f64 = 0.11;
/// The generalisation densities of the paper's Table 4, veh/s.
pub const TABLE4_DENSITIES: [f64; 2] = [0.05, 0.20];
/// Controller name of the MPC baseline the reward difference is measured against.
pub const MPC_CONTROLLER: &str = "tlacc";
/// Version of the [`ResultsFile`] layout (bumped on incompatible changes).
pub const RESULTS_SCHEMA_VERSION: u32 = 2;

mod csv;
mod json;
mod paper;
mod rows;
mod text;

pub use csv::*;
pub use json::*;
pub use paper::*;
pub use rows::*;
pub use text::*;

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(
        controller: &str,
        density: f64,
        seed: u64,
        reward: f64,
        speed: f64,
        lc: usize,
        collided: bool,
    ) -> EpisodeResult {
        EpisodeResult {
            controller: controller.to_string(),
            density,
            seed,
            steps: 700,
            total_reward: reward,
            avg_speed: speed,
            lane_changes: lc,
            collided,
            truncated: false,
            passed_leader: None,
            jerk_rms: 0.0,
            cap_interventions: 0,
            min_lane_change_interval_s: None,
            checkpoint: None,
            decision_ns: vec![1_000 * (seed + 1), 2_000],
            trace: Some(vec![]),
        }
    }

    #[test]
    fn collision_rows_pool_and_bound_by_hand() {
        let mut eps: Vec<EpisodeResult> = (0..500)
            .map(|i| ep("pasac", 0.2, i, -50.0, 13.0, 0, i < 3))
            .collect();
        eps.extend((0..500).map(|i| ep("tlacc", 0.2, i, -50.0, 13.0, 0, false)));
        let rows = collision_rows(&eps);
        assert_eq!(rows.len(), 2);
        assert_eq!((rows[0].episodes, rows[0].collisions), (500, 3));
        assert!((rows[0].rate_pct - 0.6).abs() < 1e-12);
        // 0 of n: the Wilson upper end is z^2 / (n + z^2) = 3.8415 / 503.8415 = 0.7624%.
        assert_eq!(rows[1].collisions, 0);
        assert!(
            (rows[1].ci_high_pct - 0.7624).abs() < 1e-3,
            "{}",
            rows[1].ci_high_pct
        );
        assert!(render_collision_table(&rows).contains("500"));
    }

    /// PASAC rewards -20/-30 (mean -25), MPC -30/-50 (mean -40) at 0.11; PASAC and MPC at 0.2;
    /// ACC only at 0.05.
    fn results() -> Vec<EpisodeResult> {
        vec![
            ep("tlacc", 0.11, 0, -30.0, 13.9, 1, false),
            ep("pasac", 0.11, 0, -20.0, 14.3, 2, false),
            ep("tlacc", 0.11, 1, -50.0, 14.1, 0, false),
            ep("pasac", 0.11, 1, -30.0, 14.5, 1, true),
            ep("pasac", 0.2, 0, -30.0, 14.0, 3, false),
            ep("tlacc", 0.2, 0, -40.0, 13.9, 2, false),
            ep("acc", 0.05, 0, -45.0, 13.0, 0, false),
        ]
    }

    /// A fresh directory for one test (removed by the test when it passes).
    fn tmp_dir(test: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "lanechange-eval-report-{}-{test}",
            std::process::id()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn paper_constants() {
        let p = paper_row("pasac", 0.11).unwrap();
        assert_eq!(
            (
                p.table,
                p.avg_speed,
                p.lane_changes,
                p.reward,
                p.reward_diff_pct
            ),
            (3, 14.34, 34, -27.73, 27.90)
        );
        let m = paper_row("tlacc", 0.11).unwrap();
        assert_eq!((m.avg_speed, m.lane_changes, m.reward), (13.95, 25, -38.46));
        assert_eq!(paper_row("pasac", 0.05).unwrap().reward, -25.74);
        assert_eq!(paper_row("tlacc", 0.05).unwrap().reward, -36.66);
        let p = paper_row("pasac", 0.2).unwrap();
        assert_eq!(
            (p.table, p.collision_pct, p.avg_speed, p.lane_changes),
            (4, 0.2, 14.25, 46)
        );
        assert_eq!(paper_row("tlacc", 0.20).unwrap().lane_changes, 33);
        assert!(paper_row("acc", 0.11).is_none());
        assert!(paper_row("pasac", 0.3).is_none());
        // The paper's difference column agrees with its own means to 0.01 (see metrics).
        for pair in PAPER_TABLE3.chunks(2).chain(PAPER_TABLE4.chunks(2)) {
            let d = reward_difference_pct(pair[0].reward, pair[1].reward);
            assert!((d - pair[0].reward_diff_pct).abs() < 0.01, "{d}");
        }
    }

    #[test]
    fn rows_order_baseline_and_paper() {
        let s = summarize(&results());
        let rows = table_rows(&s, &[0.11], &TableOptions::default());
        let keys: Vec<(&str, RowSource)> = rows
            .iter()
            .map(|r| (r.controller.as_str(), r.source))
            .collect();
        assert_eq!(
            keys,
            [
                ("pasac", RowSource::Ours),
                ("pasac", RowSource::Paper),
                ("tlacc", RowSource::Ours),
                ("tlacc", RowSource::Paper)
            ]
        );
        // PASAC -25 vs MPC -40: (-25 + 40) / 40 = 37.5%.
        assert_eq!(rows[0].reward, -25.0);
        assert!((rows[0].reward_diff_pct.unwrap() - 37.5).abs() < 1e-12);
        assert_eq!(rows[2].reward_diff_pct, Some(0.0));
        assert_eq!(
            (rows[0].collisions, rows[0].episodes, rows[0].collision_pct),
            (Some(1), Some(2), 50.0)
        );
        assert_eq!(rows[0].lane_changes_total, 3);
        assert_eq!(rows[1].reward_diff_pct, Some(27.90));
        // Without the paper; a density without a baseline gets no difference.
        let opts = TableOptions {
            with_paper: false,
            ..TableOptions::default()
        };
        let rows = table_rows(&s, &[0.05, 0.11, 0.3], &opts);
        assert_eq!(rows.len(), 3);
        assert_eq!(
            (rows[0].controller.as_str(), rows[0].reward_diff_pct),
            ("acc", None)
        );
        // Another baseline.
        let opts = TableOptions {
            baseline: "pasac".into(),
            with_paper: false,
        };
        let rows = table_rows(&s, &[0.11], &opts);
        // MPC -40 vs PASAC -25: -15 / 25 = -60%.
        assert!((rows[1].reward_diff_pct.unwrap() + 60.0).abs() < 1e-12);
    }

    #[test]
    fn table3_text() {
        let s = summarize(&results());
        let text = render_table3(&s, 0.11, &TableOptions::default());
        println!("{text}");
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines[0].starts_with("Table 3."));
        assert!(lines[1].starts_with("Controller"));
        // Ours: rewards -20, -30: mean -25, s = 7.0711, hw = 12.7062 * 7.0711 / sqrt(2) = 63.53.
        let pasac = lines
            .iter()
            .find(|l| l.starts_with("PASAC (ours)"))
            .unwrap();
        assert!(pasac.contains("50.0% (1/2)"), "{pasac}");
        assert!(pasac.contains("-25.00 ± 63.53"), "{pasac}");
        assert!(pasac.contains("3 (1.50/ep)"), "{pasac}");
        assert!(pasac.ends_with("37.50%"), "{pasac}");
        let paper = lines
            .iter()
            .find(|l| l.starts_with("PASAC (paper)"))
            .unwrap();
        assert!(paper.contains("14.34") && paper.contains("-27.73") && paper.ends_with("27.90%"));
        let mpc = lines.iter().find(|l| l.starts_with("MPC (paper)")).unwrap();
        assert!(mpc.ends_with(" 0%"), "{mpc}");
        // Aligned: every row of the table body is as wide as the header's columns allow, and
        // the right-aligned last column ends at the same place on every row.
        let widths: Vec<usize> = lines[3..7].iter().map(|l| l.chars().count()).collect();
        assert!(widths.iter().all(|&w| w == widths[0]), "{widths:?}");
        // No results at a density.
        assert!(render_table3(&s, 0.3, &TableOptions::default()).contains("no results"));
    }

    #[test]
    fn table4_text_groups_by_density() {
        let s = summarize(&results());
        let text = render_table4(&s, &TABLE4_DENSITIES, &TableOptions::default());
        println!("{text}");
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines[1].starts_with("Density (veh/s)"));
        // 0.05: ACC only (no paper row for ACC), then a rule, then 0.2: four rows.
        assert!(lines[3].starts_with("0.05") && lines[3].contains("ACC"));
        assert!(lines[4].starts_with("-----"));
        assert!(lines[5].starts_with("0.2 ") && lines[5].contains("PASAC (ours)"));
        assert!(
            lines[6].starts_with(' ')
                && lines[6].contains("PASAC (paper)")
                && lines[6].contains("0.2%")
        );
        assert!(lines[8].contains("MPC (paper)") && lines[8].contains("-39.69"));
        // ACC at 0.05 has no MPC to compare with.
        assert!(lines[3].ends_with("n/a"));
        // PASAC -30 vs MPC -40 at 0.2: 25%.
        assert!(lines[5].ends_with("25.00%"));
    }

    #[test]
    fn seed_and_compute_tables() {
        let s = summarize(&results());
        let per_seed = [
            s[1].clone(),
            Summary {
                reward: crate::metrics::MeanCi {
                    mean: -35.0,
                    ..s[1].reward
                },
                ..s[1].clone()
            },
        ];
        let agg = SeedAggregate::from_summaries(&per_seed).unwrap();
        let text = render_seed_table(&[agg], &s, &TableOptions::default());
        println!("{text}");
        // Seeds' mean rewards -25 and -35: mean -30, hw = 12.7062 * 7.0711 / sqrt(2) = 63.53;
        // against MPC -40: 25%.
        let row = text.lines().find(|l| l.starts_with("PASAC")).unwrap();
        assert!(
            row.contains("-30.00 ± 63.53") && row.ends_with("25.00%"),
            "{row}"
        );

        let rows = compute_rows(&results());
        let names: Vec<&str> = rows.iter().map(|r| r.controller.as_str()).collect();
        assert_eq!(names, ["pasac", "tlacc", "acc"]);
        // PASAC: 1, 2, 2, 2, 1, 2 µs (seeds 0, 1, 0): sorted 1 1 2 2 2 2 -> median 2.
        assert_eq!(rows[0].stats.decisions, 6);
        assert_eq!(rows[0].stats.median_us, 2.0);
        let text = render_compute_table(&rows);
        println!("{text}");
        assert!(text.contains("Median (µs)"));
        assert!(
            text.lines()
                .any(|l| l.starts_with("PASAC") && l.contains("  6  "))
        );
        assert!(render_compute_table(&[]).contains("no decision times"));
    }

    #[test]
    fn csv_files() {
        let s = summarize(&results());
        let dir = tmp_dir("csv");
        let path = dir.join("table3.csv");
        write_table3_csv(&path, &s, TABLE3_DENSITY, &TableOptions::default()).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next().unwrap(), TABLE_CSV_COLUMNS.join(","));
        let first: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(&first[..6], ["0.11", "pasac", "ours", "2", "1", "50.0"]);
        assert_eq!(first[11], "-25.0");
        assert_eq!(first[13], "37.5");
        let paper: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(&paper[..5], ["0.11", "pasac", "paper", "", ""]);
        assert_eq!(paper[13], "27.9");
        assert_eq!(text.lines().count(), 5);
        // Round trip through the csv crate.
        let rows: Vec<TableRow> = ::csv::Reader::from_path(&path)
            .unwrap()
            .deserialize()
            .map(Result::unwrap)
            .collect();
        assert_eq!(
            rows,
            table_rows(&s, &[TABLE3_DENSITY], &TableOptions::default())
        );

        let path = dir.join("table4.csv");
        write_table4_csv(&path, &s, &TABLE4_DENSITIES, &TableOptions::default()).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 1 + 5);
        // Empty: just the header.
        write_table4_csv(&path, &[], &TABLE4_DENSITIES, &TableOptions::default()).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap().trim_end(),
            TABLE_CSV_COLUMNS.join(",")
        );
        // Unwritable path: a typed error naming the file.
        let err = write_table3_csv(
            Path::new("/nonexistent-dir/t.csv"),
            &s,
            0.11,
            &TableOptions::default(),
        )
        .unwrap_err();
        assert!(err.to_string().contains("/nonexistent-dir/t.csv"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn json_approx_eq(a: &serde_json::Value, b: &serde_json::Value) -> bool {
        use serde_json::Value;
        match (a, b) {
            (Value::Number(x), Value::Number(y)) => {
                let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
                (x - y).abs() <= 1e-12 * x.abs().max(y.abs()).max(1.0)
            }
            (Value::Array(x), Value::Array(y)) => {
                x.len() == y.len() && x.iter().zip(y).all(|(x, y)| json_approx_eq(x, y))
            }
            (Value::Object(x), Value::Object(y)) => {
                x.len() == y.len()
                    && x.iter()
                        .all(|(k, v)| y.get(k).is_some_and(|w| json_approx_eq(v, w)))
            }
            _ => a == b,
        }
    }

    #[test]
    fn take_timings_leaves_only_what_the_seeds_decide() {
        let res = results();
        let mut file = ResultsFile::new(Settings::default(), &res, Vec::new());
        assert!(!file.compute_time.is_empty());
        assert!(file.summaries.iter().any(|s| s.decision_time.is_some()));
        let t = file.take_timings();
        assert!(file.compute_time.is_empty());
        assert!(file.summaries.iter().all(|s| s.decision_time.is_none()));
        assert_eq!(t.decision_time.len(), file.summaries.len());
        assert!(!t.compute_time.is_empty());
        // The decision counts (not times) stay in the episode rows.
        assert_eq!(file.episodes[0].decisions, 2);
    }

    #[test]
    fn results_json_round_trip() {
        let res = results();
        let s = summarize(&res);
        let settings = Settings {
            eval_seeds: vec![0, 1],
            training_seeds: vec![1, 2, 3],
            episodes: 2,
            densities: vec![0.11, 0.05, 0.2],
            controllers: vec!["pasac".into(), "tlacc".into(), "acc".into()],
            backend: "ndarray".into(),
            traffic_backend: "embedded".into(),
            collision_episodes: 0,
            safety_checks: traffic_sim::SafetyChecks::on(),
            checkpoints: vec!["checkpoints/seed1.mpk".into()],
            env: Some(crate::env::EnvConfig::default()),
        };
        let agg = SeedAggregate::from_summaries(&[s[1].clone(), s[1].clone()]).unwrap();
        let file = ResultsFile::new(settings.clone(), &res, vec![agg]);
        assert_eq!(file.summaries.len(), 5);
        assert_eq!(file.episodes.len(), 7);
        assert_eq!(file.episodes[0].decisions, 2);
        assert_eq!(file.table_rows.len(), 4 + 1 + 4);
        assert_eq!(file.paper.table4.len(), 4);
        let dir = tmp_dir("json");
        let path = dir.join("results.json");
        write_results_json(&path, &file).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        // No traces or per-decision times in the file.
        assert!(!text.contains("\"trace\"") && !text.contains("decision_ns"));
        assert!(text.contains("\"backend\": \"ndarray\""));
        // serde_json parses floats "best effort" (exact round trips need its `float_roundtrip`
        // feature), so compare the values read back to 1e-12 relative.
        let back = serde_json::to_value(read_results_json(&path).unwrap()).unwrap();
        assert!(json_approx_eq(&back, &serde_json::to_value(&file).unwrap()));
        // Densities default to those found.
        let file = ResultsFile::new(Settings::default(), &res, vec![]);
        assert_eq!(file.table_rows.len(), 9);
        std::fs::write(&path, "{").unwrap();
        assert!(matches!(
            read_results_json(&path),
            Err(ReportError::Json { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn paper_pct_format() {
        assert_eq!(paper_pct(0.0), "0%");
        assert_eq!(paper_pct(0.2), "0.2%");
        assert_eq!(paper_pct(12.5), "12.5%");
        assert_eq!(paper_pct(10.0), "10%");
    }
}
