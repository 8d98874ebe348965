//! The paper's Figures 3-6 as PNG files (plotters, bitmap backend).
//!
//! * [`plot_training_curve`] (Fig. 3): episode reward against environment step for one or
//!   more training seeds, a smoothed mean, and the MPC mean episode cost as a dashed line.
//! * [`plot_speed`] (Fig. 4): ego speed over time with each lane change marked by a dashed
//!   vertical line.
//! * [`plot_accel_jerk`] (Fig. 5): acceleration and jerk, two panels.
//! * [`plot_gap_and_lateral`] (Fig. 6): distance to the leader with the `d_safe` line, and
//!   lateral position with the lane boundaries, two panels.
//!
//! Text is drawn with DejaVu Sans, embedded in the crate (`assets/DejaVuSans.ttf`, license in
//! `assets/DejaVuSans-LICENSE.txt`) and registered with plotters as `sans-serif` on first use,
//! so the figures need no system fonts. Colours follow the paper where it names them: PASAC
//! deep blue with green lane-change marks, MPC red with yellow (amber) marks; a trace is given
//! these by its name (containing `pasac` or `mpc`/`tlacc`, any case), others get a palette
//! colour by position.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::register_font;

use crate::record::{StepRecord, TrainLogRow};

/// The embedded font (DejaVu Sans).
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// The family name the embedded font is registered under.
const FONT: &str = "sans-serif";

/// Size of the one-panel figures (Figs. 3 and 4), pixels.
pub const SINGLE_PANEL_SIZE: (u32, u32) = (1000, 600);
/// Size of the two-panel figures (Figs. 5 and 6), pixels.
pub const TWO_PANEL_SIZE: (u32, u32) = (1000, 900);

/// Why a figure could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// The input had nothing to draw (no rows, no traces, or no finite values).
    #[error("nothing to plot: {0}")]
    NoData(String),
    /// The embedded font could not be registered.
    #[error("cannot load the embedded font: {0}")]
    Font(String),
    /// plotters failed while drawing or writing the file.
    #[error("cannot draw {}: {message}", path.display())]
    Draw {
        /// The output file.
        path: PathBuf,
        /// plotters' error message.
        message: String,
    },
}

/// One training run (one seed) for [`plot_training_curve`].
#[derive(Debug, Clone, Copy)]
pub struct TrainingRun<'a> {
    /// Legend label, e.g. `seed 1`.
    pub label: &'a str,
    /// Its training log, in step order.
    pub rows: &'a [TrainLogRow],
}

/// One controller's episode trace for Figs. 4-6.
#[derive(Debug, Clone, Copy)]
pub struct NamedTrace<'a> {
    /// Legend label, e.g. `PASAC` or `MPC`.
    pub name: &'a str,
    /// The per-step records, in time order.
    pub steps: &'a [StepRecord],
}

/// Reference lines of Fig. 6.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fig6Options {
    /// Safe following distance drawn on the gap panel, m (the paper's 25 m).
    pub d_safe: f64,
    /// Lane width, m (lane boundaries are drawn at `k * lane_width`, `k = 0..=lanes`).
    pub lane_width: f64,
    /// Number of lanes.
    pub lanes: usize,
}

impl Default for Fig6Options {
    /// 25 m, and the two 3.2 m lanes of the default road.
    fn default() -> Self {
        Self {
            d_safe: 25.0,
            lane_width: 3.2,
            lanes: 2,
        }
    }
}

/// Registers the bundled DejaVu Sans as plotters' `sans-serif` (once per process); the figures
/// here call it, and so must other plotters code in the same program that draws text.
pub fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            register_font(FONT, FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "DejaVuSans.ttf is not a valid font".to_string())
        })
        .clone()
        .map_err(PlotError::Font)
}

// ---------------------------------------------------------------------------------------------
// Colours
// ---------------------------------------------------------------------------------------------

