//! What the learner's continuous action means ([`ActionReading`]) and the decoder that turns it
//! into the acceleration commanded ([`ActionDecoder`]): only the learner sees the action; the
//! environment is always commanded an acceleration.

use serde::{Deserialize, Serialize};

use crate::controllers::{AccController, Controller};
use crate::env::{EnvConfig, Observation};
use crate::error::{Result, invalid};

/// What the learner's continuous action means. Only the learner sees it: the environment is
/// always commanded an acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ActionReading {
    /// The acceleration itself, in `[a_min, a_max]` (eq. 12; the default).
    #[default]
    Accel,
    /// The change of acceleration from the ego's current one, in `[-max_change, max_change]`
    /// m/s² per step: the command is `a_ego + u`, clipped to `[a_min, a_max]`. The jerk term is
    /// then proportional to the action's size, and holding a speed is the action 0. In TOML:
    /// `action = { accel_change = { max_change = 0.5 } }`.
    AccelChange {
        /// The largest change per step, m/s² (> 0).
        max_change: f64,
    },
    /// A speed loop under the learner: the command is `a_ego + u + (dt / lag_s) (gain (v_safe -
    /// v_ego) - a_ego)`, clipped to `[a_min, a_max]`, with `u` in `[-max_change, max_change]`
    /// m/s² per step. The loop alone (`u = 0`) is a first-order lag toward the proportional
    /// acceleration `gain (v_safe - v_ego)`, critically damped at `4 gain lag_s = 1`. Under
    /// [`Self::AccelChange`] every speed is held by the action 0, so the speed a learner rests at
    /// is wherever its output crosses 0; here a learner whose output rests at `u_b` holds
    /// `u_b lag_s / (dt gain)` m/s off `v_safe`. In TOML:
    /// `action = { speed_loop = { max_change = 0.5, gain = 0.5, lag_s = 0.5 } }`.
    ///
    /// With `gap_gain > 0` the loop also keeps the reward's gap: behind a sensed leader its
    /// target is the smaller of the speed law and the gap law `gain (v_p - v_ego) + gap_gain (d_p
    /// - d_safe)`, so that `u = 0` follows a slower leader at `d_safe` (the gap error critically
    /// damped at `gap_gain = gain^2 / 4`, the loop's lag aside) instead of closing on it.
    ///
    /// With `near_gain > 0` the speed law is stiffer near the set point: `gain e + near_gain
    /// clamp(e, -near_band, near_band)` with `e = v_safe - v_ego`, so that a resting output
    /// `u_b` holds `u_b lag_s / (dt (gain + near_gain))` m/s off `v_safe` inside the band
    /// instead of `u_b lag_s / (dt gain)`, while far from it the loop asks at most `near_gain
    /// near_band` m/s² more than the plain law (so the learner keeps its authority to hold a
    /// speed well below the set one behind a slow leader). Inside the band the loop alone is
    /// underdamped once `4 (gain + near_gain) lag_s > 1`; a swing at its frequency `omega =
    /// sqrt((gain + near_gain) / lag_s)` costs `w4 dt omega^2 / w3` of its speed error's cost in
    /// the jerk term (0.35 at `near_gain = 2` under the default weights). In TOML:
    /// `action = { speed_loop = { max_change = 0.5, gain = 0.5, lag_s = 0.5, near_gain = 2.0,
    /// near_band = 0.2 } }`.
    SpeedLoop {
        /// The largest learner change per step, m/s² (> 0).
        max_change: f64,
        /// The loop's proportional gain, (m/s²) per (m/s) (> 0).
        gain: f64,
        /// The loop's lag, s (>= the step `dt`).
        lag_s: f64,
        /// The gap law's gain, (m/s²) per m (>= 0; 0, the default: the speed law alone).
        #[serde(default, skip_serializing_if = "is_zero")]
        gap_gain: f64,
        /// The extra gain inside the band around the set speed, (m/s²) per (m/s) (>= 0; 0, the
        /// default: the plain speed law).
        #[serde(default, skip_serializing_if = "is_zero")]
        near_gain: f64,
        /// The half-width of that band, m/s (> 0 when `near_gain > 0`; 0, the default, else).
        #[serde(default, skip_serializing_if = "is_zero")]
        near_band: f64,
    },
    /// A correction of the MPC's acceleration: the command is `a_mpc + u`, clipped to `[a_min,
    /// a_max]`, with `u` in `[-max_residual, max_residual]` m/s² and `a_mpc` the current lane's
    /// MPC (the ACC row's controller, [`AccController`], under the environment's
    /// [`EnvConfig::mpc`] settings) solved afresh at every step. The learner keeps its lane
    /// decision and corrects the longitudinal control of the part that does not learn, as in
    /// residual policy learning (Silver et al. 2018; Johannink et al. 2019): `u = 0` with no
    /// change request drives exactly as the ACC row. The MPC keeps state within an episode (its
    /// leader-speed filter), so only an [`ActionDecoder`] reads it. In TOML:
    /// `action = { mpc_residual = { max_residual = 0.5 } }`.
    ///
    /// With `dead_zone > 0` the correction is `u` shrunk toward 0 by it, `sign(u) max(|u| -
    /// dead_zone, 0)` (at most `max_residual - dead_zone`), so that an output near 0 corrects
    /// nothing at all: the speed term is linear in the error, and a learner's mean output is
    /// never exactly 0, so without the zone its small bias holds the speed off the set point
    /// for the whole road. In TOML: `action = { mpc_residual = { max_residual = 0.5, dead_zone
    /// = 0.25 } }`.
    ///
    /// With `solve_every = k > 1` the MPC is solved only every `k` steps of the episode and its
    /// plan's inputs are followed open loop in between (each bounded by the step's speed cap as
    /// a first input is), as a plant-side MPC running at a slower rate than the loop; a lane
    /// change or a new leader (the gap off its one-step prediction by more than 1 m) re-solves
    /// at once. At `k` equal to the learner's `decision_steps` it solves once a decision, a
    /// `k`-th of the cost. In TOML: `action = { mpc_residual = { max_residual = 0.35, dead_zone
    /// = 0.25, solve_every = 3 } }`. Under the default MPC settings it drives worse than the
    /// MPC solved every step, so it is not a default (round 26): the MPC's plan past its first
    /// input is not the trajectory it would drive (releasing the brakes behind a leader that
    /// pulls away, the first input rises by the jerk bound and the rest of the plan stays at
    /// it), and on 20 traffic seeds with `u = 0` the episodes scored -4228 in all against the
    /// ACC row's -3351 (`crates/eval/tests/mpc_residual.rs`, its regression test).
    MpcResidual {
        /// The bound of the learner's output, m/s² (> 0).
        max_residual: f64,
        /// The output that corrects nothing, m/s² (in `[0, max_residual)`; 0, the default: the
        /// output is the correction).
        #[serde(default, skip_serializing_if = "is_zero")]
        dead_zone: f64,
        /// Steps per MPC solve, its plan followed in between (>= 1; 1, the default: every step).
        #[serde(default = "one", skip_serializing_if = "is_one")]
        solve_every: u32,
    },
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

