//! The Intelligent Driver Model (Treiber, Hennecke, Helbing 2000), integrated with the same
//! semi-implicit Euler update as every other vehicle.

use crate::car_following::{CarFollowing, LeaderInfo};
use crate::error::{Result, check_positive, check_range};

/// IDM parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Idm {
    /// Maximum acceleration `a`, m/s².
    pub accel: f64,
    /// Comfortable deceleration `b`, m/s².
    pub decel: f64,
    /// Standstill bumper-to-bumper gap `s0`, m.
    pub min_gap: f64,
    /// Desired time headway `T`, s.
    pub time_headway: f64,
    /// Acceleration exponent `delta`.
    pub delta: f64,
    /// The model's acceleration is clipped to `[-accel_limit, accel_limit]`, m/s².
    pub accel_limit: f64,
}

impl Idm {
    /// highway-env's `IDMVehicle` constants: `COMFORT_ACC_MAX` 3, `COMFORT_ACC_MIN` -5,
    /// `TIME_WANTED` 1.5 s, `DELTA` 4, `ACC_MAX` 6 as the clip. highway-env measures
    /// `DISTANCE_WANTED = 5 + LENGTH` between vehicle centres; with 5 m cars that is a 5 m
    /// bumper-to-bumper gap, which is what `min_gap` holds here.
    pub fn highway_env() -> Self {
        Self {
            accel: 3.0,
            decel: 5.0,
            min_gap: 5.0,
            time_headway: 1.5,
            delta: 4.0,
            accel_limit: 6.0,
        }
    }

    /// Checks every parameter.
    pub fn validate(&self) -> Result<()> {
        check_positive("car_following.accel", self.accel)?;
        check_positive("car_following.decel", self.decel)?;
        check_range("car_following.min_gap", self.min_gap, 0.0, 1e3)?;
        check_range("car_following.time_headway", self.time_headway, 0.0, 1e2)?;
        check_positive("car_following.delta", self.delta)?;
        check_positive("car_following.accel_limit", self.accel_limit)?;
        Ok(())
    }

    /// The IDM acceleration, clipped to the limit.
    pub fn raw_acceleration(&self, speed: f64, max_speed: f64, leader: Option<&LeaderInfo>) -> f64 {
        let free = 1.0 - (speed / max_speed.max(1e-9)).powf(self.delta);
        let interaction = match leader {
            Some(l) => {
                let dv = speed - l.speed;
                let s_star = self.min_gap
                    + (speed * self.time_headway
                        + speed * dv / (2.0 * (self.accel * self.decel).sqrt()))
                    .max(0.0);
                let s = l.gap.max(1e-3);
                (s_star / s).powi(2)
            }
            None => 0.0,
        };
        (self.accel * (free - interaction)).clamp(-self.accel_limit, self.accel_limit)
    }
}

impl Default for Idm {
    fn default() -> Self {
        Self::highway_env()
    }
}

impl CarFollowing for Idm {
    fn is_stochastic(&self) -> bool {
        false
    }

    fn next_speed(
        &self,
        speed: f64,
        max_speed: f64,
        leader: Option<&LeaderInfo>,
        dt: f64,
        _random: f64,
    ) -> f64 {
        (speed + self.raw_acceleration(speed, max_speed, leader) * dt).max(0.0)
    }

    fn acceleration(
        &self,
        speed: f64,
        max_speed: f64,
        leader: Option<&LeaderInfo>,
        _dt: f64,
    ) -> f64 {
        self.raw_acceleration(speed, max_speed, leader)
    }

    fn insertion_speed(
        &self,
        max_speed: f64,
        leader: Option<&LeaderInfo>,
        _dt: f64,
    ) -> Option<f64> {
        let Some(l) = leader else {
            return Some(max_speed);
        };
        if l.gap < self.min_gap {
            return None;
        }
        // Highest speed whose IDM braking stays comfortable (>= -decel): bisection, only run at
        // insertion time.
        let ok = |v: f64| self.raw_acceleration(v, max_speed, Some(l)) >= -self.decel;
        if ok(max_speed) {
            return Some(max_speed);
        }
        let (mut lo, mut hi) = (0.0, max_speed);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if ok(mid) { lo = mid } else { hi = mid }
        }
        Some(lo)
    }

    fn safe_speed(&self, speed: f64, leader: &LeaderInfo, dt: f64) -> f64 {
        (speed + self.raw_acceleration(speed, f64::INFINITY, Some(leader)) * dt).max(0.0)
    }

    fn min_gap(&self) -> f64 {
        self.min_gap
    }

    fn max_decel(&self) -> f64 {
        self.decel
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn safe_speed_is_free_acceleration_far_away_and_braking_close_up() {
        let m = Idm::highway_env();
        let dt = 0.1;
        // Far away the interaction term vanishes and no desired speed applies: v + a dt.
        let far = LeaderInfo {
            gap: 1e6,
            speed: 10.0,
            decel: 4.5,
        };
        assert!((m.safe_speed(10.0, &far, dt) - (10.0 + m.accel * dt)).abs() < 1e-6);
        // Closing in on a stopped leader 5 m ahead at 15 m/s: it must brake.
        let close = LeaderInfo {
            gap: 5.0,
            speed: 0.0,
            decel: 4.5,
        };
        assert!(m.safe_speed(15.0, &close, dt) < 15.0);
    }

    #[test]
    fn free_road_acceleration_follows_the_formula() {
        let m = Idm::highway_env();
        // a (1 - (v/v0)^4) at v = v0/2: 3 * (1 - 1/16).
        assert!((m.raw_acceleration(10.0, 20.0, None) - 3.0 * 15.0 / 16.0).abs() < 1e-12);
        assert_eq!(m.raw_acceleration(20.0, 20.0, None), 0.0);
    }

    #[test]
    fn standing_behind_standing_leader_at_s0_brakes_exactly_a() {
        let m = Idm::highway_env();
        let l = LeaderInfo {
            gap: 5.0,
            speed: 0.0,
            decel: 5.0,
        };
        // s* = s0, so a = accel * (1 - 0 - 1) = 0 at v = 0; the model neither creeps nor backs off.
        assert_eq!(m.raw_acceleration(0.0, 20.0, Some(&l)), 0.0);
    }
}