const PASAC_LINE: RGBColor = RGBColor(0, 40, 160);
const PASAC_MARK: RGBColor = RGBColor(0, 160, 60);
const MPC_LINE: RGBColor = RGBColor(210, 30, 30);
const MPC_MARK: RGBColor = RGBColor(230, 170, 0);
const PALETTE: [(RGBColor, RGBColor); 4] = [
    (RGBColor(120, 60, 170), RGBColor(200, 120, 230)),
    (RGBColor(0, 130, 130), RGBColor(90, 200, 200)),
    (RGBColor(150, 90, 30), RGBColor(220, 150, 80)),
    (RGBColor(80, 80, 80), RGBColor(160, 160, 160)),
];

/// (line, lane-change mark) colours of a trace: by name for PASAC and MPC, else by position.
fn trace_colors(name: &str, index: usize) -> (RGBColor, RGBColor) {
    let lower = name.to_lowercase();
    if lower.contains("pasac") {
        (PASAC_LINE, PASAC_MARK)
    } else if lower.contains("mpc") || lower.contains("tlacc") {
        (MPC_LINE, MPC_MARK)
    } else {
        PALETTE[index % PALETTE.len()]
    }
}

// ---------------------------------------------------------------------------------------------
// A generic panel
// ---------------------------------------------------------------------------------------------

struct Series {
    label: Option<String>,
    style: ShapeStyle,
    dashed: bool,
    points: Vec<(f64, f64)>,
}

struct VMark {
    x: f64,
    style: ShapeStyle,
    /// Legend label (give it to one mark of a kind only).
    label: Option<String>,
}

struct Panel {
    title: String,
    x_desc: String,
    y_desc: String,
    series: Vec<Series>,
    /// Horizontal reference lines, drawn dashed across the whole x range.
    hlines: Vec<Series>,
    vmarks: Vec<VMark>,
    /// y range override (otherwise the data's range with 5% padding).
    y_range: Option<(f64, f64)>,
    /// Label the x axis in thousands (`150k`), for step axes.
    x_thousands: bool,
}

fn finite_points(points: impl IntoIterator<Item = (f64, f64)>) -> Vec<(f64, f64)> {
    points
        .into_iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect()
}

/// `(min, max)` of the values, padded by 5% (or by 1 when all are equal); `None` if empty.
fn padded_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return None;
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 1.0 };
    Some((lo - pad, hi + pad))
}

/// Decimal places for axis labels spanning `span`.
fn tick_digits(span: f64) -> usize {
    if span >= 50.0 {
        0
    } else if span >= 5.0 {
        1
    } else if span >= 0.5 {
        2
    } else {
        3
    }
}

fn legend_path<DB: DrawingBackend>(
    style: ShapeStyle,
    dashed: bool,
) -> impl Fn((i32, i32)) -> DynElement<'static, DB, (i32, i32)> {
    move |(x, y)| {
        if dashed {
            DashedPathElement::new(vec![(x, y), (x + 24, y)], 5, 3, style).into_dyn()
        } else {
            PathElement::new(vec![(x, y), (x + 24, y)], style).into_dyn()
        }
    }
}