fn one() -> u32 {
    1
}

fn is_one(x: &u32) -> bool {
    *x == 1
}

impl ActionReading {
    pub(super) fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// The bound of the learner's continuous action for the environment `env`.
    pub fn bound(&self, env: &EnvConfig) -> (f64, f64) {
        match *self {
            Self::Accel => (env.sim.ego.a_min, env.sim.ego.a_max),
            Self::AccelChange { max_change } | Self::SpeedLoop { max_change, .. } => {
                (-max_change, max_change)
            }
            Self::MpcResidual { max_residual, .. } => (-max_residual, max_residual),
        }
    }

    /// Whether the reading keeps state within an episode (the MPC of [`Self::MpcResidual`]).
    pub fn is_stateful(&self) -> bool {
        matches!(self, Self::MpcResidual { .. })
    }

    /// The loop's part of the command's change at `obs` (0 but for [`Self::SpeedLoop`]), m/s².
    fn feedback(&self, obs: &Observation, env: &EnvConfig) -> f64 {
        match *self {
            Self::SpeedLoop {
                gain,
                lag_s,
                gap_gain,
                near_gain,
                near_band,
                ..
            } => {
                let weights = &env.reward.weights;
                let error = weights.v_safe - obs.v_ego;
                let mut target = gain * error;
                if near_gain > 0.0 {
                    target += near_gain * error.clamp(-near_band, near_band);
                }
                if gap_gain > 0.0 && obs.d_p < env.sim.sensing_range {
                    let gap_law =
                        gain * (obs.v_p - obs.v_ego) + gap_gain * (obs.d_p - weights.d_safe);
                    target = target.min(gap_law);
                }
                env.sim.dt / lag_s * (target - obs.a_ego)
            }
            Self::Accel | Self::AccelChange { .. } | Self::MpcResidual { .. } => 0.0,
        }
    }

