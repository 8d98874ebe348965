//! Configuration of a simulation: road, vehicle type, flow, lane changes, ego, all with the
//! paper's and SUMO's defaults. Every struct deserialises with defaults for missing fields and is
//! checked by [`SimConfig::validate`] when a [`crate::Simulation`] is built.

use crate::car_following::{CarFollowModel, CarFollowingKind};
use crate::error::{Result, check_positive, check_range, invalid};
use crate::krauss::Krauss;
use serde::{Deserialize, Serialize};

/// A straight multi-lane road. Lane 0 is the rightmost lane, as in SUMO.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoadConfig {
    /// Length, m (paper: 1000).
    pub length: f64,
    /// Number of lanes (paper: 2).
    pub lanes: usize,
    /// Lane width, m (SUMO default 3.2).
    pub lane_width: f64,
    /// Speed limit of every lane, m/s (SUMO's default 13.89).
    pub speed_limit: f64,
}

impl Default for RoadConfig {
    fn default() -> Self {
        Self {
            length: 1000.0,
            lanes: 2,
            lane_width: 3.2,
            speed_limit: 13.89,
        }
    }
}

impl RoadConfig {
    /// Lateral position of the centre of `lane`, m from the right road edge.
    pub fn lane_center(&self, lane: usize) -> f64 {
        (lane as f64 + 0.5) * self.lane_width
    }
}

/// A SUMO vehicle type; the defaults are SUMO's `passenger` defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleType {
    /// Length, m.
    pub length: f64,
    /// Standstill gap to the leader, m.
    pub min_gap: f64,
    /// Maximum acceleration, m/s².
    pub accel: f64,
    /// Regular maximum deceleration, m/s².
    pub decel: f64,
    /// Emergency deceleration, m/s².
    pub emergency_decel: f64,
    /// Deceleration others assume this vehicle brakes with, m/s².
    pub apparent_decel: f64,
    /// Desired headway, s.
    pub tau: f64,
    /// Krauss driver imperfection in [0, 1].
    pub sigma: f64,
    /// Vehicle's own top speed, m/s.
    pub max_speed: f64,
    /// Mean of the speed factor (multiplies the lane speed limit).
    pub speed_factor_mean: f64,
    /// Standard deviation of the speed factor (0 fixes it to the mean).
    pub speed_factor_dev: f64,
    /// Lower clip of the speed factor.
    pub speed_factor_min: f64,
    /// Upper clip of the speed factor.
    pub speed_factor_max: f64,
}

impl Default for VehicleType {
    fn default() -> Self {
        Self {
            length: 5.0,
            min_gap: 2.5,
            accel: 2.6,
            decel: 4.5,
            emergency_decel: 9.0,
            apparent_decel: 4.5,
            tau: 1.0,
            sigma: 0.5,
            max_speed: 55.55,
            speed_factor_mean: 1.0,
            speed_factor_dev: 0.1,
            speed_factor_min: 0.2,
            speed_factor_max: 2.0,
        }
    }
}

impl VehicleType {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        check_range("traffic.length", self.length, 0.1, 100.0)?;
        check_range("traffic.min_gap", self.min_gap, 0.0, 100.0)?;
        check_positive("traffic.accel", self.accel)?;
        check_positive("traffic.decel", self.decel)?;
        check_positive("traffic.emergency_decel", self.emergency_decel)?;
        if self.emergency_decel < self.decel {
            return Err(invalid("traffic.emergency_decel", "must be >= decel"));
        }
        check_positive("traffic.apparent_decel", self.apparent_decel)?;
        check_positive("traffic.tau", self.tau)?;
        check_range("traffic.sigma", self.sigma, 0.0, 1.0)?;
        check_positive("traffic.max_speed", self.max_speed)?;
        check_positive("traffic.speed_factor_mean", self.speed_factor_mean)?;
        check_range("traffic.speed_factor_dev", self.speed_factor_dev, 0.0, 10.0)?;
        check_positive("traffic.speed_factor_min", self.speed_factor_min)?;
        if self.speed_factor_max < self.speed_factor_min || !self.speed_factor_max.is_finite() {
            return Err(invalid(
                "traffic.speed_factor_max",
                "must be finite and >= speed_factor_min",
            ));
        }
        Ok(())
    }
}

