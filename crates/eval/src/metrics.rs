//! Metrics of the paper's Tables 3-4, computed from [`EpisodeResult`]s.
//!
//! * [`Summary`]: one controller at one traffic density: collision count and rate (with a
//!   Wilson 95% interval), mean average speed and mean episode reward with Student-t 95%
//!   confidence intervals, lane changes (the total over the episodes, as the paper's table
//!   reports them, and the mean per episode), mean steps and decision-time statistics.
//! * [`reward_difference_pct`]: the paper's "Reward (Cost) Difference" column.
//! * [`SeedAggregate`]: mean and 95% CI across several training seeds' summaries; a
//!   [`Summary`] of episodes from several checkpoints carries the same over its training seeds
//!   ([`SeedSpread`]), the unit of replication of a learned controller.
//! * [`paired_differences`]: reward differences against a baseline on the same traffic seeds.
//! * [`DecisionTimeStats`]: median and p99 of the per-decision wall time.
//! * [`t_quantile`], [`t_cdf`]: the Student t distribution used for the intervals (statrs).

use std::cmp::Ordering;

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

use crate::keys::{ControllerId, Density};
use crate::record::EpisodeResult;

/// Why a metric could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// No episodes (or no summaries) were given.
    #[error("no {0} to summarise")]
    Empty(&'static str),
    /// The inputs mix controllers or densities that must be summarised separately.
    #[error(
        "cannot summarise `{found_controller}` at {found_density} veh/s together with \
         `{expected_controller}` at {expected_density} veh/s"
    )]
    Mixed {
        /// Controller of the first input.
        expected_controller: ControllerId,
        /// Density of the first input, veh/s.
        expected_density: Density,
        /// Controller of the offending input.
        found_controller: ControllerId,
        /// Density of the offending input, veh/s.
        found_density: Density,
    },
}

/// The standard normal quantile of 0.975, the z of a two-sided 95% interval.
pub const Z_975: f64 = 1.959_963_984_540_054;

// ---------------------------------------------------------------------------------------------
// Student t distribution
// ---------------------------------------------------------------------------------------------

/// Student's t distribution with `dof` degrees of freedom, or `None` for a `dof` it does not take.
fn students_t(dof: f64) -> Option<StudentsT> {
    (dof.is_finite() && dof > 0.0)
        .then(|| StudentsT::new(0.0, 1.0, dof).ok())
        .flatten()
}

/// Cumulative distribution function of Student's t distribution with `dof` degrees of freedom
/// (`dof > 0`, need not be an integer), `P(T <= t)` (statrs' regularised incomplete beta); NaN
/// if `dof <= 0` or either argument is NaN.
pub fn t_cdf(t: f64, dof: f64) -> f64 {
    if t.is_nan() {
        return f64::NAN;
    }
    students_t(dof).map_or(f64::NAN, |d| d.cdf(t))
}

/// Quantile (inverse CDF) of Student's t distribution: the `t` with `P(T <= t) = p`, for
/// `0 < p < 1` and `dof > 0` (statrs' inverse of the regularised incomplete beta). Above
/// `dof = 1e6`, where that inverse stops converging in reasonable time, the Cornish-Fisher
/// expansion around statrs' normal quantile (its error there is below 1e-9). Returns NaN for
/// `p` outside `(0, 1)` or `dof <= 0`. `t_quantile(0.975, n - 1)` is the multiplier of a
/// two-sided 95% interval.
pub fn t_quantile(p: f64, dof: f64) -> f64 {
    if p.is_nan() || p <= 0.0 || p >= 1.0 || dof.is_nan() || dof <= 0.0 {
        return f64::NAN;
    }
    if p == 0.5 {
        return 0.0;
    }
    if dof > 1e6 {
        let z = Normal::standard().inverse_cdf(p);
        let z3 = z * z * z;
        let z5 = z3 * z * z;
        return z + (z3 + z) / (4.0 * dof) + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * dof * dof);
    }
    students_t(dof).map_or(f64::NAN, |d| d.inverse_cdf(p))
}

// ---------------------------------------------------------------------------------------------
// Mean with a confidence interval
// ---------------------------------------------------------------------------------------------

/// A sample mean with its two-sided 95% confidence interval (Student t, `n - 1` degrees of
/// freedom).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanCi {
    /// Number of samples.
    pub n: usize,
    /// Sample mean.
    pub mean: f64,
    /// Sample standard deviation (`n - 1` in the denominator); `None` when `n < 2`.
    pub std_dev: Option<f64>,
    /// Half-width of the 95% interval, `t(0.975, n-1) * s / sqrt(n)`; `None` when `n < 2`
    /// (no interval can be estimated from one sample).
    pub half_width: Option<f64>,
}

