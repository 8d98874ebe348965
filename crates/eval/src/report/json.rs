//! `results.json`: everything the tables were made from.

use super::*;

// ---------------------------------------------------------------------------------------------
// JSON
// ---------------------------------------------------------------------------------------------

/// The evaluation episodes' seeds at one density.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DensitySeeds {
    /// Traffic flow, veh/s.
    pub density: Density,
    /// Episode seeds at it, in order (the same traffic for every controller).
    pub seeds: Vec<u64>,
}

/// A checkpoint evaluated, as found on disk.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckpointRecord {
    /// Path as given to `compare`.
    pub path: String,
    /// SHA-256 of the file, lowercase hex (as `sha256sum` prints it).
    pub sha256: String,
    /// The seed it was trained with, from the `train_config.json` beside it (`None` without one).
    pub training_seed: Option<u64>,
    /// For an ensemble's manifest, its members as found on disk (the manifest's own hash does
    /// not cover the files it names); absent for a checkpoint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub members: Option<Vec<CheckpointRecord>>,
}

impl CheckpointRecord {
    /// Hashes the checkpoint at `path`; for an ensemble's manifest
    /// ([`crate::ensemble::is_manifest`]) also each member it names, with the seed in the
    /// `train_config.json` beside the member.
    pub fn from_file(path: &Path, training_seed: Option<u64>) -> Result<Self, ReportError> {
        use sha2::{Digest, Sha256};
        let bytes = std::fs::read(path).map_err(|source| ReportError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let digest = Sha256::digest(&bytes);
        let sha256 = digest.iter().map(|b| format!("{b:02x}")).collect();
        let members = if crate::ensemble::is_manifest(path) {
            let manifest = crate::ensemble::EnsembleManifest::read(path).map_err(|e| {
                ReportError::Manifest {
                    path: path.to_path_buf(),
                    reason: e.to_string(),
                }
            })?;
            let records = manifest
                .members
                .iter()
                .map(|m| {
                    let seed = crate::train::trained_config(m)
                        .ok()
                        .flatten()
                        .map(|c| c.seed);
                    Self::from_file(m, seed)
                })
                .collect::<Result<Vec<_>, _>>()?;
            Some(records)
        } else {
            None
        };
        Ok(Self {
            path: path.display().to_string(),
            sha256,
            training_seed,
            members,
        })
    }
}

/// How the results were produced.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Settings {
    /// Episode seeds per density (the same traffic for every controller).
    pub eval_seeds: Vec<DensitySeeds>,
    /// Training seeds of the PASAC checkpoints evaluated.
    pub training_seeds: Vec<u64>,
    /// Test episodes per controller and density.
    pub episodes: usize,
    /// Traffic densities evaluated, veh/s.
    pub densities: Vec<Density>,
    /// Controllers evaluated.
    pub controllers: Vec<ControllerId>,
    /// Name of the burn backend PASAC ran on.
    pub backend: String,
    /// The traffic simulator (`embedded` or `sumo`).
    #[serde(default)]
    pub traffic_backend: String,
    /// Episodes per controller and density behind [`ResultsFile::collision_rates`].
    #[serde(default)]
    pub collision_episodes: usize,
    /// The simulator's safety checks on the ego's commands (files written before they existed
    /// read as off, which is what those runs had).
    #[serde(default)]
    pub safety_checks: traffic_sim::SafetyChecks,
    /// Checkpoint files used.
    pub checkpoints: Vec<CheckpointRecord>,
    /// The environment evaluated (every reading of the paper; the density is per episode).
    #[serde(default)]
    pub env: Option<crate::env::EnvConfig>,
}

/// One episode without its trace and per-decision times (see [`EpisodeResult`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRow {
    /// The controller.
    pub controller: ControllerId,
    /// Traffic flow, veh/s.
    pub density: Density,
    /// Episode seed.
    pub seed: u64,
    /// Steps taken.
    pub steps: usize,
    /// Sum of rewards.
    pub total_reward: f64,
    /// Mean ego speed, m/s.
    pub avg_speed: f64,
    /// Lane changes made.
    pub lane_changes: usize,
    /// Ended by a collision.
    pub collided: bool,
    /// Ended by the time limit.
    pub truncated: bool,
    /// Number of decisions timed (the times themselves are in `compute_time`).
    pub decisions: usize,
    /// The ego ended ahead of the vehicle it started behind (`null`: none at the start).
    #[serde(default)]
    pub passed_leader: Option<bool>,
    /// RMS jerk over the episode, m/s³.
    #[serde(default)]
    pub jerk_rms: f64,
    /// Steps on which the safe-speed cap changed the command.
    #[serde(default)]
    pub cap_interventions: usize,
    /// Shortest time between two lane changes, s (`null` with fewer than two).
    #[serde(default)]
    pub min_lane_change_interval_s: Option<f64>,
    /// The checkpoint of a learned controller.
    #[serde(default)]
    pub checkpoint: Option<String>,
    /// SHA-256 of that checkpoint file (as in [`Settings::checkpoints`]).
    #[serde(default)]
    pub checkpoint_sha256: Option<String>,
    /// The episode's reward by term, summing to `total_reward` (`null` in files written before
    /// the split existed).
    #[serde(default)]
    pub reward_terms: Option<crate::reward::TermSums>,
}

