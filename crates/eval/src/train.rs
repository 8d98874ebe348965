//! Training PASAC on the lane-change environment (Algorithm 1 with Table 2's hyperparameters):
//! the config, the environment as the learner sees it, and (in the private modules `run` and
//! `resume`, re-exported here) the loop, its CSV log, its checkpoints and its training states.

mod reading;
mod resume;
mod run;
mod shaping;

pub use reading::{ActionDecoder, ActionReading};
pub use resume::{config_differences, resume_config};
pub use run::{
    DEFAULT_STATE_EVERY, Progress, StateOptions, StepControl, TrainOutcome, TrainRun, train,
    train_until, train_with,
};
pub use shaping::Potential;

use std::cell::Cell;
use std::path::Path;
use std::rc::Rc;

use pasac::{Bound, HybridAction, HybridActionSpace, PasacConfig, StepOutcome};
use serde::{Deserialize, Serialize};

use crate::controllers::ChangeHold;
use crate::env::{Action, EnvConfig, LaneChangeEnv, OBS_DIM, Observation};
use crate::error::{EvalError, Result, invalid};
use crate::record::TrainLogRow;

/// Everything a training run needs; saved as `train_config.json` beside its checkpoints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Learner steps (paper: 300,000): environment steps while [`Self::decision_steps`] is 1,
    /// decisions otherwise (each `decision_steps` environment steps).
    pub steps: u64,
    /// The one seed of the run (agent and training episodes).
    pub seed: u64,
    /// A checkpoint every this many steps (0: only the final one).
    pub checkpoint_every: u64,
    /// The environment (training density 0.11 veh/s).
    pub env: EnvConfig,
    /// PASAC's hyperparameters (Table 2 defaults; learned alpha was tried and collapsed at 300k
    /// steps, see `results/capped-gaps/README.md`, "Training choices").
    pub pasac: PasacConfig,
    /// Let the learner bootstrap through the road end (store it as a truncation), although the
    /// environment reports it as the end of the episode. Default `true`: the road end only closes
    /// the window the simulation observes, and the observation holds no position to predict it
    /// from (results/README.md, "Readings only the learner feels"). `false` stores it as terminal,
    /// the first sessions' reading, under which the Table 2 runs without the safety checks learned
    /// to speed (every reward is negative, so a terminal road end rewards reaching it sooner).
    pub bootstrap_at_road_end: bool,
    /// Factor on every reward the learner stores (the log and the evaluation keep the
    /// environment's reward). Default 1: the rewards as they are. A scaled reward is the
    /// same task with every temperature divided by the factor and the critics' targets
    /// multiplied by it, which moves the per-step differences above the critics' initial error.
    /// Omitted from `train_config.json` while 1.
    #[serde(skip_serializing_if = "is_one")]
    pub reward_scale: f64,
    /// What the learner's continuous action means ([`ActionReading`]). Default: the commanded
    /// acceleration (eq. 12). Omitted from `train_config.json` while the default; it travels with
    /// the checkpoint there, and [`crate::controllers::PasacController::load`] reads it.
    #[serde(skip_serializing_if = "ActionReading::is_default")]
    pub action: ActionReading,
    /// A hold after each lane change, s: the learner's change requests within it are not passed
    /// on (as TLACC's `mpc.min_change_interval_s`, the same [`crate::controllers::ChangeHold`]).
    /// Default 0: none (the paper's PASAC). It travels with the checkpoint in
    /// `train_config.json`. Omitted there while 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub change_hold_s: f64,
    /// The deterministic policy's margin for a lane change, in `[0, 1)`: it asks to change only
    /// when the change's weight exceeds keeping's by more than this (each weight in `[0, 1]`).
    /// Default 0: the argmax weight (the paper's PASAC). Only the evaluated policy reads it:
    /// training samples its actions as before, so a margin can be set on a trained run's
    /// `train_config.json` and chosen on validation traffic (round 27). It travels with the
    /// checkpoint there; omitted while 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub change_margin: f64,
    /// Environment steps per learner decision (>= 1). Default 1: the learner acts every 0.1 s
    /// step (the paper's PASAC). With `k > 1` its continuous action is applied at each of the
    /// next `k` steps (read by [`Self::action`] at each), its change request only at the
    /// first, and it stores the sum of their rewards as one transition: `pasac.gamma` and every
    /// count of the learner (`steps`, `checkpoint_every`, the buffer, `learning_starts`) are
    /// per decision, so the critics see a `k` times longer horizon through `k` times fewer
    /// bootstraps. It travels with the checkpoint in `train_config.json`; omitted there while 1.
    #[serde(skip_serializing_if = "is_one_u32")]
    pub decision_steps: u32,
    /// Potential-based shaping of the leader gap (Ng, Harada and Russell 1999), `lambda >= 0`:
    /// the learner stores `r + gamma phi(s') - phi(s)` with `phi(s) = -lambda c(s) / (1 -
    /// gamma)`, `c(s)` the leader-gap cost of one step at the observed gap (`phi = 0` after a
    /// terminal step). Every episode's shaped return is its return minus `phi(s_0)`, so the
    /// order of policies under our reward is unchanged; with `lambda` = [`Self::decision_steps`]
    /// (1 for the paper's PASAC), `phi` is what staying at this gap would cost for ever, so opening
    /// the gap pays at once instead of over the seconds it takes. Default 0: none. Omitted from
    /// `train_config.json` while 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub leader_gap_potential: f64,
    /// Potential-based shaping of the speed error, `lambda >= 0`, added to the same `phi` as
    /// [`Self::leader_gap_potential`]: `phi(s) -= lambda c_v(s) / (1 - gamma)` with `c_v(s)` the
    /// speed term's cost of one step at the observed speed. With `lambda` =
    /// [`Self::decision_steps`], every decision that brings the speed closer to `v_safe` then pays
    /// at once what it saves for ever, where unshaped it pays a decision's worth. Default 0: none.
    /// Omitted from `train_config.json` while 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub speed_potential: f64,
    /// The speed potential's error read smooth within this width, m/s (Huber: `e^2 / (2 width)`
    /// inside, `|e| - width / 2` outside): `|e|` has a kink at the set speed, which the shaped
    /// critics must learn as one. Any potential leaves the order of policies unchanged. Default 0:
    /// `|e|`, the speed term's own cost. Omitted from `train_config.json` while 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub speed_potential_width: f64,
    /// The speed potential's look-ahead behind a leader, `T` s: it reads the speed error of
    /// `min(v_ego, v_p + (d_p - d_safe) / T)` (the speed that closes the gap to `d_safe` within
    /// `T`) instead of `v_ego`'s. Read on the ego's own speed, the potential pays at once for
    /// speeding up toward a slower leader, as if the set speed could then be held for ever, and
    /// only critics that have learned the leader's state undo it; read this way, closing on a
    /// slower leader lowers `phi`. Any potential leaves the order of policies unchanged. Default
    /// 0: `v_ego`. Omitted from `train_config.json` while 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub speed_potential_horizon_s: f64,
    /// Potential-based shaping of the gap to the follower in the ego's lane, `lambda >= 0`, added
    /// to the same `phi`: `phi(s) -= lambda c_f(s) / (1 - gamma)` with `c_f(s)` the follower-gap
    /// cost of one step at the observed gap. Default 0: none. Omitted from `train_config.json`
    /// while 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub follower_gap_potential: f64,
    /// A cost on the learner's command above the safe-speed cap, `lambda >= 0`: the learner
    /// stores `r - lambda scale(dt) excess` at each step, `excess = max(0, v + a dt - cap) / dt`
    /// the acceleration the cap cut off, m/s² (0 without a cap). The cap overrides any command
    /// above it, so the critics' Q is flat there and the actor's gradient cannot point below the
    /// cap: a learner riding the cap behind a slow leader stays there. The cost points it to the
    /// cap. Wherever the learner can command what the cap executes, that command costs nothing, so
    /// the cost only orders commands with the same outcome; where it cannot (the cap braking
    /// harder than `a_min`, or falling faster than `max_change` a step under a change-of-
    /// acceleration reading) the cost cannot be avoided and does change the values there.
    /// Default 0: none. Omitted from `train_config.json` while 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub cap_excess_cost: f64,
    /// Training flows, veh/s: training episode seed `s` runs at `densities[s % len]`, so the
    /// learner meets the denser traffic's states (a slow leader with the other lane blocked)
    /// more often than the one flow of `env` shows them. Empty (the default): `env.sim.flow.rate`
    /// alone. Each must be > 0 (an empty road teaches nothing about traffic). Only training sees
    /// it; evaluation keeps its own densities.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub densities: Vec<f64>,
    /// Learners trained together on the run's one stream of experience (>= 1; issue 27, round
    /// 20): learner `k % members` acts in training episode `k`, every learner stores every
    /// transition and takes its own updates ([`pasac::train_shared`]), learner `k` seeded
    /// [`member_seed`]`(seed, k)`. The run's policy is then an ensemble
    /// ([`crate::ensemble`]): `member<k>/final.pasac` under the output folder and the manifest
    /// `final.toml` over them (the median command, the majority lane decision). `steps` counts
    /// the one stream, so the members share its budget. Training states hold one learner, so
    /// a run with more than one keeps none (`--state-every 0`) and cannot resume. Default 1: one
    /// learner, `final.pasac`. Omitted from `train_config.json` while 1.
    #[serde(skip_serializing_if = "is_one_usize")]
    pub members: usize,
    /// How an ensemble's manifest combines its members' commands ([`crate::ensemble::Combine`];
    /// read only with [`Self::members`] > 1). Default: the median. Omitted from
    /// `train_config.json` while the default.
    #[serde(skip_serializing_if = "is_median")]
    pub ensemble_accel: crate::ensemble::Combine,
    /// The run's last policies acting as one (>= 1; issue 27, round 21, a snapshot ensemble):
    /// with `k > 1` the run also writes the manifest `final.toml` ([`crate::ensemble`], combined
    /// by [`Self::ensemble_accel`]) over `final.pasac` and the `k - 1` checkpoints before it
    /// (every [`Self::checkpoint_every`] steps, so that must be > 0 and `(k - 1)
    /// checkpoint_every < steps`). One learner, one stream: the budget is the run's. A run
    /// stopped early lists the checkpoints it wrote before it stopped. Needs [`Self::members`] 1.
    /// Default 1: `final.pasac` alone. Omitted from `train_config.json` while 1.
    #[serde(skip_serializing_if = "is_one_usize")]
    pub snapshots: usize,
}