/// SUMO-style `probability` flow at the road start.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FlowConfig {
    /// Vehicles per second for the whole road (paper: 0.05, 0.11, 0.20). Each step a vehicle is
    /// generated with probability `rate * dt`, as SUMO does for `probability` flows.
    pub rate: f64,
    /// Generated vehicles waiting for a safe insertion beyond this count are dropped (and counted
    /// in [`crate::SimStats`]); it bounds memory when the entrance is jammed.
    pub max_pending: usize,
}

impl Default for FlowConfig {
    fn default() -> Self {
        Self {
            rate: 0.11,
            max_pending: 64,
        }
    }
}

/// MOBIL lane changes of the surrounding traffic (Kesting, Treiber, Helbing 2007), with
/// highway-env's defaults and an asymmetric keep-right bias larger than the threshold, so that a
/// vehicle returns to the right whenever that costs it nothing (as SUMO's keep-right rule does).
///
/// A vehicle `c` changes to an adjacent lane when
/// `a'_c - a_c + p ((a'_n - a_n) + (a'_o - a_o)) > threshold ± keep_right_bias`
/// (the bias raises the bar to the left and lowers it to the right), provided the new gaps to the
/// new leader and follower are at least the vehicle's minGap and neither the changer nor its new
/// follower would have to brake harder than `max_imposed_braking`. Accelerations come from the
/// traffic's car-following model without randomness.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LaneChangeConfig {
    /// Switches traffic lane changes on or off.
    pub enabled: bool,
    /// Politeness `p`.
    pub politeness: f64,
    /// Acceleration gain threshold, m/s².
    pub threshold: f64,
    /// Safety criterion: the braking imposed on the new follower (and on the changer) at most, m/s².
    pub max_imposed_braking: f64,
    /// Keep-right bias, m/s².
    pub keep_right_bias: f64,
    /// Each vehicle evaluates MOBIL once per this many seconds (highway-env: 1 s).
    pub interval: f64,
}

impl Default for LaneChangeConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            politeness: 0.0,
            threshold: 0.2,
            max_imposed_braking: 2.0,
            keep_right_bias: 0.3,
            interval: 1.0,
        }
    }
}

/// The externally controlled ego vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EgoConfig {
    /// Length, m.
    pub length: f64,
    /// Lowest commanded acceleration, m/s² (paper: -4.5).
    pub a_min: f64,
    /// Highest commanded acceleration, m/s² (paper: 2.6).
    pub a_max: f64,
    /// Safety checks the simulator applies to the commands (off: commands are carried out as
    /// given, which is what the paper's equations describe).
    pub safety: SafetyChecks,
}

impl Default for EgoConfig {
    fn default() -> Self {
        Self {
            length: 5.0,
            a_min: -4.5,
            a_max: 2.6,
            safety: SafetyChecks::default(),
        }
    }
}

/// Safety checks on the commands of externally controlled vehicles: the safety part of what SUMO
/// applies to a vehicle driven over TraCI with its default modes (speed mode 31, lane-change mode
/// 1621), without the rest of those modes (SUMO's own lane changes, speed adaptation to carry out
/// a request, and the acceleration bounds, which the ego's `a_min`/`a_max` already are). Both
/// backends implement them; both are off by default. Both fields must be given when deserialised.
///
/// On the SUMO backend they are speed mode 1 (bit 0) and lane-change mode 768 (bits 8-9 = 3); the
/// embedded simulator applies the same rules with its car-following model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetyChecks {
    /// Cap the commanded speed at the car-following model's safe speed behind the current leader
    /// (SUMO's speed mode bit 0, "regard safe speed"). The safe speed may brake harder than
    /// `a_min`, as SUMO's does when bit 2 is off.
    pub safe_speed: bool,
    /// Carry out a requested lane change only if the vehicle, behind its new leader, and its new
    /// follower, behind it, are at least the standstill gap apart and neither would have to brake
    /// harder than the model's deceleration; otherwise the request is dropped (SUMO's lane-change
    /// mode 768: respect the others' speed and brake gaps, no speed adaptation).
    pub safe_lane_change: bool,
}

