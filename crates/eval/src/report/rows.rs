//! The rows of the tables, computed from the summaries and episodes: ours beside the
//! paper's, compute times, long-run collision rates.

use super::*;

// ---------------------------------------------------------------------------------------------
// Table rows
// ---------------------------------------------------------------------------------------------

/// Where a table row's numbers come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RowSource {
    /// Measured by this crate.
    Ours,
    /// Copied from the paper.
    Paper,
}

/// One row of Table 3 or 4; also the CSV record of `table3.csv` / `table4.csv`, whose columns
/// are these fields in this order (empty where `None`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableRow {
    /// Traffic flow, veh/s.
    pub density: Density,
    /// The controller.
    pub controller: ControllerId,
    /// `ours` or `paper`.
    pub source: RowSource,
    /// Test episodes (empty for paper rows: the paper used 100).
    pub episodes: Option<usize>,
    /// Episodes ending in a collision (empty for paper rows).
    pub collisions: Option<usize>,
    /// Collision rate, percent.
    pub collision_pct: f64,
    /// Upper end of the Wilson 95% interval of the collision rate, percent.
    pub collision_pct_upper95: Option<f64>,
    /// Mean over episodes of the average speed, m/s.
    pub avg_speed: f64,
    /// Half-width of its 95% CI, m/s.
    pub avg_speed_ci95: Option<f64>,
    /// Lane changes summed over the episodes.
    pub lane_changes_total: usize,
    /// Mean lane changes per episode.
    pub lane_changes_mean: Option<f64>,
    /// Mean episode reward (cost).
    pub reward: f64,
    /// Half-width of its 95% CI.
    pub reward_ci95: Option<f64>,
    /// Reward difference against the MPC baseline at the same density, percent
    /// ([`reward_difference_pct`]); empty when there is no baseline row.
    pub reward_diff_pct: Option<f64>,
    /// Mean steps per episode.
    pub mean_steps: Option<f64>,
    /// What the intervals of `avg_speed` and `reward` are over: the training seeds for a
    /// controller evaluated with two or more checkpoints (Student t on the per-seed means),
    /// else episodes; empty for paper rows.
    pub interval: Option<IntervalUnit>,
    /// Training seeds behind the row (empty unless `interval` is over training seeds).
    pub seeds: Option<usize>,
    /// Half-width of the speed's 95% interval over episodes, m/s: the secondary spread of a
    /// row whose headline interval is over seeds (the same as `avg_speed_ci95` otherwise).
    pub avg_speed_ci95_episodes: Option<f64>,
    /// Half-width of the reward's 95% interval over episodes (as `avg_speed_ci95_episodes`).
    pub reward_ci95_episodes: Option<f64>,
    /// Mean paired reward difference against the baseline on the same traffic seeds
    /// (controller - baseline; positive is better), [`PairedDifference`]'s headline.
    pub paired_diff: Option<f64>,
    /// Half-width of its 95% interval, over the same unit as `interval`.
    pub paired_diff_ci95: Option<f64>,
}

/// Options of the comparison tables.
#[derive(Debug, Clone, PartialEq)]
pub struct TableOptions {
    /// Controller the reward difference is measured against (default [`MPC_CONTROLLER`]).
    pub baseline: ControllerId,
    /// Add the paper's row after each of ours where the paper has one (default `true`).
    pub with_paper: bool,
    /// Paired differences against `baseline` to show ([`paired_differences`]; default none).
    pub paired: Vec<PairedDifference>,
}

impl Default for TableOptions {
    fn default() -> Self {
        Self {
            baseline: MPC_CONTROLLER,
            with_paper: true,
            paired: Vec::new(),
        }
    }
}

pub(super) fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

pub(super) fn our_row(
    s: &Summary,
    baseline: Option<&Summary>,
    paired: Option<&PairedDifference>,
) -> TableRow {
    // A learned controller's unit of replication is the training seed.
    let (speed, reward, interval, seeds) = match &s.over_seeds {
        Some(o) => (
            o.avg_speed,
            o.reward,
            IntervalUnit::TrainingSeeds,
            Some(o.seeds),
        ),
        None => (s.avg_speed, s.reward, IntervalUnit::Episodes, None),
    };
    TableRow {
        density: s.density,
        controller: s.controller,
        source: RowSource::Ours,
        episodes: Some(s.episodes),
        collisions: Some(s.collisions),
        collision_pct: s.collision_pct(),
        collision_pct_upper95: Some(100.0 * s.collision_rate_ci.1),
        avg_speed: speed.mean,
        avg_speed_ci95: speed.half_width,
        lane_changes_total: s.lane_changes_total,
        lane_changes_mean: Some(s.lane_changes_mean),
        reward: reward.mean,
        reward_ci95: reward.half_width,
        reward_diff_pct: baseline
            .and_then(|b| finite(reward_difference_pct(reward.mean, b.reward.mean))),
        mean_steps: Some(s.mean_steps),
        interval: Some(interval),
        seeds,
        avg_speed_ci95_episodes: s.avg_speed.half_width,
        reward_ci95_episodes: s.reward.half_width,
        paired_diff: paired.map(|p| p.diff.mean),
        paired_diff_ci95: paired.and_then(|p| p.diff.half_width),
    }
}

