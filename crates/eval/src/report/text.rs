//! The tables as aligned text.

use super::*;
use crate::reward::TermSums;

// ---------------------------------------------------------------------------------------------
// Aligned text
// ---------------------------------------------------------------------------------------------

#[derive(Clone, Copy)]
pub(super) enum Align {
    Left,
    Right,
}

pub(super) enum Line {
    Cells(Vec<String>),
    Rule,
}

/// A plain-text table with columns padded to their widest cell (counted in chars).
pub(super) struct TextTable {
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

pub(super) fn pm(mean: f64, hw: Option<f64>, digits: usize) -> String {
    match hw {
        Some(h) => format!("{mean:.digits$} ± {h:.digits$}"),
        None => format!("{mean:.digits$}"),
    }
}

/// `0.2` → `0.2%`, `0` → `0%`: the paper's way of printing its collision rates.
pub(super) fn paper_pct(x: f64) -> String {
    let s = format!("{x:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    format!("{s}%")
}

pub(super) fn row_cells(r: &TableRow, with_paper: bool) -> Vec<String> {
    let label = r.controller.label();
    let label = match (r.source, with_paper) {
        (RowSource::Paper, _) => format!("{label} (paper)"),
        (RowSource::Ours, true) => format!("{label} (ours)"),
        (RowSource::Ours, false) => label.to_string(),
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
    let seeds = if r.interval == Some(IntervalUnit::TrainingSeeds) {
        "*"
    } else {
        ""
    };
    let paired = match r.paired_diff {
        Some(m) => format!("{}{seeds}", pm(m, r.paired_diff_ci95, 2)),
        None => String::new(),
    };
    vec![
        label,
        collision,
        format!("{}{seeds}", pm(r.avg_speed, r.avg_speed_ci95, 2)),
        lane_changes,
        format!("{}{seeds}", pm(r.reward, r.reward_ci95, 2)),
        diff,
        paired,
    ]
}

pub(super) const METRIC_HEADER: [&str; 7] = [
    "Controller",
    "Collision",
    "Avg speed (m/s)",
    "Lane changes (total)",
    "Reward (cost)",
    "Reward diff.",
    "Paired diff.",
];

pub(super) const METRIC_ALIGN: [Align; 7] = [
    Align::Left,
    Align::Right,
    Align::Right,
    Align::Right,
    Align::Right,
    Align::Right,
    Align::Right,
];

pub(super) fn footnote(opts: &TableOptions) -> String {
    format!(
        "± : 95% confidence interval (Student t) over episodes; * over training seeds (each \
         seed's mean one sample: the seeds share the traffic, so their episodes are not \
         independent). Lane changes: total over the episodes (per-episode mean in brackets).\n\
         Reward diff.: (reward - {b}) / |{b}| x 100, against {b} at the same density. Paired \
         diff.: mean of (reward - {b}'s reward on the same traffic seed).\n",
        b = opts.baseline.label()
    )
}

/// The paper's Table 3 layout for one density (normally [`TABLE3_DENSITY`]): one row per
/// controller, each followed by the paper's row when `opts.with_paper`.
pub fn render_table3(summaries: &[Summary], density: Density, opts: &TableOptions) -> String {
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
pub fn render_table4(summaries: &[Summary], densities: &[Density], opts: &TableOptions) -> String {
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
    let mut current: Option<Density> = None;
    for r in &rows {
        let first = current != Some(r.density);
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
        let diff = find_summary(summaries, opts.baseline, a.density)
            .and_then(|b| finite(reward_difference_pct(a.reward.mean, b.reward.mean)))
            .map_or("n/a".to_string(), |d| format!("{d:.2}%"));
        t.row(vec![
            a.controller.label().to_string(),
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
            r.controller.label().to_string(),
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
            s.controller.label().to_string(),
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
            r.controller.label().to_string(),
            format!("{:.2}", r.density),
            r.episodes.to_string(),
            r.collisions.to_string(),
            format!("{:.2}", r.rate_pct),
            format!("[{:.2}, {:.2}]", r.ci_low_pct, r.ci_high_pct),
        ]);
    }
    t.render()
}

/// The mean episode reward by term for every controller row and density (PASAC rows pooled over
/// their training seeds), with each row's gap to the MPC in its total: the table that says which
/// term a gap comes from.
pub fn render_terms_table(results: &[EpisodeResult]) -> String {
    let mut keys: Vec<(Density, ControllerId)> =
        results.iter().map(|r| (r.density, r.controller)).collect();
    keys.sort();
    keys.dedup();
    let mean = |d: Density, c: ControllerId| {
        TermSums::mean(
            results
                .iter()
                .filter(|r| r.density == d && r.controller == c)
                .map(|r| &r.terms),
        )
    };
    let mut t = TextTable::new(
        &[
            "Density (veh/s)",
            "Controller",
            "Leader gap",
            "Follower gap",
            "Speed",
            "Jerk",
            "Lane change",
            "Collision",
            "Total",
            "Total - MPC",
        ],
        &[
            Align::Right,
            Align::Left,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
        ],
    );
    for &(d, c) in &keys {
        let m = mean(d, c);
        let mpc = keys
            .contains(&(d, super::MPC_CONTROLLER))
            .then(|| mean(d, super::MPC_CONTROLLER).total());
        let mut row = vec![format!("{:.2}", d), c.label()];
        row.extend(m.values().iter().map(|v| format!("{v:.2}")));
        row.push(format!("{:.2}", m.total()));
        row.push(mpc.map_or("-".into(), |x| format!("{:+.2}", m.total() - x)));
        t.row(row);
    }
    t.render()
}