impl MeanCi {
    /// Mean and 95% interval of `samples`; `None` when `samples` is empty.
    pub fn from_samples(samples: &[f64]) -> Option<Self> {
        let n = samples.len();
        if n == 0 {
            return None;
        }
        let mean = samples.iter().sum::<f64>() / n as f64;
        if n < 2 {
            return Some(Self {
                n,
                mean,
                std_dev: None,
                half_width: None,
            });
        }
        let var = samples.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
        let sd = var.sqrt();
        let hw = t_quantile(0.975, (n - 1) as f64) * sd / (n as f64).sqrt();
        Some(Self {
            n,
            mean,
            std_dev: Some(sd),
            half_width: Some(hw),
        })
    }

    /// Lower end of the interval (the mean itself when there is no interval).
    pub fn lower(&self) -> f64 {
        self.mean - self.half_width.unwrap_or(0.0)
    }

    /// Upper end of the interval (the mean itself when there is no interval).
    pub fn upper(&self) -> f64 {
        self.mean + self.half_width.unwrap_or(0.0)
    }
}

/// Wilson score 95% interval `(low, high)` of a binomial proportion with `successes` out of
/// `trials`; `(0, 1)` when `trials == 0`.
///
/// Unlike the normal ("Wald") interval it is not degenerate at 0 successes: 0 of 100 gives
/// (0, 0.0370), i.e. 100 collision-free episodes only bound the rate below 3.7%.
pub fn wilson_interval(successes: usize, trials: usize) -> (f64, f64) {
    if trials == 0 {
        return (0.0, 1.0);
    }
    let n = trials as f64;
    let p = successes as f64 / n;
    let z2 = Z_975 * Z_975;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = Z_975 / denom * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

// ---------------------------------------------------------------------------------------------
// Decision time
// ---------------------------------------------------------------------------------------------

/// Per-decision wall time of a controller, in microseconds.
///
/// Percentiles use linear interpolation between order statistics (Hyndman & Fan type 7, the
/// default of NumPy and R), so the median of an even count is the mean of the two middle values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DecisionTimeStats {
    /// Number of decisions measured.
    pub decisions: usize,
    /// Median, µs.
    pub median_us: f64,
    /// 99th percentile, µs.
    pub p99_us: f64,
    /// Mean, µs.
    pub mean_us: f64,
    /// Maximum, µs.
    pub max_us: f64,
}

/// The `q`-quantile (`0 <= q <= 1`) of already **sorted** values, linear interpolation
/// (type 7); `None` when empty.
pub fn quantile_sorted(sorted: &[f64], q: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

impl DecisionTimeStats {
    /// Statistics of decision times given in nanoseconds; `None` when there are none.
    pub fn from_ns(ns: impl IntoIterator<Item = u64>) -> Option<Self> {
        let mut us: Vec<f64> = ns.into_iter().map(|x| x as f64 / 1_000.0).collect();
        if us.is_empty() {
            return None;
        }
        us.sort_by(|a, b| a.partial_cmp(b).unwrap_or(Ordering::Equal));
        Some(Self {
            decisions: us.len(),
            median_us: quantile_sorted(&us, 0.5)?,
            p99_us: quantile_sorted(&us, 0.99)?,
            mean_us: us.iter().sum::<f64>() / us.len() as f64,
            max_us: *us.last()?,
        })
    }

    /// Statistics over every `decision_ns` of the given episodes; `None` when there are none.
    pub fn from_episodes<'a>(
        episodes: impl IntoIterator<Item = &'a EpisodeResult>,
    ) -> Option<Self> {
        Self::from_ns(
            episodes
                .into_iter()
                .flat_map(|e| e.decision_ns.iter().copied()),
        )
    }
}

// ---------------------------------------------------------------------------------------------
// Summary of one controller at one density
// ---------------------------------------------------------------------------------------------

/// The Table 3 metrics of one controller at one traffic density.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The controller (as in [`EpisodeResult::controller`]).
    pub controller: ControllerId,
    /// Traffic flow, veh/s.
    pub density: Density,
    /// Episodes summarised.
    pub episodes: usize,
    /// Episodes that ended in a collision.
    pub collisions: usize,
    /// `collisions / episodes` (a fraction, not a percentage).
    pub collision_rate: f64,
    /// Wilson 95% interval of the collision rate, `(low, high)`, fractions.
    pub collision_rate_ci: (f64, f64),
    /// Episodes ended by the time limit rather than by the road end or a collision.
    pub truncated: usize,
    /// Mean over episodes of each episode's average speed, m/s, with its 95% CI.
    pub avg_speed: MeanCi,
    /// Lane changes summed over all episodes (the paper's "Lane Change Times").
    pub lane_changes_total: usize,
    /// Mean lane changes per episode.
    pub lane_changes_mean: f64,
    /// Mean episode reward (the paper's "Reward (Cost)") with its 95% CI.
    pub reward: MeanCi,
    /// Mean steps per episode.
    pub mean_steps: f64,
    /// Decision-time statistics over all decisions of the episodes; `None` if none recorded.
    pub decision_time: Option<DecisionTimeStats>,
    /// How the controller drove: overtaking, lane-change spacing, smoothness, the cap.
    #[serde(default)]
    pub behaviour: Behaviour,
    /// With episodes of two or more checkpoints (training seeds): the metrics with the seed as
    /// the unit, the mean and 95% t-interval over each seed's mean. The per-episode intervals
    /// above treat every episode as independent, which they are not: the seeds share the
    /// traffic seeds.
    #[serde(default)]
    pub over_seeds: Option<SeedSpread>,
}

