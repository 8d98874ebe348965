//! The paper's reward, eqs. (13)-(16) with Table 1, and the single place where its terms are
//! scaled, so that the MPC cost (eq. 22) is built from the very same weights and scale.
//!
//! Per step:
//! `r = -scale * (w1 |d_p - d_safe| + w2 |d_f - d_safe| + w3 |v_ego - v_safe| + w4 |jerk|
//!                + w0 |y(t-1) - y(t)|) + R_collision`.
//!
//! Choices where the paper is silent:
//! - **Scale.** The paper's episode rewards (about -30 over about 700 steps) cannot come from raw
//!   metres: an ordinary following state costs about 5 per step raw, -3500 per episode. We keep
//!   the paper's relative weights exactly and multiply the whole (non-collision) reward by one
//!   factor, [`RewardConfig::scale`] = `dt / d_safe` = 0.004: each error is measured in units
//!   of `d_safe` and integrated over time in seconds, and an ordinary episode lands at a few tens,
//!   the paper's order. A single factor leaves the MPC optimum unchanged (its cost is the same factor
//!   times eq. 22) and keeps reward and cost on one scale.
//! - **Jerk in units of one step.** The jerk term is `w4 |jerk| * jerk_scale` with `jerk_scale =
//!   dt` (the change of acceleration per step). On raw m/s³ the paper's `w4 = 0.5` makes the
//!   N = 5 MPC hold any braking it has started: releasing 1 m/s² costs `0.5 * 10 = 5` in jerk
//!   against a speed gain worth about 1 over the horizon, so in closed loop it brakes to a crawl
//!   behind the 12.89 m/s leader (measured: 3 m/s average). Reward and MPC use the same factor.
//! - **Absent or far neighbours.** A gap enters the tracking terms as `min(gap, d_safe + gap_cap)`
//!   (`gap_cap` 25 m): beyond 50 m a leader is "far enough" and every farther gap costs the same.
//!   Without the cap an empty lane ahead (gap = the sensing range) would cost more than a close
//!   leader. The MPC gets the same capped gaps ([`crate::env::Observation::mpc_states`]).
//! - **Lane-change penalty.** `R_act` is skipped when the gap to the preceding vehicle before the
//!   change satisfied the ACC spacing (`d_p >= d_safe`), as the paper says.
//! - **Collision.** `R_collision = -200`, unscaled (the paper's value), on the colliding step.
//!
//! Differences the paper itself has between reward and MPC cost: the MPC does not cost the
//! follower in the current lane (`current_lane_w2 = 0`), has no lane-change penalty, and has its
//! soft minimum-gap term (`rho`, scaled with the same factor).

use serde::{Deserialize, Serialize};
use tlacc_mpc::{CostWeights, MpcConfig, TlaccConfig};

use crate::error::{Result, invalid};

/// Reward weights and scaling.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RewardConfig {
    /// `w1..w4`, `d_safe`, `v_safe`: shared with the MPC cost.
    pub weights: CostWeights,
    /// Lane-change penalty weight `w0` (per metre of lateral move).
    pub w0: f64,
    /// Collision reward.
    pub collision: f64,
    /// Factor on every non-collision term (and on the MPC cost).
    pub scale: f64,
    /// Gaps beyond `d_safe + gap_cap` cost as much as `d_safe + gap_cap`, m.
    pub gap_cap: f64,
    /// Factor on `|jerk|` before `w4` (s): 0.1 measures jerk as the change of acceleration per
    /// 0.1 s step. See the module docs for why raw m/s³ do not work.
    pub jerk_scale: f64,
    /// Skip the lane-change penalty when the gap to the preceding vehicle was at least `d_safe`.
    pub skip_change_penalty_at_acc_spacing: bool,
}

impl Default for RewardConfig {
    fn default() -> Self {
        let weights = CostWeights::default();
        Self {
            weights,
            w0: 3.13,
            collision: -200.0,
            scale: 0.1 / weights.d_safe,
            gap_cap: 25.0,
            jerk_scale: 0.1,
            skip_change_penalty_at_acc_spacing: true,
        }
    }
}

