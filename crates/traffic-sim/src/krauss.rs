//! SUMO's Krauss car-following model, exactly as SUMO 1.28 computes it with the default
//! semi-implicit Euler update (`MSCFModel_Krauss` with `MSCFModel::finalizeSpeed`).
//!
//! The functions mirror SUMO's C++ operation by operation (including the order of floating-point
//! operations) so that a platoon with `sigma = 0` reproduces SUMO's output to rounding; see
//! `tests/krauss_reference.rs`, which checks every step of `sumo_krauss_platoon.csv`.

use crate::car_following::{CarFollowing, LeaderInfo};
use crate::config::VehicleType;

/// SUMO's `NUMERICAL_EPS`.
pub const NUMERICAL_EPS: f64 = 0.001;
/// SUMO's `EMERGENCY_DECEL_AMPLIFIER`.
pub const EMERGENCY_DECEL_AMPLIFIER: f64 = 1.2;

/// Parameters of the Krauss model (SUMO's vType attributes of the same names).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Krauss {
    /// Maximum acceleration `accel`, m/s².
    pub accel: f64,
    /// Comfortable (maximum regular) deceleration `decel`, m/s².
    pub decel: f64,
    /// Physical limit `emergencyDecel`, m/s².
    pub emergency_decel: f64,
    /// Desired time headway `tau`, s.
    pub tau: f64,
    /// Driver imperfection `sigma` in [0, 1].
    pub sigma: f64,
    /// Standstill gap `minGap`, m.
    pub min_gap: f64,
}

impl Krauss {
    /// The Krauss parameters of a vehicle type.
    pub fn from_vtype(vt: &VehicleType) -> Self {
        Self {
            accel: vt.accel,
            decel: vt.decel,
            emergency_decel: vt.emergency_decel,
            tau: vt.tau,
            sigma: vt.sigma,
            min_gap: vt.min_gap,
        }
    }

    /// `MSCFModel::maximumSafeFollowSpeed`: the highest speed from which the vehicle can still stop
    /// behind a leader that brakes at `max(decel, leader_decel)`. `gap` has minGap subtracted.
    pub fn max_safe_follow_speed(
        &self,
        gap: f64,
        speed: f64,
        leader_speed: f64,
        leader_decel: f64,
        dt: f64,
        on_insertion: bool,
    ) -> f64 {
        let mut x = if gap >= 0.0 {
            stop_speed_euler(
                gap + brake_gap(leader_speed, self.decel.max(leader_decel), dt),
                self.decel,
                self.tau,
                dt,
            )
        } else {
            (speed - self.emergency_decel * dt).max(0.0)
        };
        if self.decel != self.emergency_decel && !on_insertion {
            let orig_safe_decel = (speed - x) / dt;
            if orig_safe_decel > self.decel + NUMERICAL_EPS {
                let mut safe_decel = EMERGENCY_DECEL_AMPLIFIER
                    * self.emergency_deceleration(gap, speed, leader_speed, leader_decel);
                safe_decel = safe_decel.max(self.decel);
                safe_decel = safe_decel.min(orig_safe_decel);
                x = (speed - safe_decel * dt).max(0.0);
            }
        }
        x
    }

    /// `MSCFModel::calculateEmergencyDeceleration`: the deceleration that avoids a collision when
    /// regular braking is not enough (case 1: the leader's braking distance helps; case 2: not).
    fn emergency_deceleration(
        &self,
        gap: f64,
        speed: f64,
        leader_speed: f64,
        leader_decel: f64,
    ) -> f64 {
        // The reference README (SUMO 1.28) gives `decel` for a non-positive gap.
        if gap <= 0.0 {
            return self.decel;
        }
        let leader_brake_dist = 0.5 * leader_speed * leader_speed / leader_decel;
        let b1 = 0.5 * speed * speed / (gap + leader_brake_dist);
        if b1 <= leader_decel {
            return b1;
        }
        0.5 * (speed * speed - leader_speed * leader_speed) / gap
    }

