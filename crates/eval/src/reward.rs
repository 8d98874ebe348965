//! The paper's reward, eqs. (13)-(16) with Table 1, and the single place where its terms are
//! scaled, so that the MPC cost (eq. 22) is built from the very same weights and scale.
//!
//! Per step:
//! `r = -scale * (w1 |d_p - d_safe| + w2 |d_f - d_safe| + w3 |v_ego - v_safe| + w4 |jerk|
//!                + w0 |y(t-1) - y(t)|) + R_collision`.
//!
//! Choices where the paper is silent:
//! - **Scale.** The paper's episode rewards (about -30 over about 700 steps) cannot come from raw
//!   metres. We keep the paper's relative weights exactly and multiply the whole (non-collision)
//!   reward by one factor per second of simulated time, [`RewardConfig::scale_per_s`] (a step of
//!   `dt` gets `scale_per_s * dt`). A single factor leaves the MPC's decisions unchanged (its cost
//!   and `J_th` carry the same factor), so it cannot be calibrated on the MPC's behaviour; it is
//!   calibrated on the MPC's *cost*: at the default 4.45 /s, TLACC's mean episode cost at
//!   0.11 veh/s is the paper's -38.46. That also keeps the collision reward (-200, unscaled) and
//!   Table 2's entropy temperature in the proportion to the tracking costs the paper had.
//! - **Jerk in units of one step.** The jerk term is `w4 |jerk| * jerk_scale` with `jerk_scale =
//!   dt` by default (the change of acceleration per step). On raw m/s³ the paper's `w4 = 0.5`
//!   makes the N = 5 MPC hold any braking it has started: releasing 1 m/s² costs `0.5 * 10 = 5`
//!   in jerk against a speed gain worth about 1 over the horizon, so in closed loop it brakes to
//!   a crawl behind the 12.89 m/s leader (measured: 3 m/s average). Reward and MPC use the same
//!   factor.
//! - **Absent or far neighbours** ([`GapCost`]). Eq. (15) as written charges `|d - d_safe|`, so
//!   a far or absent neighbour (gap = the 200 m sensing range) costs more than a close one, and a
//!   free lane never looks better than following. The readings: [`GapCost::ShortfallOnly`] (the
//!   default: only a gap shorter than `d_safe` costs), [`GapCost::Capped`] (`min(gap, d_safe +
//!   gap_cap)`, the reading of the first sessions, `configs/eval/capped-gaps.toml`) and
//!   [`GapCost::Uncapped`] (eq. 15 literally, on the sensed gap). The MPC gets the same reading
//!   ([`RewardConfig::mpc_config`], [`crate::env::Observation::mpc_states`]).
//!   results/README.md, "Calibration on the MPC", has the evidence for the default.
//! - **Lane-change penalty.** `R_act` is charged on every change by default; the paper's "not
//!   computed when the distance to the preceding vehicle satisfies the ACC spacing" is
//!   [`RewardConfig::skip_change_penalty_at_acc_spacing`] (`d_p >= d_safe` before the change).
//!   results/README.md, "Readings only the learner feels", gives the argument.
//! - **Collision.** `R_collision = -200`, unscaled (the paper's value), on the colliding step.
//!
//! Differences the paper itself has between reward and MPC cost: the MPC does not cost the
//! follower in the current lane (`current_lane_w2 = 0`), has no lane-change penalty, and has its
//! soft minimum-gap term (`rho`, scaled with the same factor).

use serde::{Deserialize, Serialize};
use tlacc_mpc::{CostWeights, GapCost as MpcGapCost, MpcConfig, TlaccConfig};

use crate::error::{Result, invalid};

/// How a gap to a neighbour enters the tracking terms (eq. 15) and the MPC cost (eq. 22).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GapCost {
    /// `w max(0, d_safe - gap)`: only a gap shorter than `d_safe` costs; a neighbour farther
    /// away, or none, is "far enough" (the default).
    #[default]
    ShortfallOnly,
    /// `w |min(gap, d_safe + gap_cap) - d_safe|`: eq. (15) with every gap beyond `d_safe +
    /// gap_cap` costing as much as that (the first sessions' reading).
    Capped,
    /// `w |gap - d_safe|` on the sensed gap (an absent neighbour at the sensing range), eq. (15)
    /// as written.
    Uncapped,
}