/// Metrics of one controller at one density with the training seed as the unit: each
/// checkpoint's mean over its episodes, then the mean and 95% t-interval over checkpoints.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SeedSpread {
    /// Checkpoints (training seeds).
    pub seeds: usize,
    /// Over seeds: each seed's mean average speed, m/s.
    pub avg_speed: MeanCi,
    /// Over seeds: each seed's mean lane changes per episode.
    pub lane_changes_mean: MeanCi,
    /// Over seeds: each seed's mean episode reward.
    pub reward: MeanCi,
}

impl SeedSpread {
    /// The spread over the checkpoints of `episodes` (grouped by [`EpisodeResult::checkpoint`]),
    /// or `None` with fewer than two.
    pub fn from_episodes(episodes: &[&EpisodeResult]) -> Option<Self> {
        let groups = group_by_checkpoint(episodes);
        if groups.len() < 2 {
            return None;
        }
        let over = |f: &dyn Fn(&EpisodeResult) -> f64| {
            let means: Vec<f64> = groups
                .iter()
                .map(|(_, g)| g.iter().map(|e| f(e)).sum::<f64>() / g.len() as f64)
                .collect();
            MeanCi::from_samples(&means)
        };
        Some(Self {
            seeds: groups.len(),
            avg_speed: over(&|e| e.avg_speed)?,
            lane_changes_mean: over(&|e| e.lane_changes as f64)?,
            reward: over(&|e| e.total_reward)?,
        })
    }
}

/// `episodes` grouped by checkpoint, in order of first appearance.
fn group_by_checkpoint<'a>(
    episodes: &[&'a EpisodeResult],
) -> Vec<(Option<&'a str>, Vec<&'a EpisodeResult>)> {
    let mut groups: Vec<(Option<&str>, Vec<&EpisodeResult>)> = Vec::new();
    for &e in episodes {
        let key = e.checkpoint.as_deref();
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, g)) => g.push(e),
            None => groups.push((key, vec![e])),
        }
    }
    groups
}

/// Behaviour over a set of episodes: the quantities the paper describes in words (Figures 4-6)
/// rather than in its tables.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Behaviour {
    /// Episodes that started behind a sensed leader.
    pub with_leader: usize,
    /// Of those, the fraction whose ego ended ahead of it (0 when none).
    pub pass_rate: f64,
    /// Most lane changes in one episode.
    pub max_lane_changes: usize,
    /// Shortest time between two lane changes in any episode, s (`None`: never two).
    pub min_lane_change_interval_s: Option<f64>,
    /// Mean over episodes of the episode's RMS jerk, m/s³.
    pub jerk_rms_mean: f64,
    /// Largest episode RMS jerk, m/s³.
    pub jerk_rms_max: f64,
    /// Fraction of all steps on which the safe-speed cap changed the command.
    pub cap_intervention_rate: f64,
}

impl Behaviour {
    /// Behaviour over `episodes` (all zero for none).
    pub fn from_episodes<'a>(episodes: impl IntoIterator<Item = &'a EpisodeResult>) -> Self {
        let mut b = Behaviour::default();
        let (mut n, mut passed, mut steps, mut caps, mut jerk_sum) = (0usize, 0usize, 0, 0, 0.0);
        for e in episodes {
            n += 1;
            if let Some(p) = e.passed_leader {
                b.with_leader += 1;
                passed += usize::from(p);
            }
            b.max_lane_changes = b.max_lane_changes.max(e.lane_changes);
            if let Some(i) = e.min_lane_change_interval_s {
                b.min_lane_change_interval_s =
                    Some(b.min_lane_change_interval_s.map_or(i, |m: f64| m.min(i)));
            }
            jerk_sum += e.jerk_rms;
            b.jerk_rms_max = b.jerk_rms_max.max(e.jerk_rms);
            steps += e.steps;
            caps += e.cap_interventions;
        }
        if b.with_leader > 0 {
            b.pass_rate = passed as f64 / b.with_leader as f64;
        }
        if n > 0 {
            b.jerk_rms_mean = jerk_sum / n as f64;
        }
        if steps > 0 {
            b.cap_intervention_rate = caps as f64 / steps as f64;
        }
        b
    }
}