    /// `MSCFModel_Krauss::followSpeed` for the semi-implicit Euler update: `min(vsafe, v + a dt)`.
    pub fn follow_speed(&self, speed: f64, leader: &LeaderInfo, dt: f64) -> f64 {
        let free = speed + self.accel * dt;
        // Far-leader shortcut, exact: the Euler stop speed of a net gap `g` is at least `v`
        // whenever `g - eps >= v^2 / (2 decel) + tau v` (writing v = n b dt + r as SUMO does, the
        // gap it needs is v^2/(2b) + tau v - r^2/(2b) - n b dt^2/2), and the leader's brake gap
        // only adds to `g`. Then vsafe >= v + a dt, the emergency branch cannot fire and the
        // result is `v + a dt` bit for bit. The margin covers rounding in the bound.
        let net = leader.gap - self.min_gap;
        if free >= 0.0 && net - NUMERICAL_EPS > free * (free / (2.0 * self.decel) + self.tau) + 1e-6
        {
            return free;
        }
        self.follow_speed_full(speed, leader, dt)
    }

    /// [`Krauss::follow_speed`] without the far-leader shortcut.
    fn follow_speed_full(&self, speed: f64, leader: &LeaderInfo, dt: f64) -> f64 {
        CarFollowing::safe_speed(self, speed, leader, dt).min(speed + self.accel * dt)
    }

    /// The planned speed `vPos`: the follow speed behind `leader`, or free acceleration.
    fn planned_speed(&self, speed: f64, leader: Option<&LeaderInfo>, dt: f64) -> f64 {
        match leader {
            Some(l) => self.follow_speed(speed, l, dt),
            None => speed + self.accel * dt,
        }
    }

    /// `MSCFModel::finalizeSpeed` + `MSCFModel_Krauss::patchSpeedBeforeLC`: bounds the planned
    /// speed `v_pos` and applies dawdling with the uniform draw `random` in [0, 1).
    pub fn finalize_speed(
        &self,
        old_v: f64,
        v_pos: f64,
        max_speed: f64,
        dt: f64,
        random: f64,
    ) -> f64 {
        let v_min_emergency = (old_v - self.emergency_decel * dt).max(0.0);
        let v_min = (old_v - self.decel * dt)
            .max(0.0)
            .min(v_pos.max(v_min_emergency));
        let a_max = (max_speed - old_v) / dt;
        let v_max = (old_v + a_max * dt).min(old_v + self.accel * dt).min(v_pos);
        let v_max = v_min.max(v_max);
        v_min.max(self.dawdle(v_max, random, dt))
    }

    /// `MSCFModel_Krauss::dawdle2` (semi-implicit Euler branch).
    fn dawdle(&self, speed: f64, random: f64, dt: f64) -> f64 {
        if self.sigma == 0.0 {
            return speed.max(0.0);
        }
        // SUMO compares a speed with an acceleration here; kept as SUMO has it.
        let reduced = if speed < self.accel {
            speed - self.sigma * speed * random * dt
        } else {
            speed - self.sigma * self.accel * random * dt
        };
        reduced.max(0.0)
    }
}

/// `f64::floor` without the libm call it compiles to on baseline x86-64 (no SSE4.1 `roundsd`),
/// where it was a tenth of the simulator's time. Identical to `f64::floor` for every finite value
/// below 2^52 in magnitude (the truncation is then exact); others go to `f64::floor`.
#[inline]
fn floor(x: f64) -> f64 {
    if x.abs() < 4_503_599_627_370_496.0 {
        let t = x as i64 as f64;
        if t > x { t - 1.0 } else { t }
    } else {
        x.floor()
    }
}

/// `MSCFModel::brakeGap` for the semi-implicit Euler update and zero headway: the distance covered
/// while braking from `speed` with `decel` in whole steps of `dt`.
pub fn brake_gap(speed: f64, decel: f64, dt: f64) -> f64 {
    let speed_reduction = decel * dt;
    let steps = floor(speed / speed_reduction);
    (steps * speed - speed_reduction * steps * (steps + 1.0) / 2.0) * dt
}