fn draw_panel(area: &DrawingArea<BitMapBackend<'_>, Shift>, panel: &Panel) -> Result<(), String> {
    let xs = || {
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
    };
    // Time and step axes span exactly the data (no padding) unless it is a single instant.
    let (x_min, x_max) = xs().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    });
    let (x0, x1) = if x_max > x_min {
        (x_min, x_max)
    } else {
        padded_range(xs()).ok_or("no finite data")?
    };
    let (y0, y1) = match panel.y_range {
        Some(r) => r,
        None => padded_range(
            panel
                .series
                .iter()
                .chain(&panel.hlines)
                .flat_map(|s| s.points.iter().map(|p| p.1)),
        )
        .ok_or("no finite data")?,
    };
    let (dx, dy) = (tick_digits(x1 - x0), tick_digits(y1 - y0));
    let thousands = panel.x_thousands;
    let fx = move |v: &f64| {
        if thousands {
            format!("{:.0}k", v / 1000.0)
        } else {
            format!("{v:.dx$}")
        }
    };
    let fy = move |v: &f64| format!("{v:.dy$}");

    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 22))
        .margin(12)
        .margin_right(30)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(panel.x_desc.as_str())
        .y_desc(panel.y_desc.as_str())
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(|e| e.to_string())?;

    let mut labelled = false;
    let mut draw = |s: &Series, points: Vec<(f64, f64)>| -> Result<(), String> {
        let anno = if s.dashed {
            chart.draw_series(DashedLineSeries::new(points, 8, 5, s.style))
        } else {
            chart.draw_series(LineSeries::new(points, s.style))
        }
        .map_err(|e| e.to_string())?;
        if let Some(label) = &s.label {
            anno.label(label.as_str())
                .legend(legend_path(s.style, s.dashed));
            labelled = true;
        }
        Ok(())
    };
    for h in &panel.hlines {
        if let Some(&(_, y)) = h.points.first() {
            draw(h, vec![(x0, y), (x1, y)])?;
        }
    }
    for m in &panel.vmarks {
        let mark = Series {
            label: m.label.clone(),
            style: m.style,
            dashed: true,
            points: vec![],
        };
        draw(&mark, vec![(m.x, y0), (m.x, y1)])?;
    }
    for s in &panel.series {
        draw(s, s.points.clone())?;
    }
    if labelled {
        chart
            .configure_series_labels()
            .position(legend_corner(panel, (x0, x1), (y0, y1)))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.5))
            .label_font((FONT, 15))
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// The corner of the plot whose region (the outer 40% of x and 35% of y) holds the fewest
/// data points, so that the legend hides as little as possible; upper right on ties.
fn legend_corner(panel: &Panel, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> SeriesLabelPosition {
    let (xl, xr) = (x0 + 0.4 * (x1 - x0), x1 - 0.4 * (x1 - x0));
    let (yb, yt) = (y0 + 0.35 * (y1 - y0), y1 - 0.35 * (y1 - y0));
    let mut counts = [0usize; 4]; // upper right, upper left, lower right, lower left
    for &(x, y) in panel.series.iter().flat_map(|s| &s.points) {
        let (right, left, top, bottom) = (x >= xr, x <= xl, y >= yt, y <= yb);
        counts[0] += usize::from(right && top);
        counts[1] += usize::from(left && top);
        counts[2] += usize::from(right && bottom);
        counts[3] += usize::from(left && bottom);
    }
    let best = (0..4).min_by_key(|&i| counts[i]).unwrap_or(0);
    [
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::LowerRight,
        SeriesLabelPosition::LowerLeft,
    ][best]
        .clone()
}

fn draw_err(path: &Path) -> impl Fn(String) -> PlotError + '_ {
    move |message| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    }
}

/// Draw `panels` stacked vertically into a PNG at `path`.
fn render(path: &Path, size: (u32, u32), panels: &[Panel]) -> Result<(), PlotError> {
    for p in panels {
        if p.series.iter().all(|s| s.points.is_empty()) {
            return Err(PlotError::NoData(format!(
                "no finite values for the panel \"{}\"",
                p.title
            )));
        }
    }
    ensure_font()?;
    let err = draw_err(path);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let areas = root.split_evenly((panels.len(), 1));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel).map_err(&err)?;
    }
    root.present().map_err(|e| err(e.to_string()))
}

// ---------------------------------------------------------------------------------------------
// Fig. 3
// ---------------------------------------------------------------------------------------------