impl Summary {
    /// Summarise episodes of **one** controller at **one** density.
    ///
    /// Errors if there are no episodes or if they mix controllers or densities.
    pub fn from_episodes<'a>(
        episodes: impl IntoIterator<Item = &'a EpisodeResult>,
    ) -> Result<Self, MetricsError> {
        let episodes: Vec<&EpisodeResult> = episodes.into_iter().collect();
        let first = *episodes.first().ok_or(MetricsError::Empty("episodes"))?;
        for e in &episodes {
            if e.controller != first.controller || e.density != first.density {
                return Err(MetricsError::Mixed {
                    expected_controller: first.controller,
                    expected_density: first.density,
                    found_controller: e.controller,
                    found_density: e.density,
                });
            }
        }
        let n = episodes.len();
        let collisions = episodes.iter().filter(|e| e.collided).count();
        let speeds: Vec<f64> = episodes.iter().map(|e| e.avg_speed).collect();
        let rewards: Vec<f64> = episodes.iter().map(|e| e.total_reward).collect();
        let lane_changes_total: usize = episodes.iter().map(|e| e.lane_changes).sum();
        let steps: usize = episodes.iter().map(|e| e.steps).sum();
        Ok(Self {
            controller: first.controller,
            density: first.density,
            episodes: n,
            collisions,
            collision_rate: collisions as f64 / n as f64,
            collision_rate_ci: wilson_interval(collisions, n),
            truncated: episodes.iter().filter(|e| e.truncated).count(),
            avg_speed: MeanCi::from_samples(&speeds).ok_or(MetricsError::Empty("episodes"))?,
            lane_changes_total,
            lane_changes_mean: lane_changes_total as f64 / n as f64,
            reward: MeanCi::from_samples(&rewards).ok_or(MetricsError::Empty("episodes"))?,
            mean_steps: steps as f64 / n as f64,
            decision_time: DecisionTimeStats::from_episodes(episodes.iter().copied()),
            behaviour: Behaviour::from_episodes(episodes.iter().copied()),
            over_seeds: SeedSpread::from_episodes(&episodes),
        })
    }

    /// Collision rate in percent.
    pub fn collision_pct(&self) -> f64 {
        100.0 * self.collision_rate
    }
}

/// Summaries of every (controller, density) pair present in `results`, in order of first
/// appearance.
pub fn summarize(results: &[EpisodeResult]) -> Vec<Summary> {
    let mut groups: Vec<(ControllerId, Density, Vec<&EpisodeResult>)> = Vec::new();
    for r in results {
        match groups
            .iter_mut()
            .find(|(c, d, _)| *c == r.controller && *d == r.density)
        {
            Some((_, _, v)) => v.push(r),
            None => groups.push((r.controller, r.density, vec![r])),
        }
    }
    groups
        .into_iter()
        // Groups are non-empty and homogeneous by construction.
        .filter_map(|(_, _, eps)| Summary::from_episodes(eps).ok())
        .collect()
}

/// Find the summary of `controller` at `density`.
pub fn find_summary(
    summaries: &[Summary],
    controller: ControllerId,
    density: Density,
) -> Option<&Summary> {
    summaries
        .iter()
        .find(|s| s.controller == controller && s.density == density)
}

/// The paper's "Reward (Cost) Difference" in percent: `(controller - mpc) / |mpc| * 100`.
///
/// Rewards are negative costs, so a controller with a less negative mean reward than MPC gets
/// a positive difference: PASAC -27.73 vs MPC -38.46 gives 27.90%. Infinite or NaN when
/// `mpc_mean` is 0.
pub fn reward_difference_pct(controller_mean: f64, mpc_mean: f64) -> f64 {
    (controller_mean - mpc_mean) / mpc_mean.abs() * 100.0
}

// ---------------------------------------------------------------------------------------------
// Paired differences on the same traffic
// ---------------------------------------------------------------------------------------------

/// What an interval is taken over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntervalUnit {
    /// Episodes, as independent samples (one deterministic controller, or one checkpoint).
    Episodes,
    /// Training seeds: the mean over each checkpoint's episodes is one sample.
    TrainingSeeds,
}

/// The reward of a controller minus the baseline's on the same traffic seed, summarised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairedDifference {
    /// The controller.
    pub controller: ControllerId,
    /// The controller it is compared with (the MPC).
    pub baseline: ControllerId,
    /// Traffic flow, veh/s.
    pub density: Density,
    /// The checkpoint of this row; `None` for a deterministic controller, or for the headline
    /// row of a learned one over all its checkpoints.
    pub checkpoint: Option<String>,
    /// Episodes paired (each with the baseline's episode of the same seed and density).
    pub pairs: usize,
    /// What `diff`'s interval is over.
    pub unit: IntervalUnit,
    /// Mean difference (controller - baseline, reward units; positive is better than the
    /// baseline) with its 95% t-interval over `unit`.
    pub diff: MeanCi,
}