/// `MSCFModel::maximumSafeStopSpeedEuler`: the highest speed from which a vehicle braking with
/// `decel` in whole steps stops within `gap`, keeping the headway `tau`.
pub fn stop_speed_euler(gap: f64, decel: f64, tau: f64, dt: f64) -> f64 {
    let g = gap - NUMERICAL_EPS;
    if g < 0.0 {
        return 0.0;
    }
    let b = decel * dt;
    let t = tau;
    let s = dt;
    let n = floor(
        0.5 - ((t + ((s * s) + (4.0 * ((s * ((2.0 * g / b) - t)) + (t * t)))).sqrt() * -0.5) / s),
    );
    let h = 0.5 * n * (n - 1.0) * b * s + n * b * t;
    let r = (g - h) / (n * s + t);
    n * b + r
}

#[cfg(test)]
mod floor_tests {
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn floor_matches_std(x in prop::num::f64::ANY) {
            let (a, b) = (super::floor(x), x.floor());
            prop_assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()) || (a == 0.0 && b == 0.0), "{x}: {a} vs {b}");
        }

        #[test]
        fn far_leader_shortcut_is_exact(
            gap in 0.0f64..400.0,
            speed in 0.0f64..40.0,
            leader_speed in 0.0f64..40.0,
            decel in prop::sample::select(vec![4.5f64, 3.0, 7.5]),
            leader_decel in prop::sample::select(vec![4.5f64, 2.0, 9.0]),
            tau in prop::sample::select(vec![1.0f64, 0.5, 1.6]),
            near in -3.0f64..3.0,
        ) {
            let k = super::Krauss { decel, tau, ..super::Krauss::from_vtype(&crate::config::VehicleType::default()) };
            // Uniform gaps, and gaps within 3 m of where the shortcut starts.
            let free = speed + k.accel * 0.1;
            let edge = k.min_gap + free * (free / (2.0 * decel) + tau) + near;
            for gap in [gap, edge] {
                let l = crate::car_following::LeaderInfo { gap, speed: leader_speed, decel: leader_decel };
                prop_assert_eq!(k.follow_speed(speed, &l, 0.1).to_bits(), k.follow_speed_full(speed, &l, 0.1).to_bits());
            }
        }

        #[test]
        fn floor_matches_std_in_the_range_used(x in -1e6f64..1e6) {
            prop_assert_eq!(super::floor(x), x.floor());
        }
    }
}

impl CarFollowing for Krauss {
    fn is_stochastic(&self) -> bool {
        self.sigma > 0.0
    }

    fn next_speed(
        &self,
        speed: f64,
        max_speed: f64,
        leader: Option<&LeaderInfo>,
        dt: f64,
        random: f64,
    ) -> f64 {
        let v_pos = self.planned_speed(speed, leader, dt);
        self.finalize_speed(speed, v_pos, max_speed, dt, random)
    }

    fn acceleration(
        &self,
        speed: f64,
        max_speed: f64,
        leader: Option<&LeaderInfo>,
        dt: f64,
    ) -> f64 {
        let v_pos = self.planned_speed(speed, leader, dt);
        let v = v_pos
            .min(max_speed)
            .max((speed - self.emergency_decel * dt).max(0.0));
        (v - speed) / dt
    }

    fn insertion_speed(&self, max_speed: f64, leader: Option<&LeaderInfo>, dt: f64) -> Option<f64> {
        let Some(l) = leader else {
            return Some(max_speed);
        };
        let net = l.gap - self.min_gap;
        if net < 0.0 {
            return None;
        }
        let v = self.max_safe_follow_speed(net, max_speed, l.speed, l.decel, dt, true);
        Some(v.min(max_speed))
    }

