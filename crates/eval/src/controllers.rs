//! The controllers compared, behind one trait: PASAC (from a checkpoint), TLACC-MPC, ACC only
//! (the MPC on the current lane, never changing) and a rule-based lane changer (speed gain with
//! gap checks, the same longitudinal MPC).

use std::path::Path;

use pasac::{Agent, Device, HybridAction};
use tlacc_mpc::{LaneKind, LaneMpc, MpcError, State, Tlacc, fallback_accel};

use crate::env::{Action, EnvConfig, FirstInputBound, OBS_DIM, ObsScale, Observation};
use crate::error::{EvalError, Result, invalid};
use crate::keys::ControllerKind;
use crate::reward::RewardConfig;
use crate::train::{ActionDecoder, ActionReading};

/// A lane-change controller: an observation in, a hybrid action out.
pub trait Controller {
    /// Which of the compared controllers this is (the tables' key).
    fn kind(&self) -> ControllerKind;
    /// Called at the start of every episode.
    fn reset(&mut self) {}
    /// The action for `obs`.
    fn act(&mut self, obs: &Observation) -> Result<Action>;
    /// Whether the last [`act`](Self::act) made a decision. A policy that holds its decision
    /// over several steps returns `false` on the held ones, so that decision times (and
    /// `results.json`'s per-episode `decisions`) count only real decisions.
    fn decided(&self) -> bool {
        true
    }
}

/// The bound on the MPC's first input under `bound`: `(v_cap - v) / dt` when the simulator will
/// cap the next speed at `v_cap`.
fn first_input_max(bound: FirstInputBound, obs: &Observation, dt: f64) -> Option<f64> {
    match bound {
        FirstInputBound::SpeedCap => obs.speed_cap.map(|cap| (cap - obs.v_ego) / dt),
        FirstInputBound::Free => None,
    }
}

/// Solves one lane, falling back to the crate's safe action when the solver fails.
fn solve_or_fallback(mpc: &mut LaneMpc, x: &State, u0_max: Option<f64>) -> Result<f64> {
    match mpc.solve_bounded(x, u0_max) {
        Ok(plan) => Ok(plan.first()),
        Err(e @ MpcError::NonFiniteState { .. }) => Err(e.into()),
        Err(e) => match e.fallback_accel() {
            Some(a) => Ok(a),
            None => Ok(fallback_accel(x, mpc.config())),
        },
    }
}

/// The MPC's estimate of its current leader's speed ([`crate::env::MpcSettings::leader_speed_filter_s`]).
#[derive(Debug, Clone, Copy)]
struct LeaderSpeedFilter {
    tau: f64,
    dt: f64,
    /// Last step's gap, measured leader speed, ego speed and estimate.
    last: Option<(f64, f64, f64, f64)>,
}

impl LeaderSpeedFilter {
    /// A measured gap further than this from the one predicted from the last step means a new
    /// leader, m.
    const JUMP_M: f64 = 1.0;
    /// The estimate never exceeds the measurement by more than this, m/s.
    const MAX_ABOVE: f64 = 0.5;

    fn new(tau: f64, dt: f64) -> Self {
        Self {
            tau,
            dt,
            last: None,
        }
    }

    fn reset(&mut self) {
        self.last = None;
    }

    fn estimate(&mut self, obs: &Observation) -> f64 {
        if self.tau <= 0.0 {
            return obs.v_p;
        }
        let est = match self.last {
            Some((d, v, ve, est)) if (obs.d_p - (d + (v - ve) * self.dt)).abs() <= Self::JUMP_M => {
                est + (self.dt / self.tau).min(1.0) * (obs.v_p - est)
            }
            _ => obs.v_p,
        };
        let est = est.min(obs.v_p + Self::MAX_ABOVE);
        self.last = Some((obs.d_p, obs.v_p, obs.v_ego, est));
        est
    }
}

/// A hold after a lane change: no new change for `hold` seconds. A change is seen in the
/// observation (the other lane flips when the ego has changed; a refused request flips nothing),
/// so a controller and a learner's environment wrapper hold alike.
#[derive(Debug, Clone, Copy)]
pub struct ChangeHold {
    hold: f64,
    dt: f64,
    since_change: f64,
    last_target: Option<usize>,
}