fn is_median(c: &crate::ensemble::Combine) -> bool {
    *c == crate::ensemble::Combine::Median
}

/// The seed of learner `k` of a run seeded `seed` ([`TrainConfig::members`]): `seed` itself for
/// the first, so that a one-learner run is the run it always was.
pub fn member_seed(seed: u64, k: usize) -> u64 {
    seed.wrapping_add((k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

fn is_one_usize(x: &usize) -> bool {
    *x == 1
}

fn is_one_u32(x: &u32) -> bool {
    *x == 1
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

fn is_one(x: &f64) -> bool {
    *x == 1.0
}

impl TrainConfig {
    /// The potential the learner's reward is shaped with.
    pub fn potential(&self) -> Potential {
        Potential {
            leader_gap: self.leader_gap_potential,
            speed: self.speed_potential,
            speed_width: self.speed_potential_width,
            speed_horizon_s: self.speed_potential_horizon_s,
            follower_gap: self.follower_gap_potential,
            gamma: f64::from(self.pasac.gamma),
        }
    }

    /// Checks every field (the environment's and the learner's included).
    pub fn validate(&self) -> Result<()> {
        self.env.validate()?;
        self.pasac
            .validate()
            .map_err(|e| invalid("pasac", e.to_string()))?;
        if !(self.reward_scale.is_finite() && self.reward_scale > 0.0) {
            return Err(invalid(
                "reward_scale",
                format!("must be finite and > 0, got {}", self.reward_scale),
            ));
        }
        if !(self.change_hold_s.is_finite() && self.change_hold_s >= 0.0) {
            return Err(invalid(
                "change_hold_s",
                format!("must be finite and >= 0, got {}", self.change_hold_s),
            ));
        }
        if !(self.change_margin.is_finite() && (0.0..1.0).contains(&self.change_margin)) {
            return Err(invalid(
                "change_margin",
                format!("must be finite and in [0, 1), got {}", self.change_margin),
            ));
        }
        let non_negative = |field: &'static str, x: f64| {
            if x.is_finite() && x >= 0.0 {
                Ok(())
            } else {
                Err(invalid(field, format!("must be finite and >= 0, got {x}")))
            }
        };
        non_negative("cap_excess_cost", self.cap_excess_cost)?;
        for &rate in &self.densities {
            if !(rate.is_finite() && rate > 0.0) {
                return Err(invalid(
                    "densities",
                    format!("every flow must be finite and > 0 veh/s, got {rate}"),
                ));
            }
        }
        non_negative("speed_potential_width", self.speed_potential_width)?;
        non_negative("speed_potential_horizon_s", self.speed_potential_horizon_s)?;
        for (field, lambda) in [
            ("leader_gap_potential", self.leader_gap_potential),
            ("speed_potential", self.speed_potential),
            ("follower_gap_potential", self.follower_gap_potential),
        ] {
            non_negative(field, lambda)?;
            if lambda > 0.0 && self.pasac.gamma >= 1.0 {
                return Err(invalid(
                    field,
                    "needs pasac.gamma < 1 (the potential is a cost over 1 / (1 - gamma) steps)",
                ));
            }
        }
        if self.decision_steps == 0 {
            return Err(invalid("decision_steps", "must be >= 1, got 0"));
        }
        if self.members == 0 {
            return Err(invalid("members", "must be >= 1, got 0"));
        }
        if self.snapshots == 0 {
            return Err(invalid("snapshots", "must be >= 1, got 0"));
        }
        if self.snapshots > 1 {
            if self.members > 1 {
                return Err(invalid(
                    "snapshots",
                    format!(
                        "{} snapshots of {} learners: a snapshot ensemble needs members = 1",
                        self.snapshots, self.members
                    ),
                ));
            }
            let before = (self.snapshots as u64 - 1).saturating_mul(self.checkpoint_every);
            if self.checkpoint_every == 0 || before >= self.steps {
                return Err(invalid(
                    "snapshots",
                    format!(
                        "{} snapshots need {} checkpoints before the final one: checkpoint_every \
                         must be > 0 and (snapshots - 1) * checkpoint_every < steps, got \
                         checkpoint_every {} and steps {}",
                        self.snapshots,
                        self.snapshots - 1,
                        self.checkpoint_every,
                        self.steps
                    ),
                ));
            }
        }
        self.action.validate(self.env.sim.dt)
    }
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            steps: 300_000,
            seed: 1,
            checkpoint_every: 50_000,
            env: EnvConfig::default(),
            pasac: PasacConfig::default(),
            bootstrap_at_road_end: true,
            reward_scale: 1.0,
            action: ActionReading::Accel,
            change_hold_s: 0.0,
            change_margin: 0.0,
            decision_steps: 1,
            leader_gap_potential: 0.0,
            speed_potential: 0.0,
            speed_potential_width: 0.0,
            speed_potential_horizon_s: 0.0,
            follower_gap_potential: 0.0,
            cap_excess_cost: 0.0,
            densities: Vec::new(),
            members: 1,
            ensemble_accel: crate::ensemble::Combine::Median,
            snapshots: 1,
        }
    }
}

/// The paper's hybrid action space: `{keep, change}` with one shared acceleration in
/// `[a_min, a_max]`.
pub fn action_space(env: &EnvConfig) -> Result<HybridActionSpace> {
    learner_action_space(env, &ActionReading::Accel)
}

/// The learner's hybrid action space under `reading`: `{keep, change}` with one shared
/// continuous action in [`ActionReading::bound`].
pub fn learner_action_space(env: &EnvConfig, reading: &ActionReading) -> Result<HybridActionSpace> {
    let (lo, hi) = reading.bound(env);
    HybridActionSpace::new(2, vec![Bound::new(lo as f32, hi as f32)], Vec::new())
        .map_err(|e| invalid("action space", e.to_string()))
}

/// The seed of training episode `k` of a run seeded `seed` (below 2^40, apart from evaluation).
pub fn training_episode_seed(seed: u64, k: u64) -> u64 {
    (seed.wrapping_mul(1_000_003).wrapping_add(k)) & ((1u64 << 40) - 1)
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> EvalError + '_ {
    move |source| EvalError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// What the adapter saw of the episode in progress, for the log row.
#[derive(Debug, Default, Clone, Copy)]
struct EpisodeLog {
    reward: f64,
    steps: u64,
    collided: bool,
}

/// The lane-change environment as `pasac` trains on it: observations normalised by
/// [`EnvConfig::obs`], the hybrid action decoded into [`Action`], and, with
/// `bootstrap_at_road_end`, the road end handed to the learner as a truncation.
pub struct PasacEnv {
    /// One environment per training flow ([`TrainConfig::densities`]); episode seeds pick one.
    envs: Vec<LaneChangeEnv>,
    /// The environment of the episode in progress.
    active: usize,
    bootstrap_at_road_end: bool,
    reward_scale: f64,
    action: ActionDecoder,
    hold: ChangeHold,
    decision_steps: u32,
    /// The shaping potential; all weights 0: no shaping.
    potential: Potential,
    /// [`TrainConfig::cap_excess_cost`].
    cap_excess_cost: f64,
    seed: u64,
    log: EpisodeLog,
    /// The last finished episode, shared with the training callback (which cannot borrow the
    /// environment while the loop drives it).
    finished: Rc<Cell<EpisodeLog>>,
}

impl PasacEnv {
    /// Wraps `env`.
    pub fn new(env: LaneChangeEnv, bootstrap_at_road_end: bool) -> Self {
        let dt = env.config().sim.dt;
        let action = ActionDecoder::new(ActionReading::Accel, env.config());
        Self {
            envs: vec![env],
            active: 0,
            bootstrap_at_road_end,
            reward_scale: 1.0,
            action,
            hold: ChangeHold::new(0.0, dt),
            decision_steps: 1,
            potential: Potential::default(),
            cap_excess_cost: 0.0,
            seed: 0,
            log: EpisodeLog::default(),
            finished: Rc::default(),
        }
    }

    /// Multiplies every reward handed to the learner by `factor` ([`TrainConfig::reward_scale`]).
    pub fn with_reward_scale(mut self, factor: f64) -> Self {
        self.reward_scale = factor;
        self
    }

    /// Reads the learner's continuous action as `reading` says ([`TrainConfig::action`]).
    pub fn with_action_reading(mut self, reading: ActionReading) -> Self {
        self.action = ActionDecoder::new(reading, self.env().config());
        self
    }

    /// Passes no change request on for `hold_s` seconds after a lane change
    /// ([`TrainConfig::change_hold_s`]).
    pub fn with_change_hold(mut self, hold_s: f64) -> Self {
        self.hold = ChangeHold::new(hold_s, self.env().config().sim.dt);
        self
    }

    /// Holds each learner action for `k` environment steps ([`TrainConfig::decision_steps`];
    /// 0 is read as 1).
    pub fn with_decision_steps(mut self, k: u32) -> Self {
        self.decision_steps = k.max(1);
        self
    }

    /// Shapes the learner's reward with `potential` ([`TrainConfig::potential`]).
    pub fn with_potential(mut self, potential: Potential) -> Self {
        self.potential = potential;
        self
    }

    /// Charges the learner `lambda` per m/s² of command above the safe-speed cap
    /// ([`TrainConfig::cap_excess_cost`]).
    pub fn with_cap_excess_cost(mut self, lambda: f64) -> Self {
        self.cap_excess_cost = lambda;
        self
    }

    /// What [`TrainConfig::cap_excess_cost`] charges for commanding `accel` at `obs`.
    fn cap_excess(&self, obs: &Observation, accel: f64) -> f64 {
        let cfg = self.env().config();
        let dt = cfg.sim.dt;
        let Some(cap) = obs.speed_cap.filter(|_| self.cap_excess_cost > 0.0) else {
            return 0.0;
        };
        let a = accel.clamp(cfg.sim.ego.a_min, cfg.sim.ego.a_max);
        let excess = ((obs.v_ego + a * dt).max(0.0) - cap.max(0.0)).max(0.0) / dt;
        self.cap_excess_cost * cfg.reward.scale(dt) * excess
    }

    /// The potential `phi` of an observation (0 without shaping).
    fn phi(&self, obs: &Observation) -> f64 {
        self.potential.phi(obs, self.env().config())
    }

    /// Trains at each flow of `densities` in turn, veh/s ([`TrainConfig::densities`]): episode
    /// seed `s` runs at `densities[s % len]`, so a resumed run draws the same traffic as one that
    /// was never stopped. Each flow gets its own environment, a copy of the wrapped one's config
    /// at that flow (the wrapped one itself serves its own flow, so no backend is launched twice
    /// for it); an empty list keeps the wrapped environment alone.
    pub fn with_densities(mut self, densities: &[f64]) -> Result<Self> {
        if densities.is_empty() {
            return Ok(self);
        }
        let wrapped = self.envs.swap_remove(self.active);
        let template = *wrapped.config();
        let mut wrapped = Some(wrapped);
        let mut envs = Vec::with_capacity(densities.len());
        for &rate in densities {
            let env = match wrapped.take_if(|e| e.config().sim.flow.rate == rate) {
                Some(e) => e,
                None => {
                    let mut cfg = template;
                    cfg.sim.flow.rate = rate;
                    LaneChangeEnv::new(cfg, self.seed)?
                }
            };
            envs.push(env);
        }
        self.envs = envs;
        self.active = 0;
        Ok(self)
    }

    /// The environment of the episode in progress (before the first reset: the first flow's).
    pub fn inner(&self) -> &LaneChangeEnv {
        self.env()
    }

    fn env(&self) -> &LaneChangeEnv {
        &self.envs[self.active]
    }

    fn env_mut(&mut self) -> &mut LaneChangeEnv {
        &mut self.envs[self.active]
    }
}

impl pasac::Environment for PasacEnv {
    type Error = EvalError;

    fn obs_dim(&self) -> usize {
        OBS_DIM
    }

    /// `None` starts the episode after the last one (its seed plus one).
    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<()> {
        self.seed = seed.unwrap_or(self.seed.wrapping_add(1));
        self.active = (self.seed % self.envs.len() as u64) as usize;
        let seed = self.seed;
        let o = self.env_mut().reset(seed)?;
        obs.copy_from_slice(&o.normalized(&self.env().config().obs));
        self.log = EpisodeLog::default();
        self.hold.reset();
        self.action.reset();
        Ok(())
    }

    fn step(&mut self, action: &HybridAction, next_obs: &mut [f32]) -> Result<StepOutcome> {
        let u = f64::from(action.continuous[0]);
        let phi_before = self.phi(&self.env().observation());
        let mut reward = 0.0;
        let mut k = 0;
        let s = loop {
            let obs = self.env().observation();
            let accel = self.action.accel(u, &obs)?;
            let excess_cost = self.cap_excess(&obs, accel);
            let (_, holding) = self.hold.observe(&obs);
            let s = self.env_mut().step(Action {
                accel,
                change_lane: k == 0 && action.discrete == 1 && !holding,
            })?;
            reward += s.reward - excess_cost;
            self.log.reward += s.reward;
            self.log.steps += 1;
            k += 1;
            if s.terminated || s.truncated || k >= self.decision_steps {
                break s;
            }
        };
        next_obs.copy_from_slice(&s.obs.normalized(&self.env().config().obs));
        let road_end = self.bootstrap_at_road_end
            && matches!(s.info.status, traffic_sim::EpisodeStatus::ReachedEnd);
        self.log.collided = matches!(s.info.status, traffic_sim::EpisodeStatus::Collision(_));
        if s.terminated || s.truncated {
            self.finished.set(self.log);
        }
        let terminal = s.terminated && !road_end;
        if self.potential.shapes() {
            let phi_after = if terminal { 0.0 } else { self.phi(&s.obs) };
            reward += self.potential.gamma * phi_after - phi_before;
        }
        Ok(StepOutcome {
            reward: (reward * self.reward_scale) as f32,
            terminated: terminal,
            truncated: s.truncated || road_end,
        })
    }
}

/// The `train_config.json` that [`train`] wrote beside `checkpoint`: `None` without one, an error
/// naming the file when it cannot be read, does not parse or holds a value
/// [`TrainConfig::validate`] refuses (a hand-edited file would otherwise build its controller
/// from it).
pub fn trained_config(checkpoint: &Path) -> Result<Option<TrainConfig>> {
    let Some(dir) = checkpoint.parent() else {
        return Ok(None);
    };
    let path = dir.join("train_config.json");
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(io(&path)(e)),
    };
    let config: TrainConfig = serde_json::from_str(&text)
        .map_err(|e| invalid("train_config.json", format!("{}: {e}", path.display())))?;
    config
        .validate()
        .map_err(|e| invalid("train_config.json", format!("{}: {e}", path.display())))?;
    Ok(Some(config))
}

/// Reads a training log written by [`train`].
pub fn read_log(path: &Path) -> Result<Vec<TrainLogRow>> {
    let mut rdr = csv::Reader::from_path(path)
        .map_err(|e| invalid("train log", format!("{}: {e}", path.display())))?;
    rdr.deserialize()
        .map(|r| r.map_err(|e| invalid("train log", format!("{}: {e}", path.display()))))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trained_config_refuses_a_value_validate_refuses_and_names_the_file() {
        let dir = std::env::temp_dir().join(format!("lanechange-trained-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let checkpoint = dir.join("final.pasac");
        let mut config = TrainConfig::default();
        std::fs::write(
            dir.join("train_config.json"),
            serde_json::to_string(&config).unwrap(),
        )
        .unwrap();
        assert_eq!(trained_config(&checkpoint).unwrap(), Some(config.clone()));
        // A discount above 1 parses as an f32 but is no discount.
        config.pasac.gamma = 1.5;
        std::fs::write(
            dir.join("train_config.json"),
            serde_json::to_string(&config).unwrap(),
        )
        .unwrap();
        let e = trained_config(&checkpoint).unwrap_err().to_string();
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(
            e.contains("train_config.json") && e.contains("gamma"),
            "{e}"
        );
        assert!(e.contains(&dir.display().to_string()), "{e}");
    }

    #[test]
    fn the_speed_potential_with_a_horizon_reads_what_the_leader_allows_by_hand() {
        let env = EnvConfig::default();
        let p = Potential {
            speed: 1.0,
            speed_horizon_s: 8.0,
            gamma: 0.97,
            ..Potential::default()
        };
        let obs = |d_p: f64, v_p: f64, v_ego: f64| Observation {
            d_p,
            v_p,
            v_ego,
            ..Observation::default()
        };
        // 15 m behind a leader at 11.3 m/s: 11.3 + (15 - 25) / 8 = 10.05 m/s, below the ego's 13.
        let close = obs(15.0, 11.3, 13.0);
        assert!((p.sustained_speed(&close, &env) - 10.05).abs() < 1e-12);
        let by_hand = -0.445 * 0.72 * (13.89 - 10.05) / 0.03;
        assert!(
            (p.phi(&close, &env) - by_hand).abs() < 1e-9,
            "{}",
            p.phi(&close, &env)
        );
        // A far leader (11.3 + 75 / 8 = 20.7 m/s) or none: the ego's own speed.
        assert_eq!(p.sustained_speed(&obs(100.0, 11.3, 13.0), &env), 13.0);
        assert_eq!(p.sustained_speed(&obs(200.0, 13.0, 13.0), &env), 13.0);
        // Without a horizon the leader is not read.
        let plain = Potential {
            speed_horizon_s: 0.0,
            ..p
        };
        assert_eq!(plain.sustained_speed(&close, &env), 13.0);
        // Closing on the slower leader lowers phi with the horizon, raises it without: 1 m nearer
        // at 0.2 m/s faster.
        let nearer = obs(14.0, 11.3, 13.2);
        assert!(p.phi(&nearer, &env) < p.phi(&close, &env));
        assert!(plain.phi(&nearer, &env) > plain.phi(&close, &env));
        let bad = TrainConfig {
            speed_potential_horizon_s: -1.0,
            ..TrainConfig::default()
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("speed_potential_horizon_s"), "{e}");
    }

    #[test]
    fn training_densities_take_turns_by_episode_seed() {
        use pasac::Environment;
        let env = LaneChangeEnv::new(EnvConfig::default(), 1).unwrap();
        let mut mixed = PasacEnv::new(env, true)
            .with_densities(&[0.05, 0.11, 0.2])
            .unwrap();
        let mut obs = [0.0f32; OBS_DIM];
        // Seed s runs at densities[s % 3], whatever the order the seeds come in.
        for (seed, rate) in [(7, 0.11), (5, 0.2), (9, 0.05), (3, 0.05), (4, 0.11)] {
            mixed.reset(Some(seed), &mut obs).unwrap();
            assert_eq!(mixed.inner().config().sim.flow.rate, rate, "seed {seed}");
        }
        // `None` is the next seed, 5: the third flow.
        mixed.reset(None, &mut obs).unwrap();
        assert_eq!(mixed.inner().config().sim.flow.rate, 0.2);
        // The same seed at the same flow is the same traffic as a lone environment's.
        let mut lone = LaneChangeEnv::new(EnvConfig::with_density(0.2), 1).unwrap();
        let o = lone.reset(5).unwrap();
        assert_eq!(o.normalized(&EnvConfig::default().obs), obs);
        // A flow that is not one is refused by name.
        let bad = TrainConfig {
            densities: vec![0.11, -0.1],
            ..TrainConfig::default()
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("densities")
        );
        let unchanged = PasacEnv::new(LaneChangeEnv::new(EnvConfig::default(), 1).unwrap(), true)
            .with_densities(&[])
            .unwrap();
        assert_eq!(unchanged.inner().config().sim.flow.rate, 0.11);
    }

    #[test]
    fn the_three_potentials_add_up_to_phi_by_hand() {
        let env = LaneChangeEnv::new(EnvConfig::default(), 1).unwrap();
        let mut obs = env.observation();
        (obs.d_p, obs.d_f, obs.v_ego) = (15.0, 10.0, 13.0);
        let mut p = Potential {
            leader_gap: 1.0,
            speed: 2.0,
            follower_gap: 3.0,
            gamma: 0.9,
            ..Potential::default()
        };
        let shaped = PasacEnv::new(env, true).with_potential(p);
        // Defaults: scale 0.445 a step, w1 0.5, w2 0.4, w3 0.72, d_safe 25, v_safe 13.89; only
        // the shortfall below d_safe costs.
        let cost = 1.0 * 0.5 * 10.0 + 2.0 * 0.72 * 0.89 + 3.0 * 0.4 * 15.0;
        let by_hand = -0.445 * cost / 0.1;
        assert!(
            (shaped.phi(&obs) - by_hand).abs() < 1e-9,
            "{}",
            shaped.phi(&obs)
        );
        // Smoothed within 0.2 m/s, an error of 0.89 m/s reads 0.89 - 0.1, one of 0.1 reads 0.1^2
        // / 0.4 = 0.025.
        p.speed_width = 0.2;
        let mut smooth = PasacEnv::new(LaneChangeEnv::new(EnvConfig::default(), 1).unwrap(), true)
            .with_potential(p);
        let by_hand = -0.445 * (cost - 2.0 * 0.72 * 0.1) / 0.1;
        assert!((smooth.phi(&obs) - by_hand).abs() < 1e-9);
        p.leader_gap = 0.0;
        p.follower_gap = 0.0;
        smooth = smooth.with_potential(p);
        obs.v_ego = 13.99;
        assert!((smooth.phi(&obs) + 0.445 * 2.0 * 0.72 * 0.025 / 0.1).abs() < 1e-9);
    }

    #[test]
    fn the_cap_excess_cost_charges_the_acceleration_the_cap_cuts_off_by_hand() {
        let env = LaneChangeEnv::new(EnvConfig::default(), 1).unwrap();
        let mut obs = env.observation();
        (obs.v_ego, obs.speed_cap) = (13.0, Some(13.05));
        let charged = PasacEnv::new(env, true).with_cap_excess_cost(2.0);
        // +1 m/s² would reach 13.1 m/s in 0.1 s; the cap keeps 13.05, cutting off 0.5 m/s²:
        // 2 * 0.445 * 0.5.
        assert!((charged.cap_excess(&obs, 1.0) - 0.445).abs() < 1e-9);
        // A command the cap lets through, and any command without a cap, cost nothing; a command
        // beyond a_max is charged as the clipped one the ego receives (2.6 m/s²: 2.1 cut off).
        assert_eq!(charged.cap_excess(&obs, 0.4), 0.0);
        assert!((charged.cap_excess(&obs, 9.0) - 2.0 * 0.445 * 2.1).abs() < 1e-9);
        obs.speed_cap = None;
        assert_eq!(charged.cap_excess(&obs, 1.0), 0.0);
    }
}