/// Reward weights and scaling.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardConfig {
    /// `w1..w4`, `d_safe`, `v_safe`: shared with the MPC cost.
    pub weights: CostWeights,
    /// Lane-change penalty weight `w0` (per metre of lateral move).
    pub w0: f64,
    /// Collision reward.
    pub collision: f64,
    /// Factor on every non-collision term (and on the MPC cost) per second of simulated time: a
    /// step of `dt` is charged `scale_per_s * dt` times its raw cost. Default 4.45 /s, at which
    /// TLACC's mean episode cost at 0.11 veh/s equals the paper's MPC cost (-38.46;
    /// results/README.md, "Calibration on the MPC"). The first sessions' `1 / d_safe` = 0.04 /s
    /// measured each error in units of `d_safe` per second.
    pub scale_per_s: f64,
    /// How gaps to neighbours are costed.
    pub gap_cost: GapCost,
    /// With [`GapCost::Capped`]: gaps beyond `d_safe + gap_cap` cost as much as `d_safe +
    /// gap_cap`, m. `ShortfallOnly` also feeds the MPC gaps capped here: a gap that far above
    /// `d_safe` cannot reach it within the horizon, so this is exact without a terminal cost;
    /// with one (`terminal_lookahead_s` T) it stays exact while `gap_cap` exceeds what the ego
    /// can close in the horizon plus T/2 seconds at its closing speed.
    pub gap_cap: f64,
    /// Factor on `|jerk|` before `w4`, s; `None` (the default): `dt`, which measures jerk as the
    /// change of acceleration per step. See the module docs for why raw m/s³ do not work.
    pub jerk_scale: Option<f64>,
    /// Skip the lane-change penalty when the gap to the preceding vehicle was at least `d_safe`
    /// before the change (the paper's sentence read literally). Default `false`.
    pub skip_change_penalty_at_acc_spacing: bool,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            weights: CostWeights::default(),
            w0: 3.13,
            collision: -200.0,
            scale_per_s: 4.45,
            gap_cost: GapCost::ShortfallOnly,
            gap_cap: 25.0,
            jerk_scale: None,
            skip_change_penalty_at_acc_spacing: false,
        }
    }
}

/// What one step's reward is computed from.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepQuantities {
    /// Gap to the preceding vehicle in the ego's lane after the step, m.
    pub d_p: f64,
    /// Gap to the following vehicle in the ego's lane after the step, m.
    pub d_f: f64,
    /// Ego speed after the step, m/s.
    pub v: f64,
    /// Ego jerk over the step, m/s³.
    pub jerk: f64,
    /// Lateral move over the step, m (a lane width when the ego changed lanes).
    pub dy: f64,
    /// Gap to the preceding vehicle before the step, m.
    pub d_p_before: f64,
    /// The ego collided in the step.
    pub collided: bool,
    /// Step length, s.
    pub dt: f64,
}

/// The parts of one step's reward, for logging.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RewardTerms {
    /// `-scale * w0 |dy|` (or 0 when skipped).
    pub lane_change: f64,
    /// `-scale * (w1 |d_p - d_safe| + w2 |d_f - d_safe| + w3 |v - v_safe|)`, computed as one sum
    /// (the total is this, not the sum of its three parts below, which differ from it by
    /// rounding only).
    pub tracking: f64,
    /// The leader-gap part of `tracking`, `-scale * w1 f(d_p)`.
    pub leader_gap: f64,
    /// The follower-gap part, `-scale * w2 f(d_f)`.
    pub follower_gap: f64,
    /// The speed part, `-scale * w3 |v - v_safe|`.
    pub speed: f64,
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

