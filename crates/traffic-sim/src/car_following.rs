//! The car-following interface every longitudinal model implements, and the model choice of a
//! simulation.

use crate::idm::Idm;
use crate::krauss::Krauss;

/// What a follower knows about its leader.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeaderInfo {
    /// Bumper-to-bumper gap (leader's rear minus the follower's front), m; no minGap subtracted.
    pub gap: f64,
    /// Leader's speed, m/s.
    pub speed: f64,
    /// Deceleration the follower assumes the leader can brake with, m/s².
    pub decel: f64,
}

/// A longitudinal (car-following) model.
///
/// Implementations compute the speed for the next step from the state at the current step: all
/// vehicles are updated from the same snapshot, as SUMO does.
pub trait CarFollowing {
    /// Whether [`CarFollowing::next_speed`] uses its random draw (the caller skips drawing if not).
    fn is_stochastic(&self) -> bool;

    /// Speed after one step of `dt` seconds, given the current `speed`, the vehicle's
    /// `max_speed` (desired speed) and the leader, if any. `random` is uniform in [0, 1).
    fn next_speed(
        &self,
        speed: f64,
        max_speed: f64,
        leader: Option<&LeaderInfo>,
        dt: f64,
        random: f64,
    ) -> f64;

    /// Deterministic acceleration the model would apply (no randomness), for lane-change models.
    fn acceleration(&self, speed: f64, max_speed: f64, leader: Option<&LeaderInfo>, dt: f64)
    -> f64;

    /// Highest speed for the next step that the model considers safe behind `leader`, used by
    /// the SUMO-style safety checks ([`crate::SafetyChecks`]). Krauss: `vsafe`, the speed from
    /// which the vehicle can still stop behind a leader braking at its deceleration, before the
    /// acceleration limit. IDM has no such speed: it gives the speed its own acceleration allows
    /// with no desired-speed limit (clamped to its acceleration limits, and with its headway),
    /// which does not guarantee the absence of collisions.
    fn safe_speed(&self, speed: f64, leader: &LeaderInfo, dt: f64) -> f64;

    /// Highest speed at which a vehicle may be inserted behind `leader`, or `None` if it may not be
    /// inserted at all (the gap is too small).
    fn insertion_speed(&self, max_speed: f64, leader: Option<&LeaderInfo>, dt: f64) -> Option<f64>;

    /// Standstill gap the model keeps, m (used by lane-change safety checks).
    fn min_gap(&self) -> f64;

    /// Deceleration a leader driven by this model is assumed to be able to brake with, m/s².
    fn max_decel(&self) -> f64;
}

/// Which car-following model drives the surrounding traffic.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, Default)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum CarFollowingKind {
    /// SUMO's Krauss with the parameters of the traffic vehicle type (SUMO's default model).
    #[default]
    Krauss,
    /// The Intelligent Driver Model with the given parameters.
    Idm(Idm),
}

/// A concrete model, dispatched without dynamic calls in the simulation's hot loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CarFollowModel {
    /// SUMO's Krauss.
    Krauss(Krauss),
    /// The Intelligent Driver Model.
    Idm(Idm),
}

impl CarFollowing for CarFollowModel {
    fn is_stochastic(&self) -> bool {
        match self {
            Self::Krauss(m) => m.is_stochastic(),
            Self::Idm(m) => m.is_stochastic(),
        }
    }
    #[inline]
    fn next_speed(
        &self,
        speed: f64,
        max_speed: f64,
        leader: Option<&LeaderInfo>,
        dt: f64,
        random: f64,
    ) -> f64 {
        match self {
            Self::Krauss(m) => m.next_speed(speed, max_speed, leader, dt, random),
            Self::Idm(m) => m.next_speed(speed, max_speed, leader, dt, random),
        }
    }
    fn acceleration(
        &self,
        speed: f64,
        max_speed: f64,
        leader: Option<&LeaderInfo>,
        dt: f64,
    ) -> f64 {
        match self {
            Self::Krauss(m) => m.acceleration(speed, max_speed, leader, dt),
            Self::Idm(m) => m.acceleration(speed, max_speed, leader, dt),
        }
    }
    fn safe_speed(&self, speed: f64, leader: &LeaderInfo, dt: f64) -> f64 {
        match self {
            Self::Krauss(m) => m.safe_speed(speed, leader, dt),
            Self::Idm(m) => m.safe_speed(speed, leader, dt),
        }
    }
    fn insertion_speed(&self, max_speed: f64, leader: Option<&LeaderInfo>, dt: f64) -> Option<f64> {
        match self {
            Self::Krauss(m) => m.insertion_speed(max_speed, leader, dt),
            Self::Idm(m) => m.insertion_speed(max_speed, leader, dt),
        }
    }
    fn min_gap(&self) -> f64 {
        match self {
            Self::Krauss(m) => m.min_gap(),
            Self::Idm(m) => m.min_gap(),
        }
    }
    fn max_decel(&self) -> f64 {
        match self {
            Self::Krauss(m) => m.max_decel(),
            Self::Idm(m) => m.max_decel(),
        }
    }
}
