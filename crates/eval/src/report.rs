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
        source: csv::Error,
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

// ---------------------------------------------------------------------------------------------
// The paper's numbers
// ---------------------------------------------------------------------------------------------

/// One row of the paper's Table 3 or 4, as printed there (100 test episodes each).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PaperRow {
    /// The paper's table number (3 or 4).
    pub table: u8,
    /// Traffic flow, veh/s.
    pub density: f64,
    /// Our controller name for the paper's row (`pasac` for PASAC, `tlacc` for MPC).
    pub controller: Cow<'static, str>,
    /// Collision rate, percent.
    pub collision_pct: f64,
    /// Average speed, m/s.
    pub avg_speed: f64,
    /// Lane changes, total over the 100 episodes.
    pub lane_changes: usize,
    /// Mean episode reward (cost).
    pub reward: f64,
    /// Reward (cost) difference against MPC, percent (0 for MPC itself).
    pub reward_diff_pct: f64,
}

#[expect(
    clippy::too_many_arguments,
    reason = "one argument per column of the paper's table"
)]
const fn paper(
    table: u8,
    density: f64,
    controller: &'static str,
    collision_pct: f64,
    avg_speed: f64,
    lane_changes: usize,
    reward: f64,
    reward_diff_pct: f64,
) -> PaperRow {
    PaperRow {
        table,
        density,
        controller: Cow::Borrowed(controller),
        collision_pct,
        avg_speed,
        lane_changes,
        reward,
        reward_diff_pct,
    }
}

/// The paper's Table 3 (0.11 veh/s): PASAC and MPC.
pub static PAPER_TABLE3: [PaperRow; 2] = [
    paper(3, 0.11, "pasac", 0.0, 14.34, 34, -27.73, 27.90),
    paper(3, 0.11, "tlacc", 0.0, 13.95, 25, -38.46, 0.0),
];

/// The paper's Table 4 (0.05 and 0.20 veh/s): PASAC and MPC at each.
pub static PAPER_TABLE4: [PaperRow; 4] = [
    paper(4, 0.05, "pasac", 0.0, 14.40, 24, -25.74, 29.78),
    paper(4, 0.05, "tlacc", 0.0, 13.97, 19, -36.66, 0.0),
    paper(4, 0.20, "pasac", 0.2, 14.25, 46, -27.53, 30.63),
    paper(4, 0.20, "tlacc", 0.0, 13.92, 33, -39.69, 0.0),
];

fn same_density(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

/// The paper's row for `controller` at `density`, if the paper reports one.
pub fn paper_row(controller: &str, density: f64) -> Option<&'static PaperRow> {
    PAPER_TABLE3
        .iter()
        .chain(PAPER_TABLE4.iter())
        .find(|r| r.controller == controller && same_density(r.density, density))
}

/// Display name of a controller: `pasac` → `PASAC`, `tlacc` → `MPC` (the paper's name for
/// TLACC), `acc` → `ACC`, `rule` → `Rule-based`; any other name unchanged.
pub fn controller_label(name: &str) -> String {
    match name {
        "pasac" => "PASAC".into(),
        "tlacc" => "MPC".into(),
        "acc" => "ACC".into(),
        "rule" => "Rule-based".into(),
        other => other.into(),
    }
}

/// Sort key of controllers in tables: PASAC, MPC, ACC, rule-based, then the rest.
fn controller_rank(name: &str) -> usize {
    match name {
        "pasac" => 0,
        "tlacc" => 1,
        "acc" => 2,
        "rule" => 3,
        _ => 4,
    }
}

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
    pub density: f64,
    /// Controller name (`pasac`, `tlacc`, ...).
    pub controller: String,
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
}

/// Options of the comparison tables.
#[derive(Debug, Clone, PartialEq)]
pub struct TableOptions {
    /// Controller the reward difference is measured against (default [`MPC_CONTROLLER`]).
    pub baseline: String,
    /// Add the paper's row after each of ours where the paper has one (default `true`).
    pub with_paper: bool,
}

