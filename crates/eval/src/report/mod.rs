//! Tables 3-4 as aligned text, CSV and JSON, beside the paper's numbers.
//!
//! * [`render_table3`], [`render_table4`]: the paper's layouts (Table 4 grouped by density),
//!   columns controller, collision %, average speed ± 95% CI, lane changes (total over the
//!   episodes), reward ± 95% CI and reward difference % against the MPC baseline, each of our
//!   rows followed by the paper's row for the same controller and density ([`PAPER_TABLE3`],
//!   [`PAPER_TABLE4`]).
//! * [`render_seed_table`]: a controller across training seeds ([`SeedAggregate`]).
//! * A learned controller's rows take the training seed as the unit of their intervals
//!   ([`crate::metrics::SeedSpread`]) and carry the paired difference against the MPC on the same
//!   traffic seeds ([`crate::metrics::paired_differences`], [`TableOptions::paired`]).
//! * [`render_compute_table`]: per-decision compute time ([`ComputeRow`]).
//! * [`write_table3_csv`], [`write_table4_csv`] (columns: [`TableRow`]) and
//!   [`write_results_json`] (schema: [`ResultsFile`]).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::keys::{ControllerId, Density};
use crate::metrics::{
    DecisionTimeStats, IntervalUnit, PairedDifference, SeedAggregate, Summary, find_summary,
    headline_paired, paired_differences, reward_difference_pct, summarize, wilson_interval,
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
    /// An ensemble's manifest could not be read.
    #[error("cannot read the ensemble manifest {}: {reason}", path.display())]
    Manifest {
        /// The manifest.
        path: PathBuf,
        /// What was wrong with it.
        reason: String,
    },
}