    /// The error of the stateless readings' functions under [`Self::MpcResidual`].
    fn needs_decoder(&self) -> Result<()> {
        if self.is_stateful() {
            return Err(invalid(
                "action",
                "mpc_residual reads the MPC's command, which only an ActionDecoder keeps",
            ));
        }
        Ok(())
    }

    /// The acceleration commanded for the learner's action `u` at `obs`, m/s², for a reading
    /// that keeps no state (all but [`Self::MpcResidual`], refused by name: use an
    /// [`ActionDecoder`]).
    pub fn accel(&self, u: f64, obs: &Observation, env: &EnvConfig) -> Result<f64> {
        self.needs_decoder()?;
        Ok(self.compose(u, obs, env, 0.0))
    }

    /// The learner's action that commands `accel` at `obs` (the inverse of [`Self::accel`]
    /// inside its clipping; it may lie outside [`Self::bound`]), for a reading that keeps no
    /// state, as [`Self::accel`].
    pub fn action_for(&self, accel: f64, obs: &Observation, env: &EnvConfig) -> Result<f64> {
        self.needs_decoder()?;
        Ok(self.invert(accel, obs, env, 0.0))
    }

    /// The command for `u` at `obs` on top of `base` (the MPC's command; read only by
    /// [`Self::MpcResidual`]).
    fn compose(&self, u: f64, obs: &Observation, env: &EnvConfig, base: f64) -> f64 {
        let (lo, hi) = (env.sim.ego.a_min, env.sim.ego.a_max);
        match self {
            Self::Accel => u,
            Self::AccelChange { .. } | Self::SpeedLoop { .. } => {
                (obs.a_ego + u + self.feedback(obs, env)).clamp(lo, hi)
            }
            Self::MpcResidual { dead_zone, .. } => {
                let correction = u.signum() * (u.abs() - dead_zone).max(0.0);
                (base + correction).clamp(lo, hi)
            }
        }
    }

    /// The inverse of [`Self::compose`] inside its clipping.
    fn invert(&self, accel: f64, obs: &Observation, env: &EnvConfig, base: f64) -> f64 {
        match self {
            Self::Accel => accel,
            Self::AccelChange { .. } | Self::SpeedLoop { .. } => {
                accel - obs.a_ego - self.feedback(obs, env)
            }
            Self::MpcResidual { dead_zone, .. } => {
                // Any output inside the zone commands the MPC's own; 0 stands for them.
                let correction = accel - base;
                if correction == 0.0 {
                    0.0
                } else {
                    correction.signum() * (correction.abs() + dead_zone)
                }
            }
        }
    }