/// An episode's reward summed term by term: the six terms of eqs. (13)-(16). Their sum is the
/// episode's total reward (to rounding, 1e-9 over an episode).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TermSums {
    /// Gap to the leader in the ego's lane, `w1`.
    pub leader_gap: f64,
    /// Gap to the follower in the ego's lane, `w2`.
    pub follower_gap: f64,
    /// Speed error, `w3`.
    pub speed: f64,
    /// Jerk, `w4`.
    pub jerk: f64,
    /// Lane changes, `w0`.
    pub lane_change: f64,
    /// The collision reward.
    pub collision: f64,
}

impl TermSums {
    /// The six terms' names, in the order of [`TermSums::values`].
    pub const NAMES: [&'static str; 6] = [
        "leader_gap",
        "follower_gap",
        "speed",
        "jerk",
        "lane_change",
        "collision",
    ];

    /// Adds one step's terms.
    pub fn add(&mut self, t: &RewardTerms) {
        self.leader_gap += t.leader_gap;
        self.follower_gap += t.follower_gap;
        self.speed += t.speed;
        self.jerk += t.jerk;
        self.lane_change += t.lane_change;
        self.collision += t.collision;
    }

    /// The six sums in [`TermSums::NAMES`]' order.
    pub fn values(&self) -> [f64; 6] {
        [
            self.leader_gap,
            self.follower_gap,
            self.speed,
            self.jerk,
            self.lane_change,
            self.collision,
        ]
    }

    /// Their sum.
    pub fn total(&self) -> f64 {
        self.values().iter().sum()
    }