impl ChangeHold {
    /// A hold of `hold` seconds (0: none) at step `dt`.
    pub fn new(hold: f64, dt: f64) -> Self {
        Self {
            hold,
            dt,
            since_change: f64::INFINITY,
            last_target: None,
        }
    }

    /// Forgets the episode.
    pub fn reset(&mut self) {
        self.since_change = f64::INFINITY;
        self.last_target = None;
    }

    /// Reads this step's observation; `(changed, holding)`: whether the ego changed lanes in
    /// the last step, and whether a change must wait now.
    pub fn observe(&mut self, obs: &Observation) -> (bool, bool) {
        let changed = self.last_target.is_some() && obs.target_lane != self.last_target;
        if changed {
            self.since_change = 0.0;
        }
        self.last_target = obs.target_lane;
        self.since_change += self.dt;
        (changed, self.since_change < self.hold - 1e-9)
    }
}

/// TLACC (Algorithm 2) on the reward's scale.
pub struct TlaccController {
    leader: LeaderSpeedFilter,
    tlacc: Tlacc,
    reward: RewardConfig,
    bound: FirstInputBound,
    dt: f64,
    hold: ChangeHold,
}

impl TlaccController {
    /// TLACC for the environment `env`: [`EnvConfig::mpc`]'s horizon, thresholds and solver
    /// options with the reward's weights, scale and gap reading.
    pub fn new(env: &EnvConfig) -> Result<Self> {
        let cfg = env.reward.tlacc_config(
            &env.mpc.tlacc,
            env.sim.dt,
            env.sim.ego.a_min,
            env.sim.ego.a_max,
        );
        Ok(Self {
            leader: LeaderSpeedFilter::new(env.mpc.leader_speed_filter_s, env.sim.dt),
            tlacc: Tlacc::new(&cfg)?,
            reward: env.reward,
            bound: env.mpc.first_input,
            dt: env.sim.dt,
            hold: ChangeHold::new(env.mpc.min_change_interval_s, env.sim.dt),
        })
    }
}

impl Controller for TlaccController {
    fn kind(&self) -> ControllerKind {
        ControllerKind::Tlacc
    }
    fn reset(&mut self) {
        self.hold.reset();
        self.leader.reset();
    }
    fn act(&mut self, obs: &Observation) -> Result<Action> {
        let (changed, holding) = self.hold.observe(obs);
        if changed {
            self.leader.reset();
        }
        let (mut current, target) = obs.mpc_states(&self.reward);
        current.v_p = self.leader.estimate(obs);
        let u0_max = first_input_max(self.bound, obs, self.dt);
        let Some(target) = target.filter(|_| !holding) else {
            let accel = solve_or_fallback(self.tlacc.current_lane(), &current, u0_max)?;
            return Ok(Action {
                accel,
                change_lane: false,
            });
        };
        match self.tlacc.decide_bounded(&current, &target, u0_max) {
            Ok(d) => Ok(Action {
                accel: d.accel,
                change_lane: d.change,
            }),
            Err(e @ MpcError::NonFiniteState { .. }) => Err(e.into()),
            Err(e) => {
                let accel = e
                    .fallback_accel()
                    .unwrap_or_else(|| fallback_accel(&current, &self.tlacc.config().mpc));
                Ok(Action {
                    accel,
                    change_lane: false,
                })
            }
        }
    }
}

/// ACC only: the current-lane MPC, never changing lanes.
pub struct AccController {
    mpc: LaneMpc,
    leader: LeaderSpeedFilter,
    reward: RewardConfig,
    bound: FirstInputBound,
    dt: f64,
}

/// The per-lane MPC configuration of `env` (TLACC's, on the reward's scale).
fn lane_mpc_config(env: &EnvConfig) -> tlacc_mpc::MpcConfig {
    env.reward.mpc_config(
        &env.mpc.tlacc.mpc,
        env.sim.dt,
        env.sim.ego.a_min,
        env.sim.ego.a_max,
    )
}

impl AccController {
    /// ACC for the environment `env`.
    pub fn new(env: &EnvConfig) -> Result<Self> {
        Ok(Self {
            mpc: LaneMpc::new(&lane_mpc_config(env), LaneKind::Current)?,
            leader: LeaderSpeedFilter::new(env.mpc.leader_speed_filter_s, env.sim.dt),
            reward: env.reward,
            bound: env.mpc.first_input,
            dt: env.sim.dt,
        })
    }