impl From<&PaperRow> for TableRow {
    fn from(p: &PaperRow) -> Self {
        TableRow {
            density: p.density,
            controller: p.controller,
            source: RowSource::Paper,
            episodes: None,
            collisions: None,
            collision_pct: p.collision_pct,
            collision_pct_upper95: None,
            avg_speed: p.avg_speed,
            avg_speed_ci95: None,
            lane_changes_total: p.lane_changes,
            lane_changes_mean: None,
            reward: p.reward,
            reward_ci95: None,
            reward_diff_pct: Some(p.reward_diff_pct),
            mean_steps: None,
            interval: None,
            seeds: None,
            avg_speed_ci95_episodes: None,
            reward_ci95_episodes: None,
            paired_diff: None,
            paired_diff_ci95: None,
        }
    }
}

/// The rows of a comparison table: for each density in `densities` (in that order) that has at
/// least one summary, our summaries at it (PASAC, MPC, ACC, rule-based), each followed by the
/// paper's row when `opts.with_paper` and the paper has one.
pub fn table_rows(
    summaries: &[Summary],
    densities: &[Density],
    opts: &TableOptions,
) -> Vec<TableRow> {
    let mut rows = Vec::new();
    for &d in densities {
        let mut here: Vec<&Summary> = summaries.iter().filter(|s| s.density == d).collect();
        here.sort_by_key(|s| s.controller);
        let baseline = find_summary(summaries, opts.baseline, d);
        for s in here {
            let paired = headline_paired(&opts.paired, s.controller, d);
            rows.push(our_row(s, baseline, paired));
            if opts.with_paper
                && let Some(p) = paper_row(s.controller, d)
            {
                rows.push(p.into());
            }
        }
    }
    rows
}

// ---------------------------------------------------------------------------------------------
// Compute time
// ---------------------------------------------------------------------------------------------

/// Per-decision compute time of one controller over all its episodes (every density).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ComputeRow {
    /// The controller.
    pub controller: ControllerId,
    /// Statistics of its decision times.
    pub stats: DecisionTimeStats,
}

/// One [`ComputeRow`] per controller that recorded decision times, pooled over densities,
/// ordered PASAC, MPC, ACC, rule-based.
pub fn compute_rows(results: &[EpisodeResult]) -> Vec<ComputeRow> {
    let mut ids: Vec<ControllerId> = results.iter().map(|r| r.controller).collect();
    ids.sort();
    ids.dedup();
    ids.into_iter()
        .filter_map(|kind| {
            DecisionTimeStats::from_episodes(results.iter().filter(|r| r.controller == kind)).map(
                |stats| ComputeRow {
                    controller: kind,
                    stats,
                },
            )
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Long-run collision rate
// ---------------------------------------------------------------------------------------------

/// The collision rate of one controller at one density over many episodes (PASAC pooled over its
/// training seeds), with the Wilson 95% interval: a rate such as the paper's 0.2% needs hundreds
/// of episodes to mean anything.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CollisionRow {
    /// The controller.
    pub controller: ControllerId,
    /// Traffic flow, veh/s.
    pub density: Density,
    /// Episodes run.
    pub episodes: usize,
    /// Episodes that ended in a collision.
    pub collisions: usize,
    /// `collisions / episodes`, %.
    pub rate_pct: f64,
    /// Wilson 95% interval, lower end, %.
    pub ci_low_pct: f64,
    /// Wilson 95% interval, upper end, %.
    pub ci_high_pct: f64,
}

/// One [`CollisionRow`] per (controller, density) in `results`, in order of appearance.
pub fn collision_rows(results: &[EpisodeResult]) -> Vec<CollisionRow> {
    let mut rows: Vec<CollisionRow> = Vec::new();
    for r in results {
        let at = rows
            .iter()
            .position(|c| c.controller == r.controller && c.density == r.density);
        let at = at.unwrap_or_else(|| {
            rows.push(CollisionRow {
                controller: r.controller,
                density: r.density,
                episodes: 0,
                collisions: 0,
                rate_pct: 0.0,
                ci_low_pct: 0.0,
                ci_high_pct: 0.0,
            });
            rows.len() - 1
        });
        rows[at].episodes += 1;
        rows[at].collisions += usize::from(r.collided);
    }
    for row in &mut rows {
        let (lo, hi) = wilson_interval(row.collisions, row.episodes);
        row.rate_pct = 100.0 * row.collisions as f64 / row.episodes as f64;
        row.ci_low_pct = 100.0 * lo;
        row.ci_high_pct = 100.0 * hi;
    }
    rows
}