    fn safe_speed(&self, speed: f64, leader: &LeaderInfo, dt: f64) -> f64 {
        self.max_safe_follow_speed(
            leader.gap - self.min_gap,
            speed,
            leader.speed,
            leader.decel,
            dt,
            false,
        )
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
    fn brake_gap_matches_hand_sum() {
        // 10 m/s braking 4.5 m/s² in 0.1 s steps: speeds 9.55, 9.10, ..., 0.1 (22 steps), each
        // covered for 0.1 s: 0.1 * sum_{k=1}^{22} (10 - 0.45 k).
        let by_hand: f64 = (1..=22).map(|k| 0.1 * (10.0 - 0.45 * k as f64)).sum();
        assert!((brake_gap(10.0, 4.5, 0.1) - by_hand).abs() < 1e-12);
        assert_eq!(brake_gap(0.0, 4.5, 0.1), 0.0);
    }

    #[test]
    fn stop_speed_stops_within_gap() {
        // Braking from vsafe by 0.45 m/s per step after one reaction headway must fit the gap.
        for &gap in &[0.5, 3.0, 17.5, 60.0, 250.0] {
            let v = stop_speed_euler(gap, 4.5, 1.0, 0.1);
            assert!(v > 0.0);
            // Distance: tau * v (headway) plus the Euler braking distance.
            let dist = v * 1.0 + brake_gap(v, 4.5, 0.1);
            assert!(dist <= gap + 1e-9, "gap {gap}: v {v} needs {dist}");
        }
        assert_eq!(stop_speed_euler(0.0005, 4.5, 1.0, 0.1), 0.0);
    }

    #[test]
    fn free_vehicle_accelerates_to_the_speed_limit() {
        let k = Krauss {
            accel: 2.6,
            decel: 4.5,
            emergency_decel: 9.0,
            tau: 1.0,
            sigma: 0.0,
            min_gap: 2.5,
        };
        assert!((k.next_speed(10.0, 13.89, None, 0.1, 0.0) - 10.26).abs() < 1e-12);
        assert_eq!(k.next_speed(13.8, 13.89, None, 0.1, 0.0), 13.89);
    }

    #[test]
    fn emergency_branch_by_hand() {
        // v = 10 m/s, 5 m net gap to a standing leader. stopSpeed(4.999): n = 8,
        // h = 0.5*8*7*0.45*0.1 + 8*0.45 = 4.86, vsafe = 3.6 + 0.139/1.8 = 3.6772: braking 63 m/s²
        // is needed, so the emergency branch runs: b1 = 100/10 = 10 > 4.5, case 2 gives
        // (100 - 0)/10 = 10, amplified to 12 -> x = 10 - 1.2 = 8.8. finalizeSpeed then bounds it by
        // emergencyDecel: max(8.8, 10 - 0.9) = 9.1.
        let k = Krauss {
            accel: 2.6,
            decel: 4.5,
            emergency_decel: 9.0,
            tau: 1.0,
            sigma: 0.0,
            min_gap: 2.5,
        };
        assert!((stop_speed_euler(5.0, 4.5, 1.0, 0.1) - (3.6 + 0.139 / 1.8)).abs() < 1e-12);
        assert!((k.max_safe_follow_speed(5.0, 10.0, 0.0, 4.5, 0.1, false) - 8.8).abs() < 1e-12);
        let l = LeaderInfo {
            gap: 7.5,
            speed: 0.0,
            decel: 4.5,
        };
        assert!((k.next_speed(10.0, 13.89, Some(&l), 0.1, 0.0) - 9.1).abs() < 1e-12);
    }

    #[test]
    fn dawdling_reduces_by_at_most_sigma_accel_dt() {
        let k = Krauss {
            accel: 2.6,
            decel: 4.5,
            emergency_decel: 9.0,
            tau: 1.0,
            sigma: 0.5,
            min_gap: 2.5,
        };
        let v = k.next_speed(13.89, 13.89, None, 0.1, 0.999_999);
        assert!((v - (13.89 - 0.5 * 2.6 * 0.999_999 * 0.1)).abs() < 1e-12);
        // Below accel (a SUMO quirk: a speed compared with an acceleration) the cut scales with v.
        let v = k.next_speed(1.0, 13.89, None, 0.1, 0.5);
        assert!((v - (1.26 - 0.5 * 1.26 * 0.5 * 0.1)).abs() < 1e-12);
    }
}