/// The training density, that of the paper's Table 3, veh/s.
pub const TABLE3_DENSITY: Density = Density::known(0.11);
/// The generalisation densities of the paper's Table 4, veh/s.
pub const TABLE4_DENSITIES: [Density; 2] = [Density::known(0.05), Density::known(0.20)];
/// The MPC baseline the reward difference is measured against.
pub const MPC_CONTROLLER: ControllerId = ControllerId::TLACC;
/// Version of the [`ResultsFile`] layout (bumped on incompatible changes).
pub const RESULTS_SCHEMA_VERSION: u32 = 3;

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

    fn k(name: &str) -> ControllerId {
        name.parse().unwrap()
    }

    fn d(v: f64) -> Density {
        Density::new(v).unwrap()
    }

    fn ds(v: &[f64]) -> Vec<Density> {
        v.iter().map(|&x| d(x)).collect()
    }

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
            controller: k(controller),
            density: d(density),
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
            terms: Default::default(),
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
        let p = paper_row(k("pasac"), d(0.11)).unwrap();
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
        let m = paper_row(k("tlacc"), d(0.11)).unwrap();
        assert_eq!((m.avg_speed, m.lane_changes, m.reward), (13.95, 25, -38.46));
        assert_eq!(paper_row(k("pasac"), d(0.05)).unwrap().reward, -25.74);
        assert_eq!(paper_row(k("tlacc"), d(0.05)).unwrap().reward, -36.66);
        let p = paper_row(k("pasac"), d(0.2)).unwrap();
        assert_eq!(
            (p.table, p.collision_pct, p.avg_speed, p.lane_changes),
            (4, 0.2, 14.25, 46)
        );
        assert_eq!(paper_row(k("tlacc"), d(0.20)).unwrap().lane_changes, 33);
        assert!(paper_row(k("acc"), d(0.11)).is_none());
        assert!(paper_row(k("pasac"), d(0.3)).is_none());
        // The paper's difference column agrees with its own means to 0.01 (see metrics).
        for pair in PAPER_TABLE3.chunks(2).chain(PAPER_TABLE4.chunks(2)) {
            let d = reward_difference_pct(pair[0].reward, pair[1].reward);
            assert!((d - pair[0].reward_diff_pct).abs() < 0.01, "{d}");
        }
    }

    #[test]
    fn rows_order_baseline_and_paper() {
        let s = summarize(&results());
        let rows = table_rows(&s, &ds(&[0.11]), &TableOptions::default());
        let keys: Vec<(&str, RowSource)> = rows
            .iter()
            .map(|r| (r.controller.name(), r.source))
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
        let rows = table_rows(&s, &ds(&[0.05, 0.11, 0.3]), &opts);
        assert_eq!(rows.len(), 3);
        assert_eq!(
            (rows[0].controller.name(), rows[0].reward_diff_pct),
            ("acc", None)
        );
        // Another baseline.
        let opts = TableOptions {
            baseline: k("pasac"),
            with_paper: false,
            paired: Vec::new(),
        };
        let rows = table_rows(&s, &ds(&[0.11]), &opts);
        // MPC -40 vs PASAC -25: -15 / 25 = -60%.
        assert!((rows[1].reward_diff_pct.unwrap() + 60.0).abs() < 1e-12);
    }

    #[test]
    fn table3_text() {
        let s = summarize(&results());
        let text = render_table3(&s, d(0.11), &TableOptions::default());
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
        assert!(render_table3(&s, d(0.3), &TableOptions::default()).contains("no results"));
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
        let names: Vec<&str> = rows.iter().map(|r| r.controller.name()).collect();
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
            d(0.11),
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
    fn an_ensemble_manifest_is_recorded_with_its_members_hashes() {
        let dir = tmp_dir("manifest");
        std::fs::create_dir_all(dir.join("m")).unwrap();
        // sha256("abc") and sha256("") (FIPS 180-2 and the empty-message vector).
        std::fs::write(dir.join("m/a.pasac"), "abc").unwrap();
        std::fs::write(dir.join("b.pasac"), "").unwrap();
        let manifest = dir.join("ens.toml");
        std::fs::write(&manifest, "members = [\"m/a.pasac\", \"b.pasac\"]\n").unwrap();
        let record = CheckpointRecord::from_file(&manifest, None).unwrap();
        let members = record.members.as_ref().unwrap();
        let shas: Vec<&str> = members.iter().map(|m| m.sha256.as_str()).collect();
        assert_eq!(
            shas,
            [
                "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad",
                "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
            ]
        );
        assert_eq!(members[0].path, dir.join("m/a.pasac").display().to_string());
        assert!(members.iter().all(|m| m.members.is_none()));
        // Written and read back, the members stay; a checkpoint's record has no such field.
        let text = serde_json::to_string(&record).unwrap();
        assert_eq!(
            serde_json::from_str::<CheckpointRecord>(&text).unwrap(),
            record
        );
        let plain = serde_json::to_string(&members[1]).unwrap();
        assert!(!plain.contains("members"), "{plain}");
        // A member missing on disk is an error naming it.
        std::fs::remove_file(dir.join("b.pasac")).unwrap();
        let err = CheckpointRecord::from_file(&manifest, None)
            .unwrap_err()
            .to_string();
        assert!(err.contains("b.pasac"), "{err}");
    }

    #[test]
    fn results_json_round_trip() {
        let res = results();
        let s = summarize(&res);
        let dir = tmp_dir("json");
        // sha256("abc"), the FIPS 180-2 test vector.
        let ckpt = dir.join("final.pasac");
        std::fs::write(&ckpt, "abc").unwrap();
        let record = CheckpointRecord::from_file(&ckpt, Some(1)).unwrap();
        assert_eq!(
            record.sha256,
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(record.members, None);
        let mut res = res;
        for e in res.iter_mut().filter(|e| e.controller == k("pasac")) {
            e.checkpoint = Some(record.path.clone());
        }
        let settings = Settings {
            eval_seeds: vec![DensitySeeds {
                density: d(0.11),
                seeds: vec![0, 1],
            }],
            training_seeds: vec![1, 2, 3],
            episodes: 2,
            densities: ds(&[0.11, 0.05, 0.2]),
            controllers: vec![k("pasac"), k("tlacc"), k("acc")],
            backend: "ndarray".into(),
            traffic_backend: "embedded".into(),
            collision_episodes: 0,
            safety_checks: traffic_sim::SafetyChecks::on(),
            checkpoints: vec![record.clone()],
            env: Some(crate::env::EnvConfig::default()),
        };
        let agg = SeedAggregate::from_summaries(&[s[1].clone(), s[1].clone()]).unwrap();
        let file = ResultsFile::new(settings.clone(), &res, vec![agg]);
        assert_eq!(file.summaries.len(), 5);
        assert_eq!(file.episodes.len(), 7);
        assert_eq!(file.episodes[0].decisions, 2);
        assert_eq!(file.table_rows.len(), 4 + 1 + 4);
        assert_eq!(file.paper.table4.len(), 4);
        // Every PASAC row names its checkpoint and that file's hash; the others neither.
        for e in &file.episodes {
            let pasac = e.controller == k("pasac");
            assert_eq!(e.checkpoint_sha256.as_ref() == Some(&record.sha256), pasac);
        }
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
    fn learned_rows_take_the_training_seed_as_the_unit_and_pair_with_the_mpc() {
        // MPC -30 / -50 on traffic seeds 0 / 1 at 0.11. PASAC checkpoint A: -20 / -30
        // (paired +10 / +20, mean 15), B: -40 / -50 (-10 / 0, mean -5). Rule: -35 / -45
        // (-5 / +5).
        let mut res = vec![
            ep("tlacc", 0.11, 0, -30.0, 13.9, 0, false),
            ep("tlacc", 0.11, 1, -50.0, 13.9, 0, false),
            ep("rule", 0.11, 0, -35.0, 13.9, 0, false),
            ep("rule", 0.11, 1, -45.0, 13.9, 0, false),
        ];
        for (ckpt, rewards, speeds) in [
            ("A", [-20.0, -30.0], [14.0, 14.2]),
            ("B", [-40.0, -50.0], [13.0, 13.2]),
        ] {
            for seed in 0..2 {
                let mut e = ep(
                    "pasac",
                    0.11,
                    seed,
                    rewards[seed as usize],
                    speeds[seed as usize],
                    0,
                    false,
                );
                e.checkpoint = Some(ckpt.into());
                res.push(e);
            }
        }
        let paired = paired_differences(&res, MPC_CONTROLLER);
        // Per checkpoint over its episodes, the headline over the two seeds, and rule.
        let pick = |c: &str, ckpt: Option<&str>| {
            paired
                .iter()
                .find(|p| p.controller == k(c) && p.checkpoint.as_deref() == ckpt)
                .unwrap()
        };
        assert_eq!(pick("pasac", Some("A")).diff.mean, 15.0);
        assert_eq!(pick("pasac", Some("B")).diff.mean, -5.0);
        let head = pick("pasac", None);
        assert_eq!((head.unit, head.pairs), (IntervalUnit::TrainingSeeds, 4));
        // Seed means 15 and -5: mean 5, s = 10 sqrt(2), half-width t(0.975, 1) s / sqrt(2).
        assert!((head.diff.mean - 5.0).abs() < 1e-12);
        let t1 = 12.706_204_736;
        assert!((head.diff.half_width.unwrap() - t1 * 10.0).abs() < 1e-6);
        let rule = pick("rule", None);
        assert_eq!(rule.unit, IntervalUnit::Episodes);
        // Differences -5 and +5: mean 0, s = 5 sqrt(2), half-width t1 * 5.
        assert!(rule.diff.mean.abs() < 1e-12);
        assert!((rule.diff.half_width.unwrap() - t1 * 5.0).abs() < 1e-6);

        let opts = TableOptions {
            paired: paired.clone(),
            ..TableOptions::default()
        };
        let rows = table_rows(&summarize(&res), &ds(&[0.11]), &opts);
        let pasac = rows
            .iter()
            .find(|r| r.controller == k("pasac") && r.source == RowSource::Ours)
            .unwrap();
        assert_eq!(pasac.interval, Some(IntervalUnit::TrainingSeeds));
        assert_eq!(pasac.seeds, Some(2));
        // Seed means -25 and -45: mean -35, half-width t1 * 10; speeds 14.1 and 13.1.
        assert!((pasac.reward + 35.0).abs() < 1e-12);
        assert!((pasac.reward_ci95.unwrap() - t1 * 10.0).abs() < 1e-6);
        assert!((pasac.avg_speed - 13.6).abs() < 1e-12);
        assert!((pasac.avg_speed_ci95.unwrap() - t1 * 0.5).abs() < 1e-6);
        // The per-episode spread stays as the secondary column: four rewards -20 .. -50.
        let by_episode = crate::metrics::MeanCi::from_samples(&[-20.0, -30.0, -40.0, -50.0]);
        assert_eq!(pasac.reward_ci95_episodes, by_episode.unwrap().half_width);
        assert_eq!(pasac.paired_diff, Some(head.diff.mean));
        let mpc = rows
            .iter()
            .find(|r| r.controller == k("tlacc") && r.source == RowSource::Ours)
            .unwrap();
        assert_eq!(
            (mpc.interval, mpc.paired_diff),
            (Some(IntervalUnit::Episodes), None)
        );
        let text = render_table3(&summarize(&res), d(0.11), &opts);
        assert!(text.contains("over training seeds"), "{text}");
        assert!(text.contains("5.00 ± 127.06*"), "{text}");
    }

    #[test]
    fn paper_pct_format() {
        assert_eq!(paper_pct(0.0), "0%");
        assert_eq!(paper_pct(0.2), "0.2%");
        assert_eq!(paper_pct(12.5), "12.5%");
        assert_eq!(paper_pct(10.0), "10%");
    }
}