    pub(super) fn validate(&self, dt: f64) -> Result<()> {
        let positive = |field: &'static str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(invalid(field, format!("must be finite and > 0, got {x}")))
            }
        };
        match *self {
            Self::Accel => Ok(()),
            Self::AccelChange { max_change } => {
                positive("action.accel_change.max_change", max_change)
            }
            Self::MpcResidual {
                max_residual,
                dead_zone,
                solve_every,
            } => {
                positive("action.mpc_residual.max_residual", max_residual)?;
                if solve_every == 0 {
                    return Err(invalid(
                        "action.mpc_residual.solve_every",
                        "must be at least 1 (steps per MPC solve), got 0",
                    ));
                }
                if !(dead_zone.is_finite() && (0.0..max_residual).contains(&dead_zone)) {
                    return Err(invalid(
                        "action.mpc_residual.dead_zone",
                        format!("must be in [0, max_residual = {max_residual}), got {dead_zone}"),
                    ));
                }
                Ok(())
            }
            Self::SpeedLoop {
                max_change,
                gain,
                lag_s,
                gap_gain,
                near_gain,
                near_band,
            } => {
                positive("action.speed_loop.max_change", max_change)?;
                if !(near_gain.is_finite() && near_gain >= 0.0) {
                    return Err(invalid(
                        "action.speed_loop.near_gain",
                        format!("must be finite and >= 0, got {near_gain}"),
                    ));
                }
                if near_gain > 0.0 {
                    positive("action.speed_loop.near_band", near_band)?;
                } else if near_band != 0.0 {
                    return Err(invalid(
                        "action.speed_loop.near_band",
                        format!(
                            "is read only with near_gain > 0, got {near_band} with near_gain 0"
                        ),
                    ));
                }
                positive("action.speed_loop.gain", gain)?;
                if !(gap_gain.is_finite() && gap_gain >= 0.0) {
                    return Err(invalid(
                        "action.speed_loop.gap_gain",
                        format!("must be finite and >= 0, got {gap_gain}"),
                    ));
                }
                if !(lag_s.is_finite() && lag_s >= dt) {
                    return Err(invalid(
                        "action.speed_loop.lag_s",
                        format!("must be finite and >= the step dt = {dt} s, got {lag_s}"),
                    ));
                }
                Ok(())
            }
        }
    }
}

/// Turns the learner's continuous action into the acceleration commanded under an
/// [`ActionReading`], keeping what the reading needs within an episode: the current lane's MPC
/// under [`ActionReading::MpcResidual`] (built on first use, so that building a decoder cannot
/// fail). One decoder serves one episode at a time; [`Self::reset`] it at every episode's start.
pub struct ActionDecoder {
    reading: ActionReading,
    env: EnvConfig,
    mpc: Option<AccController>,
    plan: PlanFollower,
}

/// Where the decoder stands in the MPC's last plan ([`ActionReading::MpcResidual`]'s
/// `solve_every`).
#[derive(Debug, Clone, Default)]
struct PlanFollower {
    /// The last solve's inputs, from the step it was solved at.
    inputs: Vec<f64>,
    /// Steps since that solve.
    since: usize,
    /// The observation's other lane, leader gap, leader speed and ego speed at the last step.
    last: Option<(Option<usize>, f64, f64, f64)>,
}

impl PlanFollower {
    /// A gap further than this from the one predicted from the last step means a new leader, m
    /// (the leader filter's test).
    const JUMP_M: f64 = 1.0;

    /// The planned input for this step when the plan still holds at `obs` under `every`
    /// steps per solve, or `None` when it is time to solve. Reads `obs` as this step's.
    fn next(&mut self, obs: &Observation, every: u32, dt: f64) -> Option<f64> {
        let last = self
            .last
            .replace((obs.target_lane, obs.d_p, obs.v_p, obs.v_ego));
        self.since += 1;
        let same_scene = last.is_some_and(|(lane, d, v_p, v_e)| {
            lane == obs.target_lane && (obs.d_p - (d + (v_p - v_e) * dt)).abs() <= Self::JUMP_M
        });
        if same_scene && self.since < every as usize {
            self.inputs.get(self.since).copied()
        } else {
            None
        }
    }