    /// One step that solves the MPC at `obs`: the plan's inputs, the first bounded as
    /// [`Controller::act`] bounds it (so the first is `act`'s command), or the fallback alone when
    /// the solver fails.
    pub(crate) fn plan(&mut self, obs: &Observation) -> Result<Vec<f64>> {
        let (mut current, _) = obs.mpc_states(&self.reward);
        current.v_p = self.leader.estimate(obs);
        let u0_max = first_input_max(self.bound, obs, self.dt);
        match self.mpc.solve_bounded(&current, u0_max) {
            Ok(plan) => Ok(plan.u),
            Err(e @ MpcError::NonFiniteState { .. }) => Err(e.into()),
            Err(e) => {
                Ok(vec![e.fallback_accel().unwrap_or_else(|| {
                    fallback_accel(&current, self.mpc.config())
                })])
            }
        }
    }

    /// One step that follows an earlier plan's input `planned` without solving: the leader
    /// filter reads `obs` as at every step, and the input is bounded as a first input is.
    pub(crate) fn follow(&mut self, obs: &Observation, planned: f64) -> f64 {
        self.leader.estimate(obs);
        let cfg = self.mpc.config();
        match first_input_max(self.bound, obs, self.dt) {
            Some(max) => planned.min(max.clamp(cfg.a_min, cfg.a_max)),
            None => planned,
        }
    }
}

impl Controller for AccController {
    fn kind(&self) -> ControllerKind {
        ControllerKind::Acc
    }
    fn reset(&mut self) {
        self.leader.reset();
    }
    fn act(&mut self, obs: &Observation) -> Result<Action> {
        let (mut current, _) = obs.mpc_states(&self.reward);
        current.v_p = self.leader.estimate(obs);
        let u0_max = first_input_max(self.bound, obs, self.dt);
        Ok(Action {
            accel: solve_or_fallback(&mut self.mpc, &current, u0_max)?,
            change_lane: false,
        })
    }
}

/// Settings of the rule-based lane changer.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RuleConfig {
    /// Change only when the target lane's expected speed beats the current one by this, m/s.
    pub speed_gain: f64,
    /// A leader farther than this does not limit the expected speed, m.
    pub look_ahead: f64,
    /// Minimum gap to the target lane's leader, m.
    pub min_lead_gap: f64,
    /// Minimum gap to the target lane's follower, m, plus `follower_headway` seconds of its
    /// closing speed.
    pub min_follow_gap: f64,
    /// Headway on the target follower's closing speed, s.
    pub follower_headway: f64,
    /// No new change within this many seconds of the last one.
    pub cooldown: f64,
}

impl Default for RuleConfig {
    fn default() -> Self {
        Self {
            speed_gain: 1.0,
            look_ahead: 60.0,
            min_lead_gap: 10.0,
            min_follow_gap: 10.0,
            follower_headway: 2.0,
            cooldown: 3.0,
        }
    }
}

/// A SUMO-like speed-gain lane changer: change when the target lane promises a higher speed and
/// its gaps are safe; the longitudinal control is the same MPC as ACC (on the lane it ends in).
pub struct RuleController {
    current: LaneMpc,
    target: LaneMpc,
    leader: LeaderSpeedFilter,
    reward: RewardConfig,
    rule: RuleConfig,
    bound: FirstInputBound,
    v_safe: f64,
    dt: f64,
    since_change: f64,
}

impl RuleController {
    /// The rule-based controller for `env`.
    pub fn new(env: &EnvConfig, rule: RuleConfig) -> Result<Self> {
        let cfg = lane_mpc_config(env);
        Ok(Self {
            current: LaneMpc::new(&cfg, LaneKind::Current)?,
            target: LaneMpc::new(&cfg, LaneKind::Target)?,
            leader: LeaderSpeedFilter::new(env.mpc.leader_speed_filter_s, env.sim.dt),
            reward: env.reward,
            rule,
            bound: env.mpc.first_input,
            v_safe: env.reward.weights.v_safe,
            dt: env.sim.dt,
            since_change: f64::INFINITY,
        })
    }