/// Trailing moving average: element `i` is the mean of `values[i+1-window ..= i]` (fewer at the
/// start). A `window` of 0 or 1 returns the values unchanged.
fn moving_average(values: &[f64], window: usize) -> Vec<f64> {
    let w = window.max(1);
    let mut out = Vec::with_capacity(values.len());
    let mut sum = 0.0;
    for (i, v) in values.iter().enumerate() {
        sum += v;
        if i >= w {
            sum -= values[i - w];
        }
        out.push(sum / (i + 1).min(w) as f64);
    }
    out
}

/// Linear interpolation of the polyline `(xs, ys)` (xs non-decreasing) at `x`; `None` outside.
fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> Option<f64> {
    let n = xs.len().min(ys.len());
    if n == 0 || x < xs[0] || x > xs[n - 1] {
        return None;
    }
    let i = xs[..n].partition_point(|&v| v < x);
    if i == 0 {
        return Some(ys[0]);
    }
    let (xa, xb, ya, yb) = (xs[i - 1], xs[i], ys[i - 1], ys[i]);
    Some(if xb > xa {
        ya + (yb - ya) * (x - xa) / (xb - xa)
    } else {
        yb
    })
}

/// Mean across runs of their curves `(xs, ys)` on `points` evenly spaced x in the range all runs
/// cover.
fn mean_curve(curves: &[(Vec<f64>, Vec<f64>)], points: usize) -> Vec<(f64, f64)> {
    let lo = curves
        .iter()
        .filter_map(|(x, _)| x.first().copied())
        .fold(f64::NEG_INFINITY, f64::max);
    let hi = curves
        .iter()
        .filter_map(|(x, _)| x.last().copied())
        .fold(f64::INFINITY, f64::min);
    if curves.is_empty() || hi <= lo || points < 2 {
        return vec![];
    }
    (0..points)
        .filter_map(|k| {
            let x = lo + (hi - lo) * k as f64 / (points - 1) as f64;
            let ys: Option<Vec<f64>> = curves
                .iter()
                .map(|(xs, ys)| interpolate(xs, ys, x))
                .collect();
            ys.map(|ys| (x, ys.iter().sum::<f64>() / ys.len() as f64))
        })
        .collect()
}