impl From<&EpisodeResult> for EpisodeRow {
    fn from(e: &EpisodeResult) -> Self {
        Self {
            controller: e.controller,
            density: e.density,
            seed: e.seed,
            steps: e.steps,
            total_reward: e.total_reward,
            avg_speed: e.avg_speed,
            lane_changes: e.lane_changes,
            collided: e.collided,
            truncated: e.truncated,
            decisions: e.decision_ns.len(),
            passed_leader: e.passed_leader,
            jerk_rms: e.jerk_rms,
            cap_interventions: e.cap_interventions,
            min_lane_change_interval_s: e.min_lane_change_interval_s,
            checkpoint: e.checkpoint.clone(),
            checkpoint_sha256: None,
            reward_terms: Some(e.terms),
        }
    }
}

/// The paper's Tables 3 and 4.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PaperReference {
    /// [`PAPER_TABLE3`].
    pub table3: Vec<PaperRow>,
    /// [`PAPER_TABLE4`].
    pub table4: Vec<PaperRow>,
}

impl Default for PaperReference {
    fn default() -> Self {
        Self {
            table3: PAPER_TABLE3.to_vec(),
            table4: PAPER_TABLE4.to_vec(),
        }
    }
}

/// The schema of `results.json`: everything the tables were made from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResultsFile {
    /// [`RESULTS_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The crate and version that wrote the file, e.g. `lanechange-eval 0.1.0`.
    pub generator: String,
    /// How the results were produced.
    pub settings: Settings,
    /// One [`Summary`] per (controller, density).
    pub summaries: Vec<Summary>,
    /// Table rows over every evaluated density, ours beside the paper's (as in the CSVs).
    pub table_rows: Vec<TableRow>,
    /// Controllers across training seeds.
    pub seed_aggregates: Vec<SeedAggregate>,
    /// Reward differences against the MPC on the same traffic seeds: per checkpoint over its
    /// episodes, and over training seeds for a controller with several checkpoints.
    pub paired_differences: Vec<PairedDifference>,
    /// Per-decision compute time per controller.
    pub compute_time: Vec<ComputeRow>,
    /// Every episode, without traces or per-decision times.
    pub episodes: Vec<EpisodeRow>,
    /// Collision rates over [`Settings::collision_episodes`] episodes (empty if not measured).
    #[serde(default)]
    pub collision_rates: Vec<CollisionRow>,
    /// The paper's numbers, for side-by-side comparison.
    pub paper: PaperReference,
}

impl ResultsFile {
    /// Build the file from the raw episodes: summaries, paired differences against the MPC,
    /// table rows (over `settings.densities`, or over the densities found in `results` if that
    /// is empty, with the default [`TableOptions`] and those differences), compute times and
    /// trace-free episode rows, each PASAC row with its checkpoint's hash from
    /// `settings.checkpoints`.
    pub fn new(
        settings: Settings,
        results: &[EpisodeResult],
        seed_aggregates: Vec<SeedAggregate>,
    ) -> Self {
        let summaries = summarize(results);
        let mut densities = settings.densities.clone();
        if densities.is_empty() {
            for s in &summaries {
                if !densities.contains(&s.density) {
                    densities.push(s.density);
                }
            }
        }
        let paired = paired_differences(results, MPC_CONTROLLER);
        let opts = TableOptions {
            paired: paired.clone(),
            ..TableOptions::default()
        };
        let table_rows = table_rows(&summaries, &densities, &opts);
        let episodes = results
            .iter()
            .map(|e| {
                let mut row = EpisodeRow::from(e);
                row.checkpoint_sha256 = e.checkpoint.as_ref().and_then(|c| {
                    settings
                        .checkpoints
                        .iter()
                        .find(|r| &r.path == c)
                        .map(|r| r.sha256.clone())
                });
                row
            })
            .collect();
        Self {
            schema_version: RESULTS_SCHEMA_VERSION,
            generator: format!("{} {}", env!("CARGO_PKG_NAME"), env!("CARGO_PKG_VERSION")),
            settings,
            summaries,
            table_rows,
            seed_aggregates,
            paired_differences: paired,
            compute_time: compute_rows(results),
            episodes,
            collision_rates: Vec::new(),
            paper: PaperReference::default(),
        }
    }
}

impl ResultsFile {
    /// Takes the wall-clock timings out of the file (the compute-time rows and every summary's
    /// decision times) and returns them: everything left depends only on the seeds and the
    /// configuration, so rerunning the same command rewrites the same file.
    pub fn take_timings(&mut self) -> Timings {
        Timings {
            compute_time: std::mem::take(&mut self.compute_time),
            decision_time: self
                .summaries
                .iter_mut()
                .map(|s| (s.controller, s.density, s.decision_time.take()))
                .collect(),
        }
    }
}

/// The run-dependent part of a [`ResultsFile`], written beside it as `timings.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Per-decision compute time per controller.
    pub compute_time: Vec<ComputeRow>,
    /// `(controller, density, decision times)` per summary.
    pub decision_time: Vec<(ControllerId, Density, Option<DecisionTimeStats>)>,
}

/// Write `results` as pretty-printed JSON to `path`.
pub fn write_results_json(path: &Path, results: &ResultsFile) -> Result<(), ReportError> {
    let io_err = |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut w = BufWriter::new(File::create(path).map_err(io_err)?);
    serde_json::to_writer_pretty(&mut w, results).map_err(|source| ReportError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    w.write_all(b"\n").map_err(io_err)?;
    w.flush().map_err(io_err)
}

/// Read a `results.json` written by [`write_results_json`].
pub fn read_results_json(path: &Path) -> Result<ResultsFile, ReportError> {
    let text = std::fs::read_to_string(path).map_err(|source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|source| ReportError::Json {
        path: path.to_path_buf(),
        source,
    })
}