    fn expected_speed(&self, gap: f64, leader_speed: f64) -> f64 {
        if gap < self.rule.look_ahead {
            leader_speed.min(self.v_safe)
        } else {
            self.v_safe
        }
    }
}

impl Controller for RuleController {
    fn kind(&self) -> ControllerKind {
        ControllerKind::Rule
    }
    fn reset(&mut self) {
        self.since_change = f64::INFINITY;
        self.leader.reset();
    }
    fn act(&mut self, obs: &Observation) -> Result<Action> {
        self.since_change += self.dt;
        let (mut current, target) = obs.mpc_states(&self.reward);
        current.v_p = self.leader.estimate(obs);
        let r = &self.rule;
        let change = target.is_some()
            && self.since_change >= r.cooldown
            && self.expected_speed(obs.d_tp, obs.v_tp)
                >= self.expected_speed(obs.d_p, obs.v_p) + r.speed_gain
            && obs.d_tp >= r.min_lead_gap
            && obs.d_tf >= r.min_follow_gap + r.follower_headway * (obs.v_tf - obs.v_ego).max(0.0);
        let u0_max = first_input_max(self.bound, obs, self.dt);
        let accel = match (change, target) {
            (true, Some(t)) => {
                self.since_change = 0.0;
                self.leader.reset();
                solve_or_fallback(&mut self.target, &t, u0_max)?
            }
            _ => solve_or_fallback(&mut self.current, &current, u0_max)?,
        };
        Ok(Action {
            accel,
            change_lane: change,
        })
    }
}

/// A trained PASAC policy acting deterministically (the mean action and the argmax weight).
pub struct PasacController {
    agent: Agent,
    scale: ObsScale,
    decoder: ActionDecoder,
    hold: ChangeHold,
    env: EnvConfig,
    action: HybridAction,
    /// Environment steps per decision ([`TrainConfig::decision_steps`](crate::train::TrainConfig::decision_steps)).
    decision_steps: u32,
    /// How far the change's weight must exceed keeping's
    /// ([`TrainConfig::change_margin`](crate::train::TrainConfig::change_margin)).
    change_margin: f64,
    /// Steps since the last decision, in `0..decision_steps`.
    since_decision: u32,
    /// Whether the last `act` decided ([`Controller::decided`]).
    last_decided: bool,
    /// The potential its training reward was shaped with.
    potential: crate::train::Potential,
    /// The environment it was trained in (its reward reads `phi`) and its `reward_scale`.
    trained: (EnvConfig, f64),
}

impl PasacController {
    /// Loads a checkpoint written by the `train` example and checks it fits the environment.
    /// The observation reading is the one the checkpoint was trained with: `env.obs` of the
    /// `train_config.json` beside it ([`crate::train::trained_config`]), `env`'s without one.
    pub fn load(path: &Path, env: &EnvConfig) -> Result<Self> {
        #[allow(deprecated)]
        let device = Device::ndarray();
        let agent = Agent::load(path, device)?;
        let this = Self::from_agent(agent, env)?;
        Ok(match crate::train::trained_config(path)? {
            Some(cfg) => this.with_learner(&cfg),
            None => this,
        })
    }

    /// Feeds the policy as `cfg` trained it: its observation reading (`cfg.env.obs`), its action
    /// reading ([`TrainConfig::action`](crate::train::TrainConfig::action)), its hold after a
    /// lane change ([`TrainConfig::change_hold_s`](crate::train::TrainConfig::change_hold_s)),
    /// its steps per decision
    /// ([`TrainConfig::decision_steps`](crate::train::TrainConfig::decision_steps)) and its
    /// margin for a change ([`TrainConfig::change_margin`](crate::train::TrainConfig::change_margin)).
    pub fn with_learner(mut self, cfg: &crate::train::TrainConfig) -> Self {
        self.scale = cfg.env.obs;
        self.decoder = ActionDecoder::new(cfg.action, &self.env);
        self.hold = ChangeHold::new(cfg.change_hold_s, self.env.sim.dt);
        self.decision_steps = cfg.decision_steps.max(1);
        self.change_margin = cfg.change_margin;
        self.potential = cfg.potential();
        self.trained = (cfg.env, cfg.reward_scale);
        self
    }

    /// The potential its training reward was shaped with (none without a `train_config.json`).
    pub fn potential(&self) -> crate::train::Potential {
        self.potential
    }