impl SafetyChecks {
    /// Both checks on (the safety part of SUMO's default modes for a TraCI-driven vehicle).
    pub fn on() -> Self {
        Self {
            safe_speed: true,
            safe_lane_change: true,
        }
    }

    /// SUMO's speed mode for these checks.
    pub fn sumo_speed_mode(self) -> i32 {
        i32::from(self.safe_speed)
    }

    /// SUMO's lane-change mode for these checks (TraCI requests only; the vehicle makes no changes
    /// of its own).
    pub fn sumo_lane_change_mode(self) -> i32 {
        if self.safe_lane_change { 768 } else { 0 }
    }
}

/// Everything a [`crate::Simulation`] needs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Step length, s (paper and SUMO: 0.1).
    pub dt: f64,
    /// The road.
    pub road: RoadConfig,
    /// Vehicle type of the surrounding traffic.
    pub traffic: VehicleType,
    /// Car-following model of the surrounding traffic.
    pub car_following: CarFollowingKind,
    /// Lane changes of the surrounding traffic.
    pub lane_change: LaneChangeConfig,
    /// Inflow at the road start.
    pub flow: FlowConfig,
    /// The ego vehicle.
    pub ego: EgoConfig,
    /// Neighbours farther than this are reported absent, m.
    pub sensing_range: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            dt: 0.1,
            road: RoadConfig::default(),
            traffic: VehicleType::default(),
            car_following: CarFollowingKind::default(),
            lane_change: LaneChangeConfig::default(),
            flow: FlowConfig::default(),
            ego: EgoConfig::default(),
            sensing_range: 200.0,
        }
    }
}

impl SimConfig {
    /// The car-following model of the traffic, as the simulator runs it.
    pub fn car_follow_model(&self) -> CarFollowModel {
        match self.car_following {
            CarFollowingKind::Krauss => CarFollowModel::Krauss(Krauss::from_vtype(&self.traffic)),
            CarFollowingKind::Idm(idm) => CarFollowModel::Idm(idm),
        }
    }

    /// Checks every field; the error names the first invalid one.
    pub fn validate(&self) -> Result<()> {
        check_range("dt", self.dt, 1e-3, 10.0)?;
        check_range("road.length", self.road.length, 1.0, 1e6)?;
        if self.road.lanes == 0 || self.road.lanes > 16 {
            return Err(invalid(
                "road.lanes",
                format!("must be in 1..=16, got {}", self.road.lanes),
            ));
        }
        check_positive("road.lane_width", self.road.lane_width)?;
        check_positive("road.speed_limit", self.road.speed_limit)?;
        self.traffic.validate()?;
        if let CarFollowingKind::Idm(idm) = &self.car_following {
            idm.validate()?;
        }
        let lc = &self.lane_change;
        check_range("lane_change.politeness", lc.politeness, 0.0, 10.0)?;
        check_range("lane_change.threshold", lc.threshold, 0.0, 100.0)?;
        check_positive("lane_change.max_imposed_braking", lc.max_imposed_braking)?;
        check_range(
            "lane_change.keep_right_bias",
            lc.keep_right_bias,
            0.0,
            100.0,
        )?;
        check_range("lane_change.interval", lc.interval, 0.0, 1e4)?;
        if !self.flow.rate.is_finite() || self.flow.rate < 0.0 {
            return Err(invalid(
                "flow.rate",
                format!("must be finite and >= 0, got {}", self.flow.rate),
            ));
        }
        if self.flow.rate * self.dt > 1.0 {
            return Err(invalid(
                "flow.rate",
                "rate * dt must be at most 1 (one vehicle per step)",
            ));
        }
        check_range("ego.length", self.ego.length, 0.1, 100.0)?;
        if !self.ego.a_min.is_finite() || !self.ego.a_max.is_finite() {
            return Err(invalid("ego.a_min", "acceleration bounds must be finite"));
        }
        if self.ego.a_min >= self.ego.a_max {
            return Err(invalid(
                "ego.a_min",
                format!(
                    "must be < ego.a_max, got a_min {} >= a_max {}",
                    self.ego.a_min, self.ego.a_max
                ),
            ));
        }
        check_positive("sensing_range", self.sensing_range)?;
        Ok(())
    }
}
