//! Probing a controller where the task is simplest, the empty road: what PASAC's critics think of
//! the set speed (V and Q swept over the ego's speed and the acceleration, and the greedy action
//! along the sweep), and where a controller's closed loop settles from 1 m/s below and above it;
//! and one step from it, PASAC's lane decision behind a slow leader with the other lane free
//! ([`behind_leader`]). `cargo run --release --example probe` prints all three.

use pasac::HybridAction;

use crate::controllers::{Controller, PasacController};
use crate::env::{EnvConfig, LaneChangeEnv, Observation};
use crate::error::Result;
use traffic_sim::StartProtocol;

/// The empty road: no traffic (flow 0, so the warm-up leaves the road empty), the ego alone at
/// `speed` m/s, under `base`'s road, reward and safety checks.
pub fn empty_road(base: &EnvConfig, speed: f64) -> EnvConfig {
    let mut cfg = *base;
    cfg.sim.flow.rate = 0.0;
    cfg.scenario.start = StartProtocol::Traffic;
    cfg.scenario.ego_speed = speed;
    cfg
}

/// The observation of the ego alone on the empty road at `speed` with acceleration `accel`: what
/// the environment reports there (every neighbour absent, at the sensing range).
pub fn free_road_observation(base: &EnvConfig, speed: f64, accel: f64) -> Result<Observation> {
    let env = LaneChangeEnv::new(empty_road(base, speed), 1)?;
    let mut obs = env.observation();
    obs.a_ego = accel;
    obs.jerk = 0.0;
    Ok(obs)
}

/// One speed of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// Ego speed, m/s.
    pub speed: f64,
    /// `V(s)` on the free road with `a_ego = 0` (under our reward: plus the training potential
    /// `phi(s)` of a shaped learner, [`PasacController::critic_offset`]).
    pub value: f32,
    /// `min_i Q_i(s, (w, a))` at each acceleration `a` of the sweep, with `w` the greedy
    /// policy's discrete weights there (its lane choice).
    pub q_keep: Vec<f32>,
    /// The greedy policy's acceleration, m/s².
    pub greedy_accel: f64,
    /// Whether the greedy policy asks to change lanes.
    pub greedy_change: bool,
}

/// V, Q over `accels` (keep lane) and the greedy action at each of `speeds` on the free road
/// with `a_ego = 0`, for a PASAC controller (fed as it was trained: its observation reading and
/// its action reading).
pub fn sweep(
    pasac: &mut PasacController,
    base: &EnvConfig,
    speeds: &[f64],
    accels: &[f64],
) -> Result<Vec<SweepRow>> {
    let mut rows = Vec::with_capacity(speeds.len());
    let mut q = Vec::new();
    for &v in speeds {
        let obs = free_road_observation(base, v, 0.0)?;
        let x = obs.normalized(pasac.obs_scale());
        let mut decoder = pasac.action_decoder();
        // A shaped learner's critics hold Q - phi: phi added back reads them under our reward.
        let phi = pasac.critic_offset(&obs) as f32;
        let value = pasac.agent_mut().state_value(&x)? + phi;
        let greedy = pasac.agent_mut().act_deterministic(&x)?;
        let mut q_keep = Vec::with_capacity(accels.len());
        for &a in accels {
            // A fresh episode for each: the probe's states are not a trajectory.
            decoder.reset();
            let u = decoder.action_for(a, &obs)?;
            // The greedy weights with the swept acceleration: the critics' view of "this lane
            // choice, that acceleration".
            let action = HybridAction {
                continuous: vec![u as f32],
                ..greedy.clone()
            };
            pasac.agent_mut().q_values_into(&x, &action, &mut q)?;
            q_keep.push(q.iter().copied().fold(f32::INFINITY, f32::min) + phi);
        }
        // A fresh episode at each speed: without it a policy that holds its decisions would
        // report the first speed's action at the next ones.
        pasac.reset();
        let greedy_env = pasac.act(&obs)?;
        rows.push(SweepRow {
            speed: v,
            value,
            q_keep,
            greedy_accel: greedy_env.accel,
            greedy_change: greedy_env.change_lane,
        });
    }
    Ok(rows)
}

/// One gap of [`behind_leader`]: what the critics think of changing lanes there.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneDecisionRow {
    /// Gap to the slow leader, m.
    pub gap: f64,
    /// `min_i Q_i` of keeping the lane with the greedy acceleration (plus `phi(s)` for a shaped
    /// learner, as [`SweepRow::value`]).
    pub q_keep: f32,
    /// `min_i Q_i` of asking to change with the same acceleration.
    pub q_change: f32,
    /// Whether the greedy policy asks to change lanes.
    pub greedy_change: bool,
    /// The acceleration the greedy policy commands, m/s² (from `a_ego = 0`).
    pub greedy_accel: f64,
}