/// Paired reward differences against `baseline` for every other controller and density in
/// `results`: one row per checkpoint (over its episodes), and for a controller with two or more
/// checkpoints a headline row over them (each checkpoint's mean difference one sample). An
/// episode whose seed the baseline did not run at that density is left out.
pub fn paired_differences(
    results: &[EpisodeResult],
    baseline: ControllerId,
) -> Vec<PairedDifference> {
    let reference: std::collections::HashMap<(u64, Density), f64> = results
        .iter()
        .filter(|b| b.controller == baseline)
        .map(|b| ((b.seed, b.density), b.total_reward))
        .collect();
    let mut out = Vec::new();
    for s in summarize(results) {
        if s.controller == baseline {
            continue;
        }
        let mine: Vec<&EpisodeResult> = results
            .iter()
            .filter(|e| e.controller == s.controller && e.density == s.density)
            .collect();
        let groups = group_by_checkpoint(&mine);
        let mut seed_means = Vec::new();
        let mut pairs_total = 0;
        for (ckpt, group) in &groups {
            let diffs: Vec<f64> = group
                .iter()
                .filter_map(|e| {
                    reference
                        .get(&(e.seed, e.density))
                        .map(|b| e.total_reward - b)
                })
                .collect();
            let Some(diff) = MeanCi::from_samples(&diffs) else {
                continue;
            };
            seed_means.push(diff.mean);
            pairs_total += diffs.len();
            out.push(PairedDifference {
                controller: s.controller,
                baseline,
                density: s.density,
                checkpoint: ckpt.map(str::to_string),
                pairs: diffs.len(),
                unit: IntervalUnit::Episodes,
                diff,
            });
        }
        if seed_means.len() >= 2
            && let Some(diff) = MeanCi::from_samples(&seed_means)
        {
            out.push(PairedDifference {
                controller: s.controller,
                baseline,
                density: s.density,
                checkpoint: None,
                pairs: pairs_total,
                unit: IntervalUnit::TrainingSeeds,
                diff,
            });
        }
    }
    out
}

/// The headline paired difference of `controller` at `density` in `paired`: over training
/// seeds when there is such a row, else the single row over episodes.
pub fn headline_paired(
    paired: &[PairedDifference],
    controller: ControllerId,
    density: Density,
) -> Option<&PairedDifference> {
    let here = || {
        paired
            .iter()
            .filter(move |p| p.controller == controller && p.density == density)
    };
    here()
        .find(|p| p.unit == IntervalUnit::TrainingSeeds)
        .or_else(|| {
            let mut it = here();
            let first = it.next()?;
            it.next().is_none().then_some(first)
        })
}

// ---------------------------------------------------------------------------------------------
// Across training seeds
// ---------------------------------------------------------------------------------------------

/// One controller at one density over several independently trained models (one [`Summary`]
/// per training seed): the mean and 95% CI across seeds of each seed's metric.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedAggregate {
    /// The controller.
    pub controller: ControllerId,
    /// Traffic flow, veh/s.
    pub density: Density,
    /// Number of seeds (summaries) aggregated.
    pub seeds: usize,
    /// Episodes per seed, summed over the seeds.
    pub episodes: usize,
    /// Collisions summed over the seeds.
    pub collisions: usize,
    /// Across seeds: each seed's collision rate (fraction).
    pub collision_rate: MeanCi,
    /// Across seeds: each seed's mean average speed, m/s.
    pub avg_speed: MeanCi,
    /// Across seeds: each seed's total lane changes.
    pub lane_changes_total: MeanCi,
    /// Across seeds: each seed's mean episode reward.
    pub reward: MeanCi,
    /// Across seeds: each seed's mean steps per episode.
    pub mean_steps: MeanCi,
}