    /// What its critics' values lack of our reward's at `obs`: `phi(obs)` of its training
    /// potential under its training environment's reward, in the critics' units (times its
    /// `reward_scale`). 0 for a learner trained without shaping.
    pub fn critic_offset(&self, obs: &Observation) -> f64 {
        let (env, scale) = &self.trained;
        scale * self.potential.phi(obs, env)
    }

    /// Whether the policy keeps state within an episode (a hold after a lane change, a
    /// decision held over several steps, or the MPC under its action reading), so that one
    /// instance must not act for several episodes at once.
    pub fn is_stateful(&self) -> bool {
        self.hold.hold > 0.0 || self.decision_steps > 1 || self.decoder.reading().is_stateful()
    }

    /// Whether the last decision asks to change lanes: the argmax weight, or with a
    /// [`TrainConfig::change_margin`](crate::train::TrainConfig::change_margin) the change's
    /// weight above keeping's by more than it.
    fn wants_change(&self) -> bool {
        if self.change_margin == 0.0 {
            return self.action.discrete == 1;
        }
        let w = &self.action.weights;
        w[1] - w[0] > self.change_margin as f32
    }

    /// Environment steps per decision (from its `train_config.json`; 1 without one).
    pub fn decision_steps(&self) -> u32 {
        self.decision_steps
    }

    /// The observation reading the policy is fed with.
    pub fn obs_scale(&self) -> &ObsScale {
        &self.scale
    }

    /// What the policy's continuous action means (from its `train_config.json`).
    pub fn action_reading(&self) -> ActionReading {
        self.decoder.reading()
    }

    /// A fresh decoder of its action reading in its environment (for probing it at states
    /// outside an episode).
    pub fn action_decoder(&self) -> ActionDecoder {
        ActionDecoder::new(self.decoder.reading(), &self.env)
    }

    /// The agent (for probing its critics).
    pub fn agent_mut(&mut self) -> &mut Agent {
        &mut self.agent
    }

    /// Wraps an agent, checking its observation and action widths.
    pub fn from_agent(agent: Agent, env: &EnvConfig) -> Result<Self> {
        if agent.obs_dim() != OBS_DIM {
            return Err(invalid(
                "checkpoint",
                format!("observation width {} (expected {OBS_DIM})", agent.obs_dim()),
            ));
        }
        let space = agent.action_space();
        if space.num_discrete() != 2 || space.num_continuous() != 1 {
            return Err(invalid(
                "checkpoint",
                format!(
                    "action space with {} discrete and {} continuous (expected 2 and 1)",
                    space.num_discrete(),
                    space.num_continuous()
                ),
            ));
        }
        let action = HybridAction::zeros(space);
        Ok(Self {
            agent,
            scale: env.obs,
            decoder: ActionDecoder::new(ActionReading::Accel, env),
            hold: ChangeHold::new(0.0, env.sim.dt),
            env: *env,
            action,
            decision_steps: 1,
            change_margin: 0.0,
            since_decision: 0,
            last_decided: true,
            potential: crate::train::Potential::default(),
            trained: (*env, 1.0),
        })
    }
}

impl Controller for PasacController {
    fn kind(&self) -> ControllerKind {
        ControllerKind::Pasac
    }
    fn reset(&mut self) {
        self.hold.reset();
        self.decoder.reset();
        self.since_decision = 0;
    }
    /// Decides every `decision_steps` steps, as in training: between decisions the held
    /// continuous action is read again at each step and no change is requested.
    fn act(&mut self, obs: &Observation) -> Result<Action> {
        let (_, holding) = self.hold.observe(obs);
        let decide = self.since_decision == 0;
        self.last_decided = decide;
        if decide {
            let x = obs.normalized(&self.scale);
            self.agent.act_deterministic_into(&x, &mut self.action)?;
        }
        self.since_decision = (self.since_decision + 1) % self.decision_steps;
        let u = f64::from(self.action.continuous[0]);
        let accel = self.decoder.accel(u, obs)?;
        if !accel.is_finite() {
            return Err(EvalError::Invalid {
                field: "pasac action",
                reason: "the policy produced a non-finite acceleration".into(),
            });
        }
        Ok(Action {
            accel,
            change_lane: decide && self.wants_change() && !holding,
        })
    }
    fn decided(&self) -> bool {
        self.last_decided
    }
}