/// The ego at the set speed (`a_ego = 0`) behind a leader at `leader_speed` m/s, `gap` m ahead
/// for each of `gaps`, with the other lane free and nobody behind: Q of keeping and of changing
/// lanes (both with the greedy acceleration, min over critics) and the greedy lane choice. A
/// critic that knows the task values the change above keeping wherever the leader is slower and
/// the gap is short, since the other lane costs nothing but the change.
pub fn behind_leader(
    pasac: &mut PasacController,
    base: &EnvConfig,
    leader_speed: f64,
    gaps: &[f64],
) -> Result<Vec<LaneDecisionRow>> {
    let v = base.reward.weights.v_safe;
    let free = free_road_observation(base, v, 0.0)?;
    let mut rows = Vec::with_capacity(gaps.len());
    let mut q = Vec::new();
    for &gap in gaps {
        let obs = Observation {
            d_p: gap,
            v_p: leader_speed,
            ..free
        };
        let x = obs.normalized(pasac.obs_scale());
        let phi = pasac.critic_offset(&obs) as f32;
        let greedy = pasac.agent_mut().act_deterministic(&x)?;
        let mut q_of = |discrete: usize| -> Result<f32> {
            let mut weights = vec![0.0; greedy.weights.len()];
            weights[discrete] = 1.0;
            let action = HybridAction {
                discrete,
                weights,
                continuous: greedy.continuous.clone(),
            };
            pasac.agent_mut().q_values_into(&x, &action, &mut q)?;
            Ok(q.iter().copied().fold(f32::INFINITY, f32::min) + phi)
        };
        let (q_keep, q_change) = (q_of(0)?, q_of(1)?);
        let u = f64::from(greedy.continuous[0]);
        rows.push(LaneDecisionRow {
            gap,
            q_keep,
            q_change,
            greedy_change: greedy.discrete == 1,
            greedy_accel: pasac.action_decoder().accel(u, &obs)?,
        });
    }
    Ok(rows)
}

/// The critics at one observation ([`critics_at`]), under our reward (plus `phi(s)` for a shaped
/// learner, as [`SweepRow::value`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticsAt {
    /// `V(s)`.
    pub value: f32,
    /// `min_i Q_i` of keeping the lane with the greedy continuous action.
    pub q_keep: f32,
    /// `min_i Q_i` of keeping the lane with the continuous action at the low end of its bound
    /// (the hardest braking the learner can command at once).
    pub q_keep_brake: f32,
    /// `min_i Q_i` of asking to change lanes with the greedy continuous action.
    pub q_change: f32,
}

/// What the critics think at `obs` of the greedy action, of braking as hard as the learner can
/// instead (the low end of its action's bound under `base`), and of changing lanes: the probe of
/// a state met in an episode (the trace's `--critics` columns). `q_change` values the request
/// even where the policy's hold after a change would drop it. A critic that knows the task ranks braking above the greedy action
/// wherever the ego rides inside `d_safe` behind a leader it cannot pass.
pub fn critics_at(
    pasac: &mut PasacController,
    obs: &Observation,
    base: &EnvConfig,
) -> Result<CriticsAt> {
    let x = obs.normalized(pasac.obs_scale());
    let phi = pasac.critic_offset(obs) as f32;
    let value = pasac.agent_mut().state_value(&x)? + phi;
    let greedy = pasac.agent_mut().act_deterministic(&x)?;
    let (lo, _) = pasac.action_reading().bound(base);
    let mut q = Vec::new();
    let mut q_of = |discrete: usize, u: f32| -> Result<f32> {
        let mut weights = vec![0.0; greedy.weights.len()];
        weights[discrete] = 1.0;
        let action = HybridAction {
            discrete,
            weights,
            continuous: vec![u],
        };
        pasac.agent_mut().q_values_into(&x, &action, &mut q)?;
        Ok(q.iter().copied().fold(f32::INFINITY, f32::min) + phi)
    };
    let u = greedy.continuous[0];
    Ok(CriticsAt {
        value,
        q_keep: q_of(0, u)?,
        q_keep_brake: q_of(0, lo as f32)?,
        q_change: q_of(1, u)?,
    })
}

/// How a closed loop settled on the empty road.
#[derive(Debug, Clone, PartialEq)]
pub struct Settling {
    /// Initial speed, m/s.
    pub from: f64,
    /// Speed at every step, m/s (after the step).
    pub speeds: Vec<f64>,
    /// Mean speed over the last 10 s, m/s.
    pub settled_speed: f64,
    /// The first time after which the speed stays within `tolerance` of `target` to the end,
    /// s (`None`: it never does).
    pub settle_time: Option<f64>,
}

impl Settling {
    /// The largest deviation from `target` from `after` seconds on, m/s.
    pub fn max_deviation_after(&self, target: f64, after: f64, dt: f64) -> f64 {
        let skip = (after / dt).round() as usize;
        self.speeds
            .iter()
            .skip(skip)
            .map(|v| (v - target).abs())
            .fold(0.0, f64::max)
    }
}

/// Drives `ctrl` on the empty road from `from` m/s to the road end (or the time limit) and
/// reports where it settles relative to `target` within `tolerance`.
pub fn settle(
    ctrl: &mut dyn Controller,
    base: &EnvConfig,
    from: f64,
    target: f64,
    tolerance: f64,
) -> Result<Settling> {
    let cfg = empty_road(base, from);
    let mut env = LaneChangeEnv::new(cfg, 1)?;
    ctrl.reset();
    let mut obs = env.observation();
    let mut speeds = Vec::new();
    loop {
        let s = env.step(ctrl.act(&obs)?)?;
        obs = s.obs;
        speeds.push(obs.v_ego);
        if s.terminated || s.truncated {
            break;
        }
    }
    let dt = cfg.sim.dt;
    let last = ((10.0 / dt).round() as usize).min(speeds.len()).max(1);
    let settled_speed = speeds[speeds.len() - last..].iter().sum::<f64>() / last as f64;
    let outside = speeds.iter().rposition(|v| (v - target).abs() > tolerance);
    let settle_time = match outside {
        None => Some(0.0),
        Some(i) if i + 1 < speeds.len() => Some((i + 1) as f64 * dt),
        Some(_) => None,
    };
    Ok(Settling {
        from,
        speeds,
        settled_speed,
        settle_time,
    })
}