impl Default for TableOptions {
    fn default() -> Self {
        Self {
            baseline: MPC_CONTROLLER.to_string(),
            with_paper: true,
        }
    }
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

fn our_row(s: &Summary, baseline: Option<&Summary>) -> TableRow {
    TableRow {
        density: s.density,
        controller: s.controller.clone(),
        source: RowSource::Ours,
        episodes: Some(s.episodes),
        collisions: Some(s.collisions),
        collision_pct: s.collision_pct(),
        collision_pct_upper95: Some(100.0 * s.collision_rate_ci.1),
        avg_speed: s.avg_speed.mean,
        avg_speed_ci95: s.avg_speed.half_width,
        lane_changes_total: s.lane_changes_total,
        lane_changes_mean: Some(s.lane_changes_mean),
        reward: s.reward.mean,
        reward_ci95: s.reward.half_width,
        reward_diff_pct: baseline
            .and_then(|b| finite(reward_difference_pct(s.reward.mean, b.reward.mean))),
        mean_steps: Some(s.mean_steps),
    }
}

impl From<&PaperRow> for TableRow {
    fn from(p: &PaperRow) -> Self {
        TableRow {
            density: p.density,
            controller: p.controller.to_string(),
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
        }
    }
}

/// The rows of a comparison table: for each density in `densities` (in that order) that has at
/// least one summary, our summaries at it (PASAC, MPC, ACC, rule-based, then others in order of
/// appearance), each followed by the paper's row when `opts.with_paper` and the paper has one.
pub fn table_rows(summaries: &[Summary], densities: &[f64], opts: &TableOptions) -> Vec<TableRow> {
    let mut rows = Vec::new();
    for &d in densities {
        let mut here: Vec<&Summary> = summaries
            .iter()
            .filter(|s| same_density(s.density, d))
            .collect();
        here.sort_by_key(|s| controller_rank(&s.controller));
        let baseline = find_summary(summaries, &opts.baseline, d);
        for s in here {
            rows.push(our_row(s, baseline));
            if opts.with_paper
                && let Some(p) = paper_row(&s.controller, d)
            {
                rows.push(p.into());
            }
        }
    }
    rows
}

// ---------------------------------------------------------------------------------------------
// Aligned text
// ---------------------------------------------------------------------------------------------

#[derive(Clone, Copy)]
enum Align {
    Left,
    Right,
}

enum Line {
    Cells(Vec<String>),
    Rule,
}

/// A plain-text table with columns padded to their widest cell (counted in chars).
struct TextTable {
    header: Vec<String>,
    align: Vec<Align>,
    lines: Vec<Line>,
}

impl TextTable {
    fn new(header: &[&str], align: &[Align]) -> Self {
        Self {
            header: header.iter().map(|s| s.to_string()).collect(),
            align: align.to_vec(),
            lines: vec![],
        }
    }

    fn row(&mut self, cells: Vec<String>) {
        self.lines.push(Line::Cells(cells));
    }

    fn rule(&mut self) {
        self.lines.push(Line::Rule);
    }