/// The parts of one step's reward, for logging.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RewardTerms {
    /// `-scale * w0 |dy|` (or 0 when skipped).
    pub lane_change: f64,
    /// `-scale * (w1 |d_p - d_safe| + w2 |d_f - d_safe| + w3 |v - v_safe|)`.
    pub tracking: f64,
    /// `-scale * w4 |jerk|`.
    pub jerk: f64,
    /// The collision reward or 0.
    pub collision: f64,
}

impl RewardTerms {
    /// The total reward.
    pub fn total(&self) -> f64 {
        self.lane_change + self.tracking + self.jerk + self.collision
    }
}

impl RewardConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        self.weights
            .validate()
            .map_err(|e| invalid("reward.weights", e.to_string()))?;
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if !ok(self.w0) {
            return Err(invalid(
                "reward.w0",
                format!("must be finite and >= 0, got {}", self.w0),
            ));
        }
        if !self.collision.is_finite() {
            return Err(invalid("reward.collision", "must be finite"));
        }
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return Err(invalid(
                "reward.scale",
                format!("must be finite and > 0, got {}", self.scale),
            ));
        }
        if !ok(self.jerk_scale) {
            return Err(invalid(
                "reward.jerk_scale",
                format!("must be finite and >= 0, got {}", self.jerk_scale),
            ));
        }
        if !ok(self.gap_cap) {
            return Err(invalid(
                "reward.gap_cap",
                format!("must be finite and >= 0, got {}", self.gap_cap),
            ));
        }
        Ok(())
    }

    /// A gap as it enters the tracking terms (and the MPC): capped at `d_safe + gap_cap`.
    pub fn effective_gap(&self, gap: f64) -> f64 {
        gap.min(self.weights.d_safe + self.gap_cap)
    }

    /// The reward of one step.
    ///
    /// `d_p`, `d_f` are the gaps in the ego's lane after the step, `d_p_before` the gap to the
    /// preceding vehicle before it, `dy` the lateral move.
    #[allow(clippy::too_many_arguments)]
    pub fn terms(
        &self,
        d_p: f64,
        d_f: f64,
        v: f64,
        jerk: f64,
        dy: f64,
        d_p_before: f64,
        collided: bool,
    ) -> RewardTerms {
        let w = &self.weights;
        let tracking = w.w1 * (self.effective_gap(d_p) - w.d_safe).abs()
            + w.w2 * (self.effective_gap(d_f) - w.d_safe).abs()
            + w.w3 * (v - w.v_safe).abs();
        let skip = self.skip_change_penalty_at_acc_spacing && d_p_before >= w.d_safe;
        let change = if skip { 0.0 } else { self.w0 * dy.abs() };
        RewardTerms {
            lane_change: -self.scale * change,
            tracking: -self.scale * tracking,
            jerk: -self.scale * w.w4 * self.jerk_scale * jerk.abs(),
            collision: if collided { self.collision } else { 0.0 },
        }
    }

    /// The MPC configuration on the reward's scale: the same weights, every cost term (the soft
    /// gap penalty `rho` included) multiplied by [`RewardConfig::scale`], at step `dt`, with the
    /// ego's acceleration bounds.
    pub fn mpc_config(&self, base: &MpcConfig, dt: f64, a_min: f64, a_max: f64) -> MpcConfig {
        let s = self.scale;
        let w = &self.weights;
        MpcConfig {
            ts: dt,
            weights: CostWeights {
                w1: w.w1 * s,
                w2: w.w2 * s,
                w3: w.w3 * s,
                // The jerk term carries `jerk_scale` in the reward; without it here the MPC's
                // jerk weight is 10x the reward's and the N = 5 MPC brakes to a crawl.
                w4: w.w4 * self.jerk_scale * s,
                ..*w
            },
            current_lane_w2: base.current_lane_w2 * s,
            rho: base.rho * s,
            a_min,
            a_max,
            ..*base
        }
    }

    /// TLACC's configuration on the reward's scale: the MPC as [`RewardConfig::mpc_config`] and
    /// the threshold `j_th`, given in the paper's raw cost units (0.8), times the same factor so
    /// that it means on the scaled cost what it meant on raw metres.
    pub fn tlacc_config(&self, base: &TlaccConfig, dt: f64, a_min: f64, a_max: f64) -> TlaccConfig {
        TlaccConfig {
            mpc: self.mpc_config(&base.mpc, dt, a_min, a_max),
            j_th: base.j_th * self.scale,
            ..*base
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regression_mpc_jerk_weight_carries_jerk_scale() {
        // The reward charges scale * w4 * jerk_scale * |jerk|; the MPC must charge the same.
        let r = RewardConfig::default();
        let m = r.mpc_config(&MpcConfig::default(), 0.1, -4.5, 2.6);
        assert!(
            (m.weights.w4 - 0.004 * 0.5 * 0.1).abs() < 1e-15,
            "{}",
            m.weights.w4
        );
        assert!((m.weights.w1 - 0.004 * 0.5).abs() < 1e-15);
    }

    #[test]
    fn terms_by_hand() {
        let r = RewardConfig::default();
        // d_p 30 (5 off), d_f 20 (5 off), v 12.89 (1 off), jerk 20, no move:
        // raw = 0.5*5 + 0.4*5 + 0.72*1 = 5.22, jerk 0.5*20*0.1 = 1; scale 0.004.
        let t = r.terms(30.0, 20.0, 12.89, 20.0, 0.0, 30.0, false);
        assert!((t.tracking + 0.004 * 5.22).abs() < 1e-12);
        assert!((t.jerk + 0.004).abs() < 1e-12);
        assert_eq!(t.lane_change, 0.0);
        // A 3.2 m lane change behind a close leader (10 m < 25 m) pays w0 * 3.2 * scale ...
        let t = r.terms(30.0, 20.0, 13.89, 0.0, 3.2, 10.0, false);
        assert!((t.lane_change + 0.004 * 3.13 * 3.2).abs() < 1e-12);
        // ... but not when the ACC spacing was satisfied.
        assert_eq!(
            r.terms(30.0, 20.0, 13.89, 0.0, 3.2, 40.0, false)
                .lane_change,
            0.0
        );
        // Collision adds -200 unscaled.
        assert_eq!(
            r.terms(25.0, 25.0, 13.89, 0.0, 0.0, 25.0, true).total(),
            -200.0
        );
    }

    #[test]
    fn far_gaps_are_capped() {
        let r = RewardConfig::default();
        let far = r.terms(200.0, 25.0, 13.89, 0.0, 0.0, 200.0, false);
        let at_cap = r.terms(50.0, 25.0, 13.89, 0.0, 0.0, 50.0, false);
        assert_eq!(far, at_cap);
        assert!((far.tracking + 0.004 * 0.5 * 25.0).abs() < 1e-12);
    }

    #[test]
    fn mpc_cost_is_the_reward_scale_times_eq22() {
        let r = RewardConfig::default();
        let m = r.mpc_config(&MpcConfig::default(), 0.1, -4.5, 2.6);
        assert!((m.weights.w1 - 0.5 * 0.004).abs() < 1e-15);
        assert!((m.rho - 100.0 * 0.004).abs() < 1e-12);
        assert_eq!(m.weights.d_safe, 25.0);
        assert_eq!(m.current_lane_w2, 0.0);
        // The threshold given on raw cost (the paper's 0.8) is multiplied by the same 0.004.
        let base = TlaccConfig {
            j_th: 0.8,
            ..TlaccConfig::default()
        };
        let t = r.tlacc_config(&base, 0.1, -4.5, 2.6);
        assert!((t.j_th - 0.0032).abs() < 1e-12, "{}", t.j_th);
    }
}