impl SeedAggregate {
    /// Aggregate summaries of the same controller and density, one per training seed.
    ///
    /// Errors if `per_seed` is empty or mixes controllers or densities.
    pub fn from_summaries(per_seed: &[Summary]) -> Result<Self, MetricsError> {
        let first = per_seed.first().ok_or(MetricsError::Empty("summaries"))?;
        for s in per_seed {
            if s.controller != first.controller || s.density != first.density {
                return Err(MetricsError::Mixed {
                    expected_controller: first.controller,
                    expected_density: first.density,
                    found_controller: s.controller,
                    found_density: s.density,
                });
            }
        }
        let over = |f: &dyn Fn(&Summary) -> f64| -> Result<MeanCi, MetricsError> {
            let xs: Vec<f64> = per_seed.iter().map(f).collect();
            MeanCi::from_samples(&xs).ok_or(MetricsError::Empty("summaries"))
        };
        Ok(Self {
            controller: first.controller,
            density: first.density,
            seeds: per_seed.len(),
            episodes: per_seed.iter().map(|s| s.episodes).sum(),
            collisions: per_seed.iter().map(|s| s.collisions).sum(),
            collision_rate: over(&|s| s.collision_rate)?,
            avg_speed: over(&|s| s.avg_speed.mean)?,
            lane_changes_total: over(&|s| s.lane_changes_total as f64)?,
            reward: over(&|s| s.reward.mean)?,
            mean_steps: over(&|s| s.mean_steps)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(
        controller: &str,
        density: f64,
        reward: f64,
        speed: f64,
        lc: usize,
        collided: bool,
    ) -> EpisodeResult {
        EpisodeResult {
            controller: controller.parse().unwrap(),
            density: Density::new(density).unwrap(),
            seed: 0,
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
            decision_ns: vec![],
            trace: None,
        }
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn t_quantile_matches_tables() {
        // Two-sided 95% multipliers from standard t tables (6+ significant digits).
        let table = [
            (1.0, 12.706_204_736),
            (2.0, 4.302_652_730),
            (3.0, 3.182_446_305),
            (4.0, 2.776_445_105),
            (5.0, 2.570_581_836),
            (10.0, 2.228_138_852),
            (29.0, 2.045_229_642),
            (30.0, 2.042_272_456),
            (99.0, 1.984_216_952),
            (100.0, 1.983_971_519),
            (1000.0, 1.962_339_081),
        ];
        for (dof, want) in table {
            let got = t_quantile(0.975, dof);
            assert!(close(got, want, 1e-6), "dof {dof}: {got} vs {want}");
        }
        // Other tails: t(0.995, 1) = 63.6567, t(0.9995, 1) = 636.619, t(0.95, 10) = 1.81246.
        assert!(close(t_quantile(0.995, 1.0), 63.656_741_16, 1e-5));
        assert!(close(t_quantile(0.9995, 1.0), 636.619_249, 1e-3));
        assert!(close(t_quantile(0.95, 10.0), 1.812_461_123, 1e-6));
        // Huge dof: the normal quantile; symmetric; median 0.
        assert!(close(t_quantile(0.975, 1e9), Z_975, 1e-6));
        assert!(close(
            t_quantile(0.025, 7.0),
            -t_quantile(0.975, 7.0),
            1e-12
        ));
        assert_eq!(t_quantile(0.5, 3.0), 0.0);
        assert!(t_quantile(1.0, 3.0).is_nan());
        assert!(t_quantile(0.9, 0.0).is_nan());
    }

    #[test]
    fn t_quantile_matches_closed_forms() {
        // dof 1 (Cauchy): tan(pi (p - 1/2)); dof 2: (2p - 1) / sqrt(2 p (1 - p)).
        for i in 1..100 {
            let p = i as f64 / 100.0;
            let c1 = (std::f64::consts::PI * (p - 0.5)).tan();
            let c2 = (2.0 * p - 1.0) / (2.0 * p * (1.0 - p)).sqrt();
            assert!(
                close(t_quantile(p, 1.0), c1, 1e-9 * c1.abs().max(1.0)),
                "p {p}"
            );
            assert!(
                close(t_quantile(p, 2.0), c2, 1e-9 * c2.abs().max(1.0)),
                "p {p}"
            );
        }
    }

    #[test]
    fn t_cdf_values() {
        assert!(close(t_cdf(0.0, 5.0), 0.5, 1e-15));
        // dof 1: 1/2 + atan(t)/pi.
        assert!(close(t_cdf(1.0, 1.0), 0.75, 1e-12));
        assert!(close(t_cdf(-1.0, 1.0), 0.25, 1e-12));
        assert!(close(t_cdf(2.570_581_836, 5.0), 0.975, 1e-9));
        assert!(t_cdf(1.0, -1.0).is_nan());
    }

    #[test]
    fn mean_ci_by_hand() {
        // 1, 2, 3, 4, 5: mean 3, s = sqrt(2.5) = 1.58114, hw = 2.776445 * 1.58114 / sqrt(5)
        // = 1.963243.
        let m = MeanCi::from_samples(&[1.0, 2.0, 3.0, 4.0, 5.0]).unwrap();
        assert_eq!(m.n, 5);
        assert!(close(m.mean, 3.0, 1e-12));
        assert!(close(m.std_dev.unwrap(), 2.5_f64.sqrt(), 1e-12));
        assert!(close(m.half_width.unwrap(), 1.963_243, 1e-5));
        assert!(close(m.lower(), 3.0 - 1.963_243, 1e-5));
        assert!(close(m.upper(), 3.0 + 1.963_243, 1e-5));
        // 2, 4: mean 3, s = sqrt(2), hw = 12.7062 * sqrt(2) / sqrt(2) = 12.7062.
        let m = MeanCi::from_samples(&[2.0, 4.0]).unwrap();
        assert!(close(m.half_width.unwrap(), 12.706_204_736, 1e-6));
        // One sample: no interval; none: no mean.
        let m = MeanCi::from_samples(&[7.0]).unwrap();
        assert_eq!((m.mean, m.std_dev, m.half_width), (7.0, None, None));
        assert_eq!(m.lower(), 7.0);
        assert!(MeanCi::from_samples(&[]).is_none());
        // Constant samples: zero width.
        let m = MeanCi::from_samples(&[1.5; 10]).unwrap();
        assert_eq!(m.half_width, Some(0.0));
    }

    #[test]
    fn wilson_by_hand() {
        // 0/100: centre = (z^2/200)/(1 + z^2/100) = 0.0184970, half = the same, high = 0.036994.
        let (lo, hi) = wilson_interval(0, 100);
        assert!(close(lo, 0.0, 1e-12));
        assert!(close(hi, 0.036_994, 1e-5));
        // 1/500: p = 0.002; low 0.000353, high 0.011241.
        let (lo, hi) = wilson_interval(1, 500);
        assert!(close(lo, 0.000_353, 2e-6), "{lo}");
        assert!(close(hi, 0.011_241, 2e-6), "{hi}");
        assert_eq!(wilson_interval(0, 0), (0.0, 1.0));
    }

    #[test]
    fn paper_reward_difference() {
        // Table 3 (0.11 veh/s): PASAC -27.73 vs MPC -38.46: 10.73 / 38.46 = 27.899% -> 27.90%.
        assert!(close(reward_difference_pct(-27.73, -38.46), 27.90, 0.005));
        // Table 4 (0.05 veh/s): -25.74 vs -36.66: 10.92 / 36.66 = 29.787%, which rounds to
        // 29.79%; the paper prints 29.78% (presumably from unrounded means). Within 0.01.
        let d = reward_difference_pct(-25.74, -36.66);
        assert!(close(d, 29.787, 0.001));
        assert!(close(d, 29.78, 0.01));
        // Table 4 (0.20 veh/s): -27.53 vs -39.69: 12.16 / 39.69 = 30.637%, which rounds to
        // 30.64%; the paper prints 30.63%. Within 0.01.
        let d = reward_difference_pct(-27.53, -39.69);
        assert!(close(d, 30.637, 0.001));
        assert!(close(d, 30.63, 0.01));
        // MPC against itself is 0; a worse controller is negative.
        assert_eq!(reward_difference_pct(-38.46, -38.46), 0.0);
        assert!(reward_difference_pct(-50.0, -40.0) < 0.0);
        assert!(close(reward_difference_pct(-50.0, -40.0), -25.0, 1e-12));
    }

    #[test]
    fn summary_by_hand() {
        let mut eps = vec![
            ep("pasac", 0.11, -20.0, 14.0, 1, false),
            ep("pasac", 0.11, -30.0, 14.5, 0, false),
            ep("pasac", 0.11, -40.0, 15.0, 2, true),
            ep("pasac", 0.11, -30.0, 14.5, 1, false),
        ];
        eps[0].steps = 600;
        eps[1].truncated = true;
        eps[0].decision_ns = vec![1_000, 3_000];
        eps[1].decision_ns = vec![2_000];
        let s = Summary::from_episodes(&eps).unwrap();
        assert_eq!(s.controller, ControllerId::PASAC);
        assert_eq!(s.density.get(), 0.11);
        assert_eq!(s.episodes, 4);
        assert_eq!(s.collisions, 1);
        assert_eq!(s.collision_rate, 0.25);
        assert_eq!(s.collision_pct(), 25.0);
        assert_eq!(s.truncated, 1);
        assert_eq!(s.lane_changes_total, 4);
        assert_eq!(s.lane_changes_mean, 1.0);
        assert_eq!(s.mean_steps, 675.0);
        // Rewards -20, -30, -40, -30: mean -30, s = sqrt(200/3) = 8.16497,
        // hw = 3.182446 * 8.16497 / 2 = 12.99228.
        assert!(close(s.reward.mean, -30.0, 1e-12));
        assert!(close(s.reward.half_width.unwrap(), 12.992_28, 1e-5));
        // Speeds 14, 14.5, 15, 14.5: mean 14.5, s = sqrt(0.5/3) = 0.408248,
        // hw = 3.182446 * 0.408248 / 2 = 0.649614.
        assert!(close(s.avg_speed.mean, 14.5, 1e-12));
        assert!(close(s.avg_speed.half_width.unwrap(), 0.649_614, 1e-5));
        let dt = s.decision_time.unwrap();
        assert_eq!(dt.decisions, 3);
        assert!(close(dt.median_us, 2.0, 1e-12));
        assert!(close(dt.mean_us, 2.0, 1e-12));
        assert!(close(dt.max_us, 3.0, 1e-12));
    }

    #[test]
    fn summary_rejects_bad_input() {
        assert_eq!(
            Summary::from_episodes(&[]),
            Err(MetricsError::Empty("episodes"))
        );
        let mixed = [
            ep("pasac", 0.11, -1.0, 1.0, 0, false),
            ep("tlacc", 0.11, -1.0, 1.0, 0, false),
        ];
        assert!(matches!(
            Summary::from_episodes(&mixed),
            Err(MetricsError::Mixed { .. })
        ));
        let mixed = [
            ep("pasac", 0.11, -1.0, 1.0, 0, false),
            ep("pasac", 0.2, -1.0, 1.0, 0, false),
        ];
        let err = Summary::from_episodes(&mixed).unwrap_err();
        assert!(err.to_string().contains("0.2"), "{err}");
    }

    #[test]
    fn summarize_groups_in_order() {
        let eps = [
            ep("pasac", 0.11, -10.0, 14.0, 1, false),
            ep("tlacc", 0.11, -20.0, 13.0, 0, false),
            ep("pasac", 0.05, -5.0, 14.0, 2, false),
            ep("pasac", 0.11, -30.0, 14.0, 3, false),
            ep("tlacc", 0.11, -40.0, 13.0, 1, false),
        ];
        let s = summarize(&eps);
        let keys: Vec<(&str, f64, usize)> = s
            .iter()
            .map(|s| (s.controller.name(), s.density.get(), s.episodes))
            .collect();
        assert_eq!(
            keys,
            [("pasac", 0.11, 2), ("tlacc", 0.11, 2), ("pasac", 0.05, 1)]
        );
        assert_eq!(s[0].reward.mean, -20.0);
        assert_eq!(s[0].lane_changes_total, 4);
        let d = |v| Density::new(v).unwrap();
        let mpc = ControllerId::TLACC;
        assert_eq!(find_summary(&s, mpc, d(0.11)).unwrap().reward.mean, -30.0);
        assert!(find_summary(&s, mpc, d(0.05)).is_none());
        assert!(summarize(&[]).is_empty());
    }

    #[test]
    fn decision_time_percentiles_by_hand() {
        // 1..=100 µs: median = 50.5 (type 7: h = 49.5), p99: h = 99 * 0.99 = 98.01 ->
        // 99 + 0.01 * (100 - 99) = 99.01.
        let d = DecisionTimeStats::from_ns((1..=100).rev().map(|u| u * 1_000)).unwrap();
        assert_eq!(d.decisions, 100);
        assert!(close(d.median_us, 50.5, 1e-12));
        assert!(close(d.p99_us, 99.01, 1e-9));
        assert!(close(d.mean_us, 50.5, 1e-12));
        assert!(close(d.max_us, 100.0, 1e-12));
        // Odd count: the middle value. A single value is every percentile.
        let d = DecisionTimeStats::from_ns([5_000, 1_000, 9_000]).unwrap();
        assert!(close(d.median_us, 5.0, 1e-12));
        let d = DecisionTimeStats::from_ns([1_500]).unwrap();
        assert_eq!((d.median_us, d.p99_us), (1.5, 1.5));
        assert!(DecisionTimeStats::from_ns(std::iter::empty()).is_none());
        assert_eq!(quantile_sorted(&[], 0.5), None);
    }

    #[test]
    fn seed_aggregate_by_hand() {
        let seed = |reward: f64, speed: f64, lc: usize, collided: bool| {
            let eps = [
                ep("pasac", 0.2, reward, speed, lc, collided),
                ep("pasac", 0.2, reward, speed, 0, false),
            ];
            Summary::from_episodes(&eps).unwrap()
        };
        let per_seed = [
            seed(-26.0, 14.2, 30, false),
            seed(-28.0, 14.4, 40, true),
            seed(-30.0, 14.3, 50, false),
        ];
        let a = SeedAggregate::from_summaries(&per_seed).unwrap();
        assert_eq!((a.seeds, a.episodes, a.collisions), (3, 6, 1));
        // Rewards -26, -28, -30: mean -28, s = 2, hw = 4.302653 * 2 / sqrt(3) = 4.968275.
        assert!(close(a.reward.mean, -28.0, 1e-12));
        assert!(close(a.reward.half_width.unwrap(), 4.968_275, 1e-5));
        assert!(close(a.avg_speed.mean, 14.3, 1e-12));
        assert!(close(a.lane_changes_total.mean, 40.0, 1e-12));
        // Collision rates 0, 0.5, 0: mean 1/6.
        assert!(close(a.collision_rate.mean, 1.0 / 6.0, 1e-12));
        assert_eq!(
            SeedAggregate::from_summaries(&[]),
            Err(MetricsError::Empty("summaries"))
        );
        let other = Summary {
            controller: ControllerId::TLACC,
            ..per_seed[0].clone()
        };
        assert!(SeedAggregate::from_summaries(&[per_seed[0].clone(), other]).is_err());
    }
}