    fn render(&self) -> String {
        let ncol = self.header.len();
        let mut width: Vec<usize> = self.header.iter().map(|h| h.chars().count()).collect();
        for line in &self.lines {
            if let Line::Cells(c) = line {
                for (w, cell) in width.iter_mut().zip(c) {
                    *w = (*w).max(cell.chars().count());
                }
            }
        }
        let total: usize = width.iter().sum::<usize>() + 2 * ncol.saturating_sub(1);
        let fmt = |cells: &[String]| -> String {
            let mut out = String::new();
            for (i, w) in width.iter().enumerate() {
                let cell = cells.get(i).map(String::as_str).unwrap_or("");
                let pad = w - cell.chars().count().min(*w);
                if i > 0 {
                    out.push_str("  ");
                }
                match self.align.get(i).copied().unwrap_or(Align::Left) {
                    Align::Left => {
                        out.push_str(cell);
                        out.extend(std::iter::repeat_n(' ', pad));
                    }
                    Align::Right => {
                        out.extend(std::iter::repeat_n(' ', pad));
                        out.push_str(cell);
                    }
                }
            }
            out.trim_end().to_string()
        };
        let mut out = String::new();
        out.push_str(&fmt(&self.header));
        out.push('\n');
        out.push_str(&"-".repeat(total));
        out.push('\n');
        for line in &self.lines {
            match line {
                Line::Cells(c) => out.push_str(&fmt(c)),
                Line::Rule => out.push_str(&"-".repeat(total)),
            }
            out.push('\n');
        }
        out
    }
}

fn pm(mean: f64, hw: Option<f64>, digits: usize) -> String {
    match hw {
        Some(h) => format!("{mean:.digits$} ± {h:.digits$}"),
        None => format!("{mean:.digits$}"),
    }
}

/// `0.2` → `0.2%`, `0` → `0%`: the paper's way of printing its collision rates.
fn paper_pct(x: f64) -> String {
    let s = format!("{x:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    format!("{s}%")
}

fn row_cells(r: &TableRow, with_paper: bool) -> Vec<String> {
    let label = controller_label(&r.controller);
    let label = match (r.source, with_paper) {
        (RowSource::Paper, _) => format!("{label} (paper)"),
        (RowSource::Ours, true) => format!("{label} (ours)"),
        (RowSource::Ours, false) => label,
    };
    let collision = match (r.collisions, r.episodes) {
        (Some(k), Some(n)) => format!("{:.1}% ({k}/{n})", r.collision_pct),
        _ => paper_pct(r.collision_pct),
    };
    let lane_changes = match r.lane_changes_mean {
        Some(m) => format!("{} ({m:.2}/ep)", r.lane_changes_total),
        None => r.lane_changes_total.to_string(),
    };
    let diff = match (r.source, r.reward_diff_pct) {
        (_, None) => "n/a".to_string(),
        (RowSource::Paper, Some(0.0)) => "0%".to_string(),
        (_, Some(d)) => format!("{d:.2}%"),
    };
    vec![
        label,
        collision,
        pm(r.avg_speed, r.avg_speed_ci95, 2),
        lane_changes,
        pm(r.reward, r.reward_ci95, 2),
        diff,
    ]
}

const METRIC_HEADER: [&str; 6] = [
    "Controller",
    "Collision",
    "Avg speed (m/s)",
    "Lane changes (total)",
    "Reward (cost)",
    "Reward diff.",
];

const METRIC_ALIGN: [Align; 6] = [
    Align::Left,
    Align::Right,
    Align::Right,
    Align::Right,
    Align::Right,
    Align::Right,
];

fn footnote(opts: &TableOptions) -> String {
    format!(
        "± : 95% confidence interval over episodes (Student t). Lane changes: total over the \
         episodes (per-episode mean in brackets).\nReward diff.: (reward - {b}) / |{b}| x 100, \
         against {b} at the same density.\n",
        b = controller_label(&opts.baseline)
    )
}

/// The paper's Table 3 layout for one density (normally [`TABLE3_DENSITY`]): one row per
/// controller, each followed by the paper's row when `opts.with_paper`.
pub fn render_table3(summaries: &[Summary], density: f64, opts: &TableOptions) -> String {
    let rows = table_rows(summaries, &[density], opts);
    let mut out = format!("Table 3. Test results at {density} veh/s\n");
    if rows.is_empty() {
        out.push_str(&format!("(no results at {density} veh/s)\n"));
        return out;
    }
    let mut t = TextTable::new(&METRIC_HEADER, &METRIC_ALIGN);
    for r in &rows {
        t.row(row_cells(r, opts.with_paper));
    }
    out.push_str(&t.render());
    out.push_str(&footnote(opts));
    out
}

/// The paper's Table 4 layout: the rows of each density in `densities` (normally
/// [`TABLE4_DENSITIES`]) grouped under a density column, groups separated by rules.
pub fn render_table4(summaries: &[Summary], densities: &[f64], opts: &TableOptions) -> String {
    let list: Vec<String> = densities.iter().map(|d| d.to_string()).collect();
    let mut out = format!(
        "Table 4. Generalisation across traffic densities ({} veh/s)\n",
        list.join(", ")
    );
    let rows = table_rows(summaries, densities, opts);
    if rows.is_empty() {
        out.push_str("(no results at these densities)\n");
        return out;
    }
    let mut header = vec!["Density (veh/s)"];
    header.extend(METRIC_HEADER);
    let mut align = vec![Align::Left];
    align.extend(METRIC_ALIGN);
    let mut t = TextTable::new(&header, &align);
    let mut current: Option<f64> = None;
    for r in &rows {
        let first = current.is_none_or(|c| !same_density(c, r.density));
        if first && current.is_some() {
            t.rule();
        }
        current = Some(r.density);
        let mut cells = vec![if first {
            r.density.to_string()
        } else {
            String::new()
        }];
        cells.extend(row_cells(r, opts.with_paper));
        t.row(cells);
    }
    out.push_str(&t.render());
    out.push_str(&footnote(opts));
    out
}

/// A controller across training seeds: one row per [`SeedAggregate`], each metric the mean
/// ± 95% CI across seeds; the reward difference compares the across-seed mean reward with
/// `opts.baseline`'s summary at the same density (`n/a` when `summaries` has none).
pub fn render_seed_table(
    aggregates: &[SeedAggregate],
    summaries: &[Summary],
    opts: &TableOptions,
) -> String {
    let mut out = String::from("Across training seeds (mean ± 95% CI over seeds)\n");
    if aggregates.is_empty() {
        out.push_str("(no seed aggregates)\n");
        return out;
    }
    let mut t = TextTable::new(
        &[
            "Controller",
            "Density (veh/s)",
            "Seeds",
            "Collisions",
            "Avg speed (m/s)",
            "Lane changes (total)",
            "Reward (cost)",
            "Reward diff.",
        ],
        &[
            Align::Left,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
        ],
    );
    for a in aggregates {
        let diff = find_summary(summaries, &opts.baseline, a.density)
            .and_then(|b| finite(reward_difference_pct(a.reward.mean, b.reward.mean)))
            .map_or("n/a".to_string(), |d| format!("{d:.2}%"));
        t.row(vec![
            controller_label(&a.controller),
            a.density.to_string(),
            a.seeds.to_string(),
            format!("{}/{}", a.collisions, a.episodes),
            pm(a.avg_speed.mean, a.avg_speed.half_width, 2),
            pm(
                a.lane_changes_total.mean,
                a.lane_changes_total.half_width,
                1,
            ),
            pm(a.reward.mean, a.reward.half_width, 2),
            diff,
        ]);
    }
    out.push_str(&t.render());
    out
}

// ---------------------------------------------------------------------------------------------
// Compute time
// ---------------------------------------------------------------------------------------------

/// Per-decision compute time of one controller over all its episodes (every density).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ComputeRow {
    /// Controller name.
    pub controller: String,
    /// Statistics of its decision times.
    pub stats: DecisionTimeStats,
}

/// One [`ComputeRow`] per controller that recorded decision times, pooled over densities,
/// ordered PASAC, MPC, ACC, rule-based, then others in order of appearance.
pub fn compute_rows(results: &[EpisodeResult]) -> Vec<ComputeRow> {
    let mut names: Vec<&str> = Vec::new();
    for r in results {
        if !names.contains(&r.controller.as_str()) {
            names.push(&r.controller);
        }
    }
    names.sort_by_key(|n| controller_rank(n));
    names
        .into_iter()
        .filter_map(|name| {
            DecisionTimeStats::from_episodes(results.iter().filter(|r| r.controller == name)).map(
                |stats| ComputeRow {
                    controller: name.to_string(),
                    stats,
                },
            )
        })
        .collect()
}

/// The compute-time table: decisions, median, p99, mean and maximum wall time per decision.
pub fn render_compute_table(rows: &[ComputeRow]) -> String {
    let mut out = String::from("Compute time per control decision (wall clock, this machine)\n");
    if rows.is_empty() {
        out.push_str("(no decision times recorded)\n");
        return out;
    }
    let mut t = TextTable::new(
        &[
            "Controller",
            "Decisions",
            "Median (µs)",
            "p99 (µs)",
            "Mean (µs)",
            "Max (µs)",
        ],
        &[
            Align::Left,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
        ],
    );
    for r in rows {
        let s = &r.stats;
        t.row(vec![
            controller_label(&r.controller),
            s.decisions.to_string(),
            format!("{:.1}", s.median_us),
            format!("{:.1}", s.p99_us),
            format!("{:.1}", s.mean_us),
            format!("{:.1}", s.max_us),
        ]);
    }
    out.push_str(&t.render());
    out
}

/// The behaviour table: per controller and density, the pass rate over the initial leader, the
/// most lane changes in an episode, the shortest interval between two, RMS jerk and how often
/// the safe-speed cap changed the command.
pub fn render_behaviour_table(summaries: &[Summary]) -> String {
    let mut t = TextTable::new(
        &[
            "Density",
            "Controller",
            "Passed leader",
            "Max changes",
            "Min interval (s)",
            "Jerk RMS mean/max",
            "Cap steps",
        ],
        &[
            Align::Right,
            Align::Left,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
        ],
    );
    for s in summaries {
        let b = &s.behaviour;
        t.row(vec![
            format!("{:.2}", s.density),
            controller_label(&s.controller),
            format!("{:.0}% of {}", 100.0 * b.pass_rate, b.with_leader),
            b.max_lane_changes.to_string(),
            b.min_lane_change_interval_s
                .map_or("-".into(), |v| format!("{v:.1}")),
            format!("{:.2} / {:.2}", b.jerk_rms_mean, b.jerk_rms_max),
            format!("{:.2}%", 100.0 * b.cap_intervention_rate),
        ]);
    }
    t.render()
}

// ---------------------------------------------------------------------------------------------
// Long-run collision rate
// ---------------------------------------------------------------------------------------------

/// The collision rate of one controller at one density over many episodes (PASAC pooled over its
/// training seeds), with the Wilson 95% interval: a rate such as the paper's 0.2% needs hundreds
/// of episodes to mean anything.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CollisionRow {
    /// Controller name.
    pub controller: String,
    /// Traffic flow, veh/s.
    pub density: f64,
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
            .position(|c| c.controller == r.controller && same_density(c.density, r.density));
        let at = at.unwrap_or_else(|| {
            rows.push(CollisionRow {
                controller: r.controller.clone(),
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

/// The long-run collision table.
pub fn render_collision_table(rows: &[CollisionRow]) -> String {
    let mut t = TextTable::new(
        &[
            "Controller",
            "Density (veh/s)",
            "Episodes",
            "Collisions",
            "Rate (%)",
            "95% CI (Wilson, %)",
        ],
        &[
            Align::Left,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
        ],
    );
    for r in rows {
        t.row(vec![
            controller_label(&r.controller),
            format!("{:.2}", r.density),
            r.episodes.to_string(),
            r.collisions.to_string(),
            format!("{:.2}", r.rate_pct),
            format!("[{:.2}, {:.2}]", r.ci_low_pct, r.ci_high_pct),
        ]);
    }
    t.render()
}

// ---------------------------------------------------------------------------------------------
// CSV
// ---------------------------------------------------------------------------------------------

/// Write `rows` as CSV with a header row of the [`TableRow`] field names.
pub fn write_rows_csv(path: &Path, rows: &[TableRow]) -> Result<(), ReportError> {
    let csv_err = |source| ReportError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let mut w = csv::Writer::from_path(path).map_err(csv_err)?;
    for r in rows {
        w.serialize(r).map_err(csv_err)?;
    }
    if rows.is_empty() {
        // serialize() writes the header with the first record; write it ourselves when empty.
        w.write_record(TABLE_CSV_COLUMNS).map_err(csv_err)?;
    }
    w.flush().map_err(|source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The columns of `table3.csv` and `table4.csv`, in order (the fields of [`TableRow`]).
pub const TABLE_CSV_COLUMNS: [&str; 15] = [
    "density",
    "controller",
    "source",
    "episodes",
    "collisions",
    "collision_pct",
    "collision_pct_upper95",
    "avg_speed",
    "avg_speed_ci95",
    "lane_changes_total",
    "lane_changes_mean",
    "reward",
    "reward_ci95",
    "reward_diff_pct",
    "mean_steps",
];

/// Write `table3.csv`: the rows of [`render_table3`] at `density` (columns:
/// [`TABLE_CSV_COLUMNS`]).
pub fn write_table3_csv(
    path: &Path,
    summaries: &[Summary],
    density: f64,
    opts: &TableOptions,
) -> Result<(), ReportError> {
    write_rows_csv(path, &table_rows(summaries, &[density], opts))
}

/// Write `table4.csv`: the rows of [`render_table4`] at `densities` (columns:
/// [`TABLE_CSV_COLUMNS`]).
pub fn write_table4_csv(
    path: &Path,
    summaries: &[Summary],
    densities: &[f64],
    opts: &TableOptions,
) -> Result<(), ReportError> {
    write_rows_csv(path, &table_rows(summaries, densities, opts))
}

// ---------------------------------------------------------------------------------------------
// JSON
// ---------------------------------------------------------------------------------------------

/// How the results were produced.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Settings {
    /// Episode seeds (the same traffic for every controller).
    pub eval_seeds: Vec<u64>,
    /// Training seeds of the PASAC checkpoints evaluated.
    pub training_seeds: Vec<u64>,
    /// Test episodes per controller and density.
    pub episodes: usize,
    /// Traffic densities evaluated, veh/s.
    pub densities: Vec<f64>,
    /// Controllers evaluated.
    pub controllers: Vec<String>,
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
    pub checkpoints: Vec<String>,
    /// The environment evaluated (every reading of the paper; the density is per episode).
    #[serde(default)]
    pub env: Option<crate::env::EnvConfig>,
}

/// One episode without its trace and per-decision times (see [`EpisodeResult`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRow {
    /// Controller name.
    pub controller: String,
    /// Traffic flow, veh/s.
    pub density: f64,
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
}

impl From<&EpisodeResult> for EpisodeRow {
    fn from(e: &EpisodeResult) -> Self {
        Self {
            controller: e.controller.clone(),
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
    /// Build the file from the raw episodes: summaries, table rows (over
    /// `settings.densities`, or over the densities found in `results` if that is empty, with
    /// the default [`TableOptions`]), compute times and trace-free episode rows.
    pub fn new(
        settings: Settings,
        results: &[EpisodeResult],
        seed_aggregates: Vec<SeedAggregate>,
    ) -> Self {
        let summaries = summarize(results);
        let mut densities = settings.densities.clone();
        if densities.is_empty() {
            for s in &summaries {
                if !densities.iter().any(|&d| same_density(d, s.density)) {
                    densities.push(s.density);
                }
            }
        }
        let table_rows = table_rows(&summaries, &densities, &TableOptions::default());
        Self {
            schema_version: RESULTS_SCHEMA_VERSION,
            generator: format!("{} {}", env!("CARGO_PKG_NAME"), env!("CARGO_PKG_VERSION")),
            settings,
            summaries,
            table_rows,
            seed_aggregates,
            compute_time: compute_rows(results),
            episodes: results.iter().map(EpisodeRow::from).collect(),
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
                .map(|s| (s.controller.clone(), s.density, s.decision_time.take()))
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
    pub decision_time: Vec<(String, f64, Option<DecisionTimeStats>)>,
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
        let rows: Vec<TableRow> = csv::Reader::from_path(&path)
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