/// Fig. 3: the PASAC training curve.
///
/// For each run: its raw episode rewards (thin, faint) and their trailing moving average over
/// `smoothing_window` episodes (labelled with the run's label). With two or more runs, their
/// mean (the smoothed curves interpolated onto 200 common steps within the range every run
/// covers) is drawn thick in black. `mpc_mean_cost`, when given, is drawn as a dashed red
/// horizontal line (the paper's MPC mean episode cost). The y axis spans the 1st-99th
/// percentile of the raw rewards together with the smoothed curves and the MPC line, so a few
/// collision episodes (about -200) do not flatten the curves; points beyond are clipped.
pub fn plot_training_curve(
    path: &Path,
    runs: &[TrainingRun<'_>],
    mpc_mean_cost: Option<f64>,
    smoothing_window: usize,
) -> Result<(), PlotError> {
    let runs: Vec<&TrainingRun<'_>> = runs.iter().filter(|r| !r.rows.is_empty()).collect();
    if runs.is_empty() {
        return Err(PlotError::NoData("no training log rows".into()));
    }
    let mut series = Vec::new();
    let mut smoothed_curves = Vec::new();
    let mut raw_all = Vec::new();
    for (i, run) in runs.iter().enumerate() {
        let (line, _) = PALETTE[i % PALETTE.len()];
        let line = if runs.len() == 1 { PASAC_LINE } else { line };
        let raw = finite_points(run.rows.iter().map(|r| (r.step as f64, r.episode_reward)));
        if raw.is_empty() {
            continue;
        }
        raw_all.extend(raw.iter().map(|p| p.1));
        let xs: Vec<f64> = raw.iter().map(|p| p.0).collect();
        let ys = moving_average(
            &raw.iter().map(|p| p.1).collect::<Vec<_>>(),
            smoothing_window,
        );
        series.push(Series {
            label: None,
            style: line.mix(0.25).stroke_width(1),
            dashed: false,
            points: raw,
        });
        let label = if smoothing_window > 1 {
            format!("{} ({}-episode mean)", run.label, smoothing_window)
        } else {
            run.label.to_string()
        };
        series.push(Series {
            label: Some(label),
            style: line.stroke_width(2),
            dashed: false,
            points: xs.iter().copied().zip(ys.iter().copied()).collect(),
        });
        smoothed_curves.push((xs, ys));
    }
    if raw_all.is_empty() {
        return Err(PlotError::NoData("no finite episode rewards".into()));
    }
    if smoothed_curves.len() > 1 {
        let mean = mean_curve(&smoothed_curves, 200);
        if !mean.is_empty() {
            series.push(Series {
                label: Some(format!("mean of {} seeds", smoothed_curves.len())),
                style: BLACK.stroke_width(3),
                dashed: false,
                points: mean,
            });
        }
    }
    let mut hlines = Vec::new();
    if let Some(c) = mpc_mean_cost.filter(|c| c.is_finite()) {
        hlines.push(Series {
            label: Some(format!("MPC mean episode cost ({c:.2})")),
            style: MPC_LINE.stroke_width(2),
            dashed: true,
            points: vec![(0.0, c)],
        });
    }
    raw_all.sort_by(|a, b| a.total_cmp(b));
    let p01 = crate::metrics::quantile_sorted(&raw_all, 0.01).unwrap_or(0.0);
    let p99 = crate::metrics::quantile_sorted(&raw_all, 0.99).unwrap_or(0.0);
    let y_range = padded_range(
        [p01, p99]
            .into_iter()
            .chain(
                smoothed_curves
                    .iter()
                    .flat_map(|(_, ys)| ys.iter().copied()),
            )
            .chain(hlines.iter().map(|h| h.points[0].1)),
    );
    let panel = Panel {
        title: "PASAC training: episode reward vs MPC cost".into(),
        x_desc: "environment step".into(),
        y_desc: "episode reward (cost)".into(),
        series,
        hlines,
        vmarks: vec![],
        y_range,
        x_thousands: true,
    };
    render(path, SINGLE_PANEL_SIZE, &[panel])
}

// ---------------------------------------------------------------------------------------------
// Figs. 4-6
// ---------------------------------------------------------------------------------------------

fn check_traces(traces: &[NamedTrace<'_>]) -> Result<(), PlotError> {
    if traces.iter().all(|t| t.steps.is_empty()) {
        return Err(PlotError::NoData("no trace steps".into()));
    }
    Ok(())
}

/// One line per trace of `value` against time.
fn trace_series(traces: &[NamedTrace<'_>], value: fn(&StepRecord) -> f64) -> Vec<Series> {
    traces
        .iter()
        .enumerate()
        .filter(|(_, t)| !t.steps.is_empty())
        .map(|(i, t)| Series {
            label: Some(t.name.to_string()),
            style: trace_colors(t.name, i).0.stroke_width(2),
            dashed: false,
            points: finite_points(t.steps.iter().map(|s| (s.t, value(s)))),
        })
        .collect()
}

/// A dashed vertical mark at every lane change, in the trace's mark colour, labelled once.
fn lane_change_marks(traces: &[NamedTrace<'_>]) -> Vec<VMark> {
    let mut marks = Vec::new();
    for (i, t) in traces.iter().enumerate() {
        let color = trace_colors(t.name, i).1;
        let mut first = true;
        for s in t.steps.iter().filter(|s| s.lane_change && s.t.is_finite()) {
            marks.push(VMark {
                x: s.t,
                style: color.stroke_width(2),
                label: first.then(|| format!("{} lane change", t.name)),
            });
            first = false;
        }
    }
    marks
}

fn time_panel(
    title: &str,
    y_desc: &str,
    traces: &[NamedTrace<'_>],
    value: fn(&StepRecord) -> f64,
) -> Panel {
    Panel {
        title: title.into(),
        x_desc: "time (s)".into(),
        y_desc: y_desc.into(),
        series: trace_series(traces, value),
        hlines: vec![],
        vmarks: vec![],
        y_range: None,
        x_thousands: false,
    }
}

/// Fig. 4: ego speed over time for each trace (the paper's typical scenario, PASAC and MPC),
/// each lane change marked by a dashed vertical line.
pub fn plot_speed(path: &Path, traces: &[NamedTrace<'_>]) -> Result<(), PlotError> {
    check_traces(traces)?;
    let mut panel = time_panel("Speed of the ego vehicle", "speed (m/s)", traces, |s| {
        s.speed
    });
    panel.vmarks = lane_change_marks(traces);
    render(path, SINGLE_PANEL_SIZE, &[panel])
}

/// Fig. 5: acceleration (top) and jerk (bottom) over time for each trace.
pub fn plot_accel_jerk(path: &Path, traces: &[NamedTrace<'_>]) -> Result<(), PlotError> {
    check_traces(traces)?;
    let accel = time_panel("Acceleration", "acceleration (m/s²)", traces, |s| s.accel);
    let jerk = time_panel("Jerk", "jerk (m/s³)", traces, |s| s.jerk);
    render(path, TWO_PANEL_SIZE, &[accel, jerk])
}

/// Fig. 6: distance to the leader with the `d_safe` line (top) and lateral position with the
/// lane boundaries as dashed lines (bottom), for each trace.
pub fn plot_gap_and_lateral(
    path: &Path,
    traces: &[NamedTrace<'_>],
    opts: &Fig6Options,
) -> Result<(), PlotError> {
    check_traces(traces)?;
    let mut gap = time_panel("Distance to the leader", "gap (m)", traces, |s| {
        s.gap_leader
    });
    gap.hlines.push(Series {
        label: Some(format!("d_safe = {} m", opts.d_safe)),
        style: BLACK.stroke_width(2),
        dashed: true,
        points: vec![(0.0, opts.d_safe)],
    });
    let mut lateral = time_panel("Lateral position", "lateral position (m)", traces, |s| {
        s.lateral
    });
    for k in 0..=opts.lanes {
        lateral.hlines.push(Series {
            label: (k == 0).then(|| "lane boundary".to_string()),
            style: BLACK.mix(0.7).stroke_width(1),
            dashed: true,
            points: vec![(0.0, k as f64 * opts.lane_width)],
        });
    }
    render(path, TWO_PANEL_SIZE, &[gap, lateral])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh directory for one test (removed by the test when it passes).
    fn tmp_dir(test: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "lanechange-eval-plots-{}-{test}",
            std::process::id()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn assert_png(path: &Path) {
        let bytes = std::fs::read(path).unwrap();
        assert!(
            bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
            "{} is not a PNG",
            path.display()
        );
        assert!(
            bytes.len() > 10_000,
            "{} is only {} bytes",
            path.display(),
            bytes.len()
        );
    }

    /// A synthetic 70 s trace: speed oscillating around 14 m/s, one lane change at `t_change`.
    fn trace(t_change: f64, phase: f64) -> Vec<StepRecord> {
        let mut lane = 0;
        let mut gap = 60.0;
        (0..700)
            .map(|i| {
                let t = i as f64 * 0.1;
                let change = (t - t_change).abs() < 1e-9;
                if change {
                    lane = 1;
                    gap = 80.0;
                }
                gap -= 0.05;
                StepRecord {
                    t,
                    x: 14.0 * t,
                    lane,
                    lateral: (lane as f64 + 0.5) * 3.2,
                    speed: 14.0 + 0.5 * (0.2 * t + phase).sin(),
                    accel: 0.1 * (0.2 * t + phase).cos(),
                    jerk: -0.02 * (0.2 * t + phase).sin(),
                    gap_leader: gap,
                    reward: -0.04,
                    lane_change: change,
                }
            })
            .collect()
    }

    fn log(seed: u64) -> Vec<TrainLogRow> {
        (0..300)
            .map(|e| {
                let step = (e + 1) * 1_000;
                let x = step as f64 / 300_000.0;
                let noise = ((e * 7 + seed * 13) % 11) as f64 - 5.0;
                TrainLogRow {
                    step,
                    episode: e,
                    episode_reward: -80.0 + 50.0 * (1.0 - (-6.0 * x).exp()) + noise
                        - if e % 97 == 0 { 150.0 } else { 0.0 },
                    episode_steps: 700,
                    q_loss: 0.0,
                    v_loss: 0.0,
                    policy_loss: 0.0,
                    entropy: 0.0,
                    q_mean: 0.0,
                    collided: e % 97 == 0,
                    ..TrainLogRow::default()
                }
            })
            .collect()
    }

    #[test]
    fn draws_all_figures() {
        let dir = tmp_dir("all");
        let (l1, l2, l3) = (log(1), log(2), log(3));
        let runs = [
            TrainingRun {
                label: "seed 1",
                rows: &l1,
            },
            TrainingRun {
                label: "seed 2",
                rows: &l2,
            },
            TrainingRun {
                label: "seed 3",
                rows: &l3,
            },
        ];
        let fig3 = dir.join("fig3_training.png");
        plot_training_curve(&fig3, &runs, Some(-38.46), 20).unwrap();
        assert_png(&fig3);
        let fig3b = dir.join("fig3_single.png");
        plot_training_curve(&fig3b, &runs[..1], None, 1).unwrap();
        assert_png(&fig3b);

        let (p, m) = (trace(51.0, 0.0), trace(22.0, 1.0));
        let traces = [
            NamedTrace {
                name: "PASAC",
                steps: &p,
            },
            NamedTrace {
                name: "MPC",
                steps: &m,
            },
        ];
        let fig4 = dir.join("fig4_speed.png");
        plot_speed(&fig4, &traces).unwrap();
        assert_png(&fig4);
        let fig5 = dir.join("fig5_accel_jerk.png");
        plot_accel_jerk(&fig5, &traces).unwrap();
        assert_png(&fig5);
        let fig6 = dir.join("fig6_gap_lateral.png");
        plot_gap_and_lateral(&fig6, &traces, &Fig6Options::default()).unwrap();
        assert_png(&fig6);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn typed_errors() {
        let dir = tmp_dir("errors");
        let err = plot_training_curve(&dir.join("x.png"), &[], None, 10).unwrap_err();
        assert!(matches!(err, PlotError::NoData(_)));
        let err = plot_speed(
            &dir.join("x.png"),
            &[NamedTrace {
                name: "PASAC",
                steps: &[],
            }],
        )
        .unwrap_err();
        assert!(matches!(err, PlotError::NoData(_)));
        // A constant or NaN-only trace: drawable / not drawable, but no panic.
        let flat: Vec<StepRecord> = trace(5.0, 0.0)
            .into_iter()
            .map(|s| StepRecord {
                accel: 0.0,
                jerk: f64::NAN,
                ..s
            })
            .collect();
        let err = plot_accel_jerk(
            &dir.join("flat.png"),
            &[NamedTrace {
                name: "x",
                steps: &flat,
            }],
        )
        .unwrap_err();
        assert_eq!(
            err,
            PlotError::NoData("no finite values for the panel \"Jerk\"".into())
        );
        let flat: Vec<StepRecord> = flat
            .into_iter()
            .map(|s| StepRecord { jerk: 0.0, ..s })
            .collect();
        plot_accel_jerk(
            &dir.join("flat.png"),
            &[NamedTrace {
                name: "x",
                steps: &flat,
            }],
        )
        .unwrap();
        assert_png(&dir.join("flat.png"));
        // A missing directory: the write fails with the path in the message.
        let p = trace(5.0, 0.0);
        let bad = Path::new("/nonexistent-dir/fig.png");
        let err = plot_speed(
            bad,
            &[NamedTrace {
                name: "PASAC",
                steps: &p,
            }],
        )
        .unwrap_err();
        assert!(
            err.to_string().contains("/nonexistent-dir/fig.png"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn smoothing_by_hand() {
        assert_eq!(
            moving_average(&[1.0, 2.0, 3.0, 4.0, 5.0], 2),
            [1.0, 1.5, 2.5, 3.5, 4.5]
        );
        assert_eq!(
            moving_average(&[1.0, 2.0, 3.0, 4.0], 3),
            [1.0, 1.5, 2.0, 3.0]
        );
        assert_eq!(moving_average(&[1.0, 5.0], 0), [1.0, 5.0]);
        let (xs, ys) = ([0.0, 10.0, 20.0], [0.0, 10.0, 0.0]);
        assert_eq!(interpolate(&xs, &ys, 5.0), Some(5.0));
        assert_eq!(interpolate(&xs, &ys, 15.0), Some(5.0));
        assert_eq!(interpolate(&xs, &ys, 0.0), Some(0.0));
        assert_eq!(interpolate(&xs, &ys, 20.0), Some(0.0));
        assert_eq!(interpolate(&xs, &ys, 21.0), None);
        // Curves on [0, 10] and [5, 15]: mean on the common [5, 10].
        let curves = vec![
            (vec![0.0, 10.0], vec![0.0, 10.0]),
            (vec![5.0, 15.0], vec![0.0, 0.0]),
        ];
        let m = mean_curve(&curves, 6);
        assert_eq!(m.len(), 6);
        assert_eq!(m[0], (5.0, 2.5));
        assert_eq!(m[5], (10.0, 5.0));
        assert!(mean_curve(&[], 10).is_empty());
    }

    #[test]
    fn legend_avoids_data() {
        let panel = |points: Vec<(f64, f64)>| Panel {
            title: String::new(),
            x_desc: String::new(),
            y_desc: String::new(),
            series: vec![Series {
                label: None,
                style: BLACK.into(),
                dashed: false,
                points,
            }],
            hlines: vec![],
            vmarks: vec![],
            y_range: None,
            x_thousands: false,
        };
        let corner = |p: &Panel| legend_corner(p, (0.0, 10.0), (0.0, 10.0));
        // A rising line fills the upper right and lower left: upper left wins.
        let rising = panel((0..=10).map(|i| (i as f64, i as f64)).collect());
        assert_eq!(corner(&rising), SeriesLabelPosition::UpperLeft);
        // A falling line: upper right is free.
        let falling = panel((0..=10).map(|i| (i as f64, 10.0 - i as f64)).collect());
        assert_eq!(corner(&falling), SeriesLabelPosition::UpperRight);
        // High everywhere: a lower corner.
        let high = panel((0..=10).map(|i| (i as f64, 9.0)).collect());
        assert_eq!(corner(&high), SeriesLabelPosition::LowerRight);
    }

    #[test]
    fn colors_by_name() {
        assert_eq!(trace_colors("PASAC", 3), (PASAC_LINE, PASAC_MARK));
        assert_eq!(trace_colors("MPC", 0), (MPC_LINE, MPC_MARK));
        assert_eq!(trace_colors("tlacc", 0), (MPC_LINE, MPC_MARK));
        assert_eq!(trace_colors("acc", 1), PALETTE[1]);
        assert_eq!(padded_range([1.0, 1.0]), Some((0.0, 2.0)));
        assert_eq!(padded_range([0.0, 10.0, f64::NAN]), Some((-0.5, 10.5)));
        assert_eq!(padded_range([f64::NAN]), None);
    }
}
