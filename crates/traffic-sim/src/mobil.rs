//! The MOBIL lane-change criterion as a pure function, so that it can be tested by hand.

use crate::config::LaneChangeConfig;

/// The accelerations MOBIL weighs for one candidate lane change, m/s².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MobilCase {
    /// The changer in its current lane.
    pub changer_now: f64,
    /// The changer behind its new leader.
    pub changer_after: f64,
    /// The new follower behind its current leader.
    pub new_follower_now: f64,
    /// The new follower behind the changer.
    pub new_follower_after: f64,
    /// The old follower behind the changer.
    pub old_follower_now: f64,
    /// The old follower behind the changer's current leader.
    pub old_follower_after: f64,
    /// Whether the change is to the left (a higher lane index).
    pub to_left: bool,
}

/// The MOBIL incentive minus the (bias-adjusted) threshold if the change is safe, `None` if the
/// safety criterion forbids it. A change is wanted when the result is positive.
pub fn mobil_advantage(c: &MobilCase, cfg: &LaneChangeConfig) -> Option<f64> {
    if c.new_follower_after < -cfg.max_imposed_braking || c.changer_after < -cfg.max_imposed_braking
    {
        return None;
    }
    let own = c.changer_after - c.changer_now;
    let others =
        (c.new_follower_after - c.new_follower_now) + (c.old_follower_after - c.old_follower_now);
    let bias = if c.to_left {
        cfg.keep_right_bias
    } else {
        -cfg.keep_right_bias
    };
    Some(own + cfg.politeness * others - cfg.threshold - bias)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(changer_now: f64, changer_after: f64, nf_after: f64, to_left: bool) -> MobilCase {
        MobilCase {
            changer_now,
            changer_after,
            new_follower_now: 0.0,
            new_follower_after: nf_after,
            old_follower_now: 0.0,
            old_follower_after: 0.0,
            to_left,
        }
    }

    #[test]
    fn gain_above_threshold_plus_bias_changes_left() {
        let cfg = LaneChangeConfig::default();
        // Gain 0.6 against threshold 0.2 plus left bias 0.3: advantage 0.1.
        let a = mobil_advantage(&case(0.0, 0.6, 0.0, true), &cfg).unwrap();
        assert!((a - 0.1).abs() < 1e-12);
        // Gain 0.3 is not enough to the left, but is to the right (0.3 - 0.2 + 0.3).
        assert!(mobil_advantage(&case(0.0, 0.3, 0.0, true), &cfg).unwrap() < 0.0);
        assert!((mobil_advantage(&case(0.0, 0.3, 0.0, false), &cfg).unwrap() - 0.4).abs() < 1e-12);
        // No gain at all still moves right (keep right), never left.
        assert!(mobil_advantage(&case(0.0, 0.0, 0.0, false), &cfg).unwrap() > 0.0);
        assert!(mobil_advantage(&case(0.0, 0.0, 0.0, true), &cfg).unwrap() < 0.0);
    }

    #[test]
    fn unsafe_braking_of_new_follower_forbids_change() {
        let cfg = LaneChangeConfig::default();
        assert_eq!(mobil_advantage(&case(-3.0, 2.0, -2.5, true), &cfg), None);
        assert!(mobil_advantage(&case(-3.0, 2.0, -1.9, true), &cfg).is_some());
    }

    #[test]
    fn politeness_weighs_the_others() {
        let cfg = LaneChangeConfig {
            politeness: 0.5,
            ..LaneChangeConfig::default()
        };
        let mut c = case(0.0, 1.0, -1.0, false);
        c.old_follower_after = 0.4;
        // 1.0 + 0.5 * (-1.0 + 0.4) - 0.2 + 0.3 = 0.8
        assert!((mobil_advantage(&c, &cfg).unwrap() - 0.8).abs() < 1e-12);
    }
}
