//! Plain records of what happened in an episode: the data every metric, table and figure is
//! computed from.

use serde::{Deserialize, Serialize};

use crate::keys::{ControllerId, Density};
use crate::reward::TermSums;

/// The ego at one step (after the step's action was applied).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Time since the episode started, s.
    pub t: f64,
    /// Ego front-bumper position, m.
    pub x: f64,
    /// Ego lane index (0 = right).
    pub lane: usize,
    /// Lateral position of the ego's lane centre, m.
    pub lateral: f64,
    /// Speed, m/s.
    pub speed: f64,
    /// Acceleration over the step, m/s².
    pub accel: f64,
    /// Jerk over the step, m/s³.
    pub jerk: f64,
    /// Bumper gap to the leader in the ego's lane, m (the sensing range when none).
    pub gap_leader: f64,
    /// Reward of this step.
    pub reward: f64,
    /// Whether the ego changed lanes in this step.
    pub lane_change: bool,
}

/// The outcome of one episode of one controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeResult {
    /// The controller.
    pub controller: ControllerId,
    /// Traffic flow, veh/s.
    pub density: Density,
    /// Episode seed (same seed = same traffic for every controller).
    pub seed: u64,
    /// Steps taken.
    pub steps: usize,
    /// Sum of rewards (the paper's "reward (cost)").
    pub total_reward: f64,
    /// Mean ego speed over the steps, m/s.
    pub avg_speed: f64,
    /// Lane changes made.
    pub lane_changes: usize,
    /// Ended by a collision.
    pub collided: bool,
    /// Ended by the time limit rather than by reaching the road end.
    pub truncated: bool,
    /// The ego ended ahead of the vehicle it started behind (`None`: none was sensed at the
    /// start). A leader that left the road first was not passed.
    pub passed_leader: Option<bool>,
    /// Root mean square of the ego's jerk over the episode's steps, m/s³.
    pub jerk_rms: f64,
    /// Steps on which the safe-speed cap changed the commanded next speed (by more than 1e-9 m/s).
    pub cap_interventions: usize,
    /// Shortest time between two lane changes, s (`None` with fewer than two).
    pub min_lane_change_interval_s: Option<f64>,
    /// The checkpoint a learned controller was loaded from, if any.
    pub checkpoint: Option<String>,
    /// The episode's reward by term (their sum is `total_reward`).
    pub terms: TermSums,
    /// Wall time of each control decision, ns (for the compute-time table); steps on which the
    /// controller held an earlier decision are not timed
    /// ([`Controller::decided`](crate::controllers::Controller::decided)).
    pub decision_ns: Vec<u64>,
    /// The per-step trace, when recorded (for the figures).
    pub trace: Option<Vec<StepRecord>>,
}

/// One row of the training log (`train_log.csv`): one line per finished training episode.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TrainLogRow {
    /// Environment steps so far.
    pub step: u64,
    /// Episode index.
    pub episode: u64,
    /// Sum of rewards of the finished episode.
    pub episode_reward: f64,
    /// Steps of that episode.
    pub episode_steps: u64,
    /// Mean Q loss over the episode's updates (NaN-free: 0 before learning starts).
    pub q_loss: f64,
    /// Mean V loss.
    pub v_loss: f64,
    /// Mean policy loss.
    pub policy_loss: f64,
    /// Mean policy entropy estimate.
    pub entropy: f64,
    /// Mean Q value.
    pub q_mean: f64,
    /// Whether the episode ended in a collision.
    pub collided: bool,
    /// Mean entropy estimate of the acceleration head (actor-output units). Logs written
    /// before the learner columns existed read as 0 here and in the five columns below.
    #[serde(default)]
    pub entropy_accel: f64,
    /// Mean entropy estimate of the keep/change weights.
    #[serde(default)]
    pub entropy_lane: f64,
    /// Mean standard deviation of the exploring acceleration, m/s² (to first order through the
    /// squashing: `(1 - tanh(mean)^2) std` times half the acceleration range).
    #[serde(default)]
    pub accel_std: f64,
    /// Mean temperature of the acceleration head (the only one without `alpha_discrete`).
    #[serde(default)]
    pub alpha: f64,
    /// Mean temperature of the keep/change weights.
    #[serde(default)]
    pub alpha_lane: f64,
    /// Mean root mean square of the critics' Bellman error.
    #[serde(default)]
    pub td_error_rms: f64,
}