    /// Keeps the inputs of a solve made at this step.
    fn solved(&mut self, inputs: Vec<f64>) {
        self.inputs = inputs;
        self.since = 0;
    }
}

impl ActionDecoder {
    /// A decoder of `reading` in the environment `env`.
    pub fn new(reading: ActionReading, env: &EnvConfig) -> Self {
        Self {
            reading,
            env: *env,
            mpc: None,
            plan: PlanFollower::default(),
        }
    }

    /// The reading it decodes.
    pub fn reading(&self) -> ActionReading {
        self.reading
    }

    /// Forgets the episode (the MPC's leader-speed filter and its plan).
    pub fn reset(&mut self) {
        if let Some(mpc) = &mut self.mpc {
            mpc.reset();
        }
        self.plan = PlanFollower::default();
    }

    /// The MPC's command at `obs` under [`ActionReading::MpcResidual`] (0 under the others).
    /// Each call is one step of the MPC's episode: its leader filter reads `obs`.
    fn base(&mut self, obs: &Observation) -> Result<f64> {
        let ActionReading::MpcResidual { solve_every, .. } = self.reading else {
            return Ok(0.0);
        };
        let mpc = match &mut self.mpc {
            Some(mpc) => mpc,
            None => self.mpc.insert(AccController::new(&self.env)?),
        };
        if solve_every <= 1 {
            return Ok(mpc.act(obs)?.accel);
        }
        match self.plan.next(obs, solve_every, self.env.sim.dt) {
            Some(planned) => Ok(mpc.follow(obs, planned)),
            None => {
                let inputs = mpc.plan(obs)?;
                let first = *inputs
                    .first()
                    .ok_or_else(|| invalid("mpc", "the MPC returned an empty plan"))?;
                self.plan.solved(inputs);
                Ok(first)
            }
        }
    }

    /// The acceleration commanded for the learner's action `u` at `obs`, m/s²: one step.
    pub fn accel(&mut self, u: f64, obs: &Observation) -> Result<f64> {
        let base = self.base(obs)?;
        Ok(self.reading.compose(u, obs, &self.env, base))
    }