    /// The mean of each term over `sums`.
    pub fn mean<'a>(sums: impl IntoIterator<Item = &'a TermSums>) -> TermSums {
        let (mut acc, mut n) = ([0.0; 6], 0usize);
        for s in sums {
            for (a, v) in acc.iter_mut().zip(s.values()) {
                *a += v;
            }
            n += 1;
        }
        let [
            leader_gap,
            follower_gap,
            speed,
            jerk,
            lane_change,
            collision,
        ] = acc.map(|v| v / n.max(1) as f64);
        TermSums {
            leader_gap,
            follower_gap,
            speed,
            jerk,
            lane_change,
            collision,
        }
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
        if !(self.scale_per_s.is_finite() && self.scale_per_s > 0.0) {
            return Err(invalid(
                "reward.scale_per_s",
                format!("must be finite and > 0, got {}", self.scale_per_s),
            ));
        }
        if let Some(js) = self.jerk_scale
            && !ok(js)
        {
            return Err(invalid(
                "reward.jerk_scale",
                format!("must be finite and >= 0, got {js}"),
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

    /// The factor on every non-collision term at step `dt`.
    pub fn scale(&self, dt: f64) -> f64 {
        self.scale_per_s * dt
    }

    /// The factor on `|jerk|` at step `dt`.
    pub fn jerk_scale(&self, dt: f64) -> f64 {
        self.jerk_scale.unwrap_or(dt)
    }

    /// A gap as it is handed to the MPC (and, for [`GapCost::Capped`], costed): capped at
    /// `d_safe + gap_cap` except under [`GapCost::Uncapped`].
    pub fn effective_gap(&self, gap: f64) -> f64 {
        match self.gap_cost {
            GapCost::Uncapped => gap,
            GapCost::Capped | GapCost::ShortfallOnly => gap.min(self.weights.d_safe + self.gap_cap),
        }
    }

    /// The cost of one gap under weight `w`, unscaled.
    pub fn gap_term(&self, w: f64, gap: f64) -> f64 {
        let d_safe = self.weights.d_safe;
        match self.gap_cost {
            GapCost::ShortfallOnly => w * (d_safe - gap).max(0.0),
            GapCost::Capped | GapCost::Uncapped => w * (self.effective_gap(gap) - d_safe).abs(),
        }
    }

    /// The reward of one step.
    pub fn terms(&self, q: &StepQuantities) -> RewardTerms {
        let w = &self.weights;
        let scale = self.scale(q.dt);
        let (lead, follow, speed) = (
            self.gap_term(w.w1, q.d_p),
            self.gap_term(w.w2, q.d_f),
            w.w3 * (q.v - w.v_safe).abs(),
        );
        let tracking = lead + follow + speed;
        let skip = self.skip_change_penalty_at_acc_spacing && q.d_p_before >= w.d_safe;
        let change = if skip { 0.0 } else { self.w0 * q.dy.abs() };
        RewardTerms {
            lane_change: -scale * change,
            tracking: -scale * tracking,
            leader_gap: -scale * lead,
            follower_gap: -scale * follow,
            speed: -scale * speed,
            jerk: -scale * w.w4 * self.jerk_scale(q.dt) * q.jerk.abs(),
            collision: if q.collided { self.collision } else { 0.0 },
        }
    }

    /// A lower bound on the cost (a positive number) of an episode that drives `distance` metres
    /// at a mean speed of `mean_speed` m/s with `lane_changes` changes of `lane_width` m, steps
    /// of `dt`, from those figures alone: the speed term is at least
    /// `scale_per_s * w3 * distance * |mean_speed - v_safe| / mean_speed` (Jensen: the mean of `|v - v_safe|` over the
    /// episode's `distance / (mean_speed dt)` steps is at least `|mean_speed - v_safe|`; `dt`
    /// cancels), and each change costs `scale(dt) * w0 * lane_width` unless the skip rule
    /// ([`RewardConfig::skip_change_penalty_at_acc_spacing`]) may waive it. Every other term is
    /// at least 0. A published row whose cost is below this bound cannot come from this reward.
    pub fn cost_lower_bound(
        &self,
        mean_speed: f64,
        lane_changes: f64,
        distance: f64,
        lane_width: f64,
        dt: f64,
    ) -> f64 {
        let w = &self.weights;
        let speed = self.scale_per_s * w.w3 * distance * (mean_speed - w.v_safe).abs() / mean_speed;
        let change = if self.skip_change_penalty_at_acc_spacing {
            0.0
        } else {
            self.scale(dt) * self.w0 * lane_width * lane_changes
        };
        speed + change
    }

    /// The MPC configuration on the reward's scale: the same weights and gap reading, every cost
    /// term (the soft gap penalty `rho` included) multiplied by [`RewardConfig::scale`], at step
    /// `dt`, with the ego's acceleration bounds.
    pub fn mpc_config(&self, base: &MpcConfig, dt: f64, a_min: f64, a_max: f64) -> MpcConfig {
        let s = self.scale(dt);
        let w = &self.weights;
        MpcConfig {
            ts: dt,
            weights: CostWeights {
                w1: w.w1 * s,
                w2: w.w2 * s,
                w3: w.w3 * s,
                // The jerk term carries `jerk_scale` in the reward; without it here the MPC's
                // jerk weight is 10x the reward's and the N = 5 MPC brakes to a crawl.
                w4: w.w4 * self.jerk_scale(dt) * s,
                ..*w
            },
            current_lane_w2: base.current_lane_w2 * s,
            rho: base.rho * s,
            gap_cost: match self.gap_cost {
                GapCost::ShortfallOnly => MpcGapCost::ShortfallOnly,
                GapCost::Capped | GapCost::Uncapped => MpcGapCost::Symmetric,
            },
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
            j_th: base.j_th * self.scale(dt),
            ..*base
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn term_sums_add_steps_and_average_episodes() {
        let r = RewardConfig::default();
        // A step 5 m inside d_safe of the leader, 1 m/s slow, changing lanes, colliding.
        let t = r.terms(&StepQuantities {
            d_p: 20.0,
            d_f: 100.0,
            v: 12.89,
            jerk: 2.0,
            dy: 3.2,
            d_p_before: 20.0,
            collided: true,
            dt: 0.1,
        });
        let w = r.weights;
        let s = 0.445;
        assert!((t.leader_gap + s * w.w1 * 5.0).abs() < 1e-12);
        assert_eq!(t.follower_gap, 0.0);
        assert!((t.speed + s * w.w3 * 1.0).abs() < 1e-12);
        assert!((t.leader_gap + t.follower_gap + t.speed - t.tracking).abs() < 1e-12);
        let mut a = TermSums::default();
        a.add(&t);
        a.add(&t);
        assert!((a.total() - 2.0 * t.total()).abs() < 1e-9);
        assert_eq!(a.collision, -400.0);
        let m = TermSums::mean([&a, &TermSums::default()]);
        assert_eq!(m.collision, -200.0);
        assert!((m.speed - t.speed).abs() < 1e-12);
    }

    #[test]
    fn the_paper_pasac_row_costs_at_least_95_under_the_default_reading() {
        // By hand: 4.45 * 0.72 * 950 * (14.34 - 13.89) / 14.34 = 95.52 for speed, and 0.34
        // changes * 4.45 * 0.1 * 3.13 * 3.2 = 1.52 for the lane changes: 97.04 > 27.73.
        let r = RewardConfig::default();
        let b = r.cost_lower_bound(14.34, 0.34, 950.0, 3.2, 0.1);
        assert!((b - 97.04).abs() < 0.01, "{b}");
        // The paper's MPC row (13.95 m/s, 0.25 changes): 13.08 + 1.11 = 14.20 < 38.46.
        let m = r.cost_lower_bound(13.95, 0.25, 950.0, 3.2, 0.1);
        assert!((m - 14.20).abs() < 0.01, "{m}");
        let skip = RewardConfig {
            skip_change_penalty_at_acc_spacing: true,
            ..r
        };
        assert!((skip.cost_lower_bound(14.34, 0.34, 950.0, 3.2, 0.1) - 95.52).abs() < 0.01);
    }

    fn q(d_p: f64, d_f: f64, v: f64, jerk: f64, dy: f64, d_p_before: f64) -> StepQuantities {
        StepQuantities {
            d_p,
            d_f,
            v,
            jerk,
            dy,
            d_p_before,
            collided: false,
            dt: 0.1,
        }
    }

    /// The first sessions' scale, 1 / d_safe per second: 0.004 per 0.1 s step.
    fn old_scale(r: RewardConfig) -> RewardConfig {
        RewardConfig {
            scale_per_s: 0.04,
            ..r
        }
    }

    fn capped() -> RewardConfig {
        old_scale(RewardConfig {
            gap_cost: GapCost::Capped,
            skip_change_penalty_at_acc_spacing: true,
            ..RewardConfig::default()
        })
    }

    #[test]
    fn regression_mpc_jerk_weight_carries_jerk_scale() {
        // The reward charges scale * w4 * jerk_scale * |jerk|; the MPC must charge the same.
        let r = old_scale(RewardConfig::default());
        let m = r.mpc_config(&MpcConfig::default(), 0.1, -4.5, 2.6);
        assert!(
            (m.weights.w4 - 0.004 * 0.5 * 0.1).abs() < 1e-15,
            "{}",
            m.weights.w4
        );
        assert!((m.weights.w1 - 0.004 * 0.5).abs() < 1e-15);
    }

    #[test]
    fn scales_derive_from_dt() {
        let r = RewardConfig::default();
        // 4.45 /s: 0.445 per 0.1 s step, 0.89 per 0.2 s step; jerk per step of dt.
        assert!((r.scale(0.1) - 0.445).abs() < 1e-15);
        assert!((r.scale(0.2) - 0.89).abs() < 1e-15);
        assert_eq!(r.jerk_scale(0.2), 0.2);
        let fixed = RewardConfig {
            jerk_scale: Some(1.0),
            ..r
        };
        assert_eq!(fixed.jerk_scale(0.2), 1.0);
        // A 3.2 m change at dt = 0.2 costs w0 * 3.2 * 0.89.
        let t = r.terms(&StepQuantities {
            dt: 0.2,
            ..q(25.0, 25.0, 13.89, 0.0, 3.2, 25.0)
        });
        assert!((t.lane_change + 3.13 * 3.2 * 0.89).abs() < 1e-12);
    }

    #[test]
    fn capped_terms_by_hand() {
        let r = capped();
        // d_p 30 (5 off), d_f 20 (5 off), v 12.89 (1 off), jerk 20, no move:
        // raw = 0.5*5 + 0.4*5 + 0.72*1 = 5.22, jerk 0.5*20*0.1 = 1; scale 0.004.
        let t = r.terms(&q(30.0, 20.0, 12.89, 20.0, 0.0, 30.0));
        assert!((t.tracking + 0.004 * 5.22).abs() < 1e-12);
        assert!((t.jerk + 0.004).abs() < 1e-12);
        assert_eq!(t.lane_change, 0.0);
        // A 3.2 m lane change behind a close leader (10 m < 25 m) pays w0 * 3.2 * scale ...
        let t = r.terms(&q(30.0, 20.0, 13.89, 0.0, 3.2, 10.0));
        assert!((t.lane_change + 0.004 * 3.13 * 3.2).abs() < 1e-12);
        // ... but not when the ACC spacing was satisfied, under the literal skip rule.
        assert_eq!(
            r.terms(&q(30.0, 20.0, 13.89, 0.0, 3.2, 40.0)).lane_change,
            0.0
        );
        // Collision adds -200 unscaled.
        let hit = StepQuantities {
            collided: true,
            ..q(25.0, 25.0, 13.89, 0.0, 0.0, 25.0)
        };
        assert_eq!(r.terms(&hit).total(), -200.0);
    }

    #[test]
    fn default_charges_every_change_and_only_gap_shortfalls() {
        let r = old_scale(RewardConfig::default());
        // 40 m ahead, 200 m (absent) behind, at v_safe: no cost at all.
        assert_eq!(r.terms(&q(40.0, 200.0, 13.89, 0.0, 0.0, 40.0)).total(), 0.0);
        // 20 m ahead (5 short), 15 m behind (10 short): 0.5*5 + 0.4*10 = 6.5 raw.
        let t = r.terms(&q(20.0, 15.0, 13.89, 0.0, 0.0, 20.0));
        assert!((t.tracking + 0.004 * 6.5).abs() < 1e-12);
        // A change behind a leader 40 m away is charged: w0 * 3.2 * scale.
        let t = r.terms(&q(40.0, 200.0, 13.89, 0.0, 3.2, 40.0));
        assert!((t.lane_change + 0.004 * 3.13 * 3.2).abs() < 1e-12);
    }

    #[test]
    fn far_gaps_are_capped() {
        let r = capped();
        let far = r.terms(&q(200.0, 25.0, 13.89, 0.0, 0.0, 200.0));
        let at_cap = r.terms(&q(50.0, 25.0, 13.89, 0.0, 0.0, 50.0));
        assert_eq!(far, at_cap);
        assert!((far.tracking + 0.004 * 0.5 * 25.0).abs() < 1e-12);
        // Uncapped: the 200 m gap costs 0.5 * 175.
        let raw = RewardConfig {
            gap_cost: GapCost::Uncapped,
            ..r
        };
        let t = raw.terms(&q(200.0, 25.0, 13.89, 0.0, 0.0, 200.0));
        assert!((t.tracking + 0.004 * 0.5 * 175.0).abs() < 1e-12);
        assert_eq!(raw.effective_gap(200.0), 200.0);
    }

    #[test]
    fn mpc_gets_the_reward_gap_reading() {
        let m = RewardConfig::default().mpc_config(&MpcConfig::default(), 0.1, -4.5, 2.6);
        assert_eq!(m.gap_cost, MpcGapCost::ShortfallOnly);
        let m = capped().mpc_config(&MpcConfig::default(), 0.1, -4.5, 2.6);
        assert_eq!(m.gap_cost, MpcGapCost::Symmetric);
    }

    #[test]
    fn mpc_cost_is_the_reward_scale_times_eq22() {
        let r = old_scale(RewardConfig::default());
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