/// Builds a controller of `kind` for `env` (the MPC ones from [`EnvConfig::mpc`]); PASAC needs
/// a checkpoint or an ensemble's manifest ([`load_pasac`]).
pub fn build(
    kind: ControllerKind,
    env: &EnvConfig,
    checkpoint: Option<&Path>,
) -> Result<Box<dyn Controller>> {
    Ok(match kind {
        ControllerKind::Tlacc => Box::new(TlaccController::new(env)?),
        ControllerKind::Acc => Box::new(AccController::new(env)?),
        ControllerKind::Rule => Box::new(RuleController::new(env, RuleConfig::default())?),
        ControllerKind::Pasac => {
            let path = checkpoint
                .ok_or_else(|| invalid("controller pasac", "needs a checkpoint (--checkpoint)"))?;
            load_pasac(path, env)?
        }
    })
}

/// A PASAC policy from `path`: a checkpoint ([`PasacController::load`]) or, for a `.toml` file,
/// an ensemble's manifest ([`EnsembleController::load`](crate::ensemble::EnsembleController::load)).
pub fn load_pasac(path: &Path, env: &EnvConfig) -> Result<Box<dyn Controller>> {
    Ok(if crate::ensemble::is_manifest(path) {
        Box::new(crate::ensemble::EnsembleController::load(path, env)?)
    } else {
        Box::new(PasacController::load(path, env)?)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(d_p: f64, v_p: f64, v_ego: f64) -> Observation {
        Observation {
            d_p,
            d_f: 50.0,
            d_tp: 50.0,
            d_tf: 50.0,
            v_tp: 13.0,
            v_tf: 13.0,
            v_ego,
            a_ego: 0.0,
            v_p,
            v_f: 13.0,
            jerk: 0.0,
            target_lane: Some(1),
            speed_cap: None,
        }
    }

    #[test]
    fn leader_filter_off_passes_the_measurement_through() {
        let mut f = LeaderSpeedFilter::new(0.0, 0.1);
        assert_eq!(f.estimate(&obs(30.0, 12.5, 13.0)), 12.5);
        assert_eq!(f.estimate(&obs(29.95, 12.9, 13.0)), 12.9);
    }

    #[test]
    fn leader_filter_is_a_first_order_lag_that_restarts_on_a_new_leader() {
        let (tau, dt) = (1.0, 0.1);
        let mut f = LeaderSpeedFilter::new(tau, dt);
        // First sight: the measurement itself.
        assert_eq!(f.estimate(&obs(30.0, 12.8, 13.0)), 12.8);
        // Same leader (the gap moved by (v_p - v) dt = -0.02 m): est += 0.1 (12.9 - 12.8).
        let e = f.estimate(&obs(29.98, 12.9, 13.0));
        assert!((e - 12.81).abs() < 1e-12, "{e}");
        // A gap 5 m off the prediction is a new leader: restart at its speed.
        assert_eq!(f.estimate(&obs(35.0, 14.0, 13.0)), 14.0);
        // A braking leader: the estimate may lag, but never sits more than 0.5 m/s above it.
        let e = f.estimate(&obs(35.1, 12.0, 13.0));
        assert!((e - 12.5).abs() < 1e-12, "{e}");
        // After reset: the measurement again.
        f.reset();
        assert_eq!(f.estimate(&obs(35.0, 11.0, 13.0)), 11.0);
    }

    #[test]
    fn leader_filter_estimates_the_mean_of_a_dawdling_leader() {
        // A Krauss leader at its desired speed 12.89 that dawdles afresh every step: the
        // measurement alternates between 12.89 and 12.76; the mean is 12.825.
        let mut f = LeaderSpeedFilter::new(1.0, 0.1);
        let mut d = 30.0;
        let mut e = 0.0;
        for k in 0..200 {
            let v_p = if k % 2 == 0 { 12.89 } else { 12.76 };
            d += (v_p - 12.825) * 0.1;
            e = f.estimate(&obs(d, v_p, 12.825));
        }
        // A first-order lag of 1 s over 0.1 s steps leaves a ripple of about 0.13 * 0.1 / 2.
        assert!((e - 12.825).abs() < 0.01, "{e}");
    }
}