    /// The learner's action that commands `accel` at `obs` (the inverse of [`Self::accel`]
    /// inside its clipping; it may lie outside [`ActionReading::bound`]): one step, as
    /// [`Self::accel`].
    pub fn action_for(&mut self, accel: f64, obs: &Observation) -> Result<f64> {
        let base = self.base(obs)?;
        Ok(self.reading.invert(accel, obs, &self.env, base))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{Action, LaneChangeEnv};
    use crate::probe::{empty_road, free_road_observation};

    fn every(k: u32) -> ActionReading {
        ActionReading::MpcResidual {
            max_residual: 0.35,
            dead_zone: 0.0,
            solve_every: k,
        }
    }

    /// Drives the decoder of `reading` with `u = 0` for nine steps on the empty road from 2 m/s
    /// below the set speed, where the MPC's plan ramps up under its jerk bound (so that its
    /// inputs differ from step to step), asserting at each step that it commands `expected(step,
    /// obs)`. `expected` gets a fresh ACC controller to step as it needs.
    fn drive_ramp(
        reading: ActionReading,
        mut expected: impl FnMut(usize, &Observation, &mut AccController) -> f64,
    ) {
        let env = empty_road(&EnvConfig::default(), 11.89);
        let mut road = LaneChangeEnv::new(env, 1).unwrap();
        let mut decoder = ActionDecoder::new(reading, &env);
        let mut reference = AccController::new(&env).unwrap();
        let mut obs = road.reset(1).unwrap();
        for step in 0..9 {
            let a = decoder.accel(0.0, &obs).unwrap();
            assert_eq!(a, expected(step, &obs, &mut reference), "step {step}");
            let action = Action {
                accel: a,
                change_lane: false,
            };
            obs = road.step(action).unwrap().obs;
        }
    }

    #[test]
    fn between_solves_the_plans_own_inputs_are_followed_and_every_kth_step_solves_afresh() {
        // The reference MPC is stepped at every step, so that its leader filter has read the
        // same observations as the decoder's when it solves.
        let mut plan = Vec::new();
        drive_ramp(every(3), |step, obs, reference| {
            if step % 3 == 0 {
                plan = reference.plan(obs).unwrap();
                plan[0]
            } else {
                reference.act(obs).unwrap();
                plan[step % 3]
            }
        });
        // The ramp is not flat, so following the plan is not the same as holding its first input.
        assert!(
            plan[1] != plan[0] && plan[2] != plan[1],
            "plan {:?}",
            &plan[..3]
        );
    }

    #[test]
    fn solving_at_every_step_commands_the_acc_rows_own_acceleration() {
        drive_ramp(every(1), |_, obs, acc| acc.act(obs).unwrap().accel);
    }

    #[test]
    fn a_new_leader_within_a_plan_is_solved_for_at_once() {
        let env = EnvConfig::default();
        let free = free_road_observation(&env, 13.89, 0.0).unwrap();
        let mut decoder = ActionDecoder::new(every(3), &env);
        // At the set speed on the free road the MPC holds it (to the solver's tolerance).
        assert!(decoder.accel(0.0, &free).unwrap().abs() < 1e-6);
        // A slow car cuts in 15 m ahead: the plan made for the free road would hold the speed.
        let mut cut_in = free;
        cut_in.d_p = 15.0;
        cut_in.v_p = 10.0;
        let fresh = AccController::new(&env)
            .unwrap()
            .act(&cut_in)
            .unwrap()
            .accel;
        // Its first input brakes as hard as the jerk bound allows from a = 0.
        assert!(fresh < -0.2, "the MPC brakes for the cut-in: {fresh}");
        assert_eq!(decoder.accel(0.0, &cut_in).unwrap(), fresh);
    }

    #[test]
    fn a_lane_change_within_a_plan_is_solved_for_at_once() {
        let env = EnvConfig::default();
        let mut before = free_road_observation(&env, 13.89, 0.0).unwrap();
        before.d_p = 40.0;
        before.v_p = 13.89;
        let mut decoder = ActionDecoder::new(every(3), &env);
        let mut reference = AccController::new(&env).unwrap();
        assert_eq!(
            decoder.accel(0.0, &before).unwrap(),
            reference.act(&before).unwrap().accel
        );
        // The same gap ahead (so only the lane tells), in the other lane.
        let mut after = before;
        after.target_lane = before.target_lane.map(|l| 1 - l).or(Some(0));
        after.v_p = 12.0;
        let solved = reference.act(&after).unwrap().accel;
        assert_eq!(decoder.accel(0.0, &after).unwrap(), solved);
        // In the same lane the plan would have been followed, commanding something else.
        let mut same_lane = after;
        same_lane.target_lane = before.target_lane;
        let mut follower = ActionDecoder::new(every(3), &env);
        follower.accel(0.0, &before).unwrap();
        assert_ne!(follower.accel(0.0, &same_lane).unwrap(), solved);
    }

    #[test]
    fn solve_every_is_one_when_absent_and_zero_is_refused_by_name() {
        let old: ActionReading =
            toml::from_str::<toml::Table>("action = { mpc_residual = { max_residual = 0.35 } }")
                .unwrap()["action"]
                .clone()
                .try_into()
                .unwrap();
        assert_eq!(old, every(1));
        // Checkpoints written before the field keep their train_config.json byte for byte.
        assert!(
            !serde_json::to_string(&every(1))
                .unwrap()
                .contains("solve_every")
        );
        assert!(
            serde_json::to_string(&every(3))
                .unwrap()
                .contains("\"solve_every\":3")
        );
        let err = every(0).validate(0.1).unwrap_err().to_string();
        assert!(err.contains("action.mpc_residual.solve_every"), "{err}");
    }
}
