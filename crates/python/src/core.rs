//! The Python-independent core shared by the single and the vector environment: the episode
//! seeding rule, the action modes, the observation layouts and their bounds.

use lanechange_eval::Result;
use lanechange_eval::env::{Action, EnvConfig, LaneChangeEnv, OBS_DIM, Observation, Step};
use lanechange_eval::train::training_episode_seed;

/// Width of the float64 state vector in `info["state"]`: eq. (11) raw, then jerk, the target
/// lane (-1 without one) and the safe-speed cap (+inf without one).
pub const STATE_DIM: usize = OBS_DIM + 3;

/// How the agent's action is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActionMode {
    /// The paper's `(keep/change, acceleration in m/s²)`.
    Hybrid,
    /// Two components in `[-1, 1]`: change when the first is > 0, the second scaled to
    /// `[a_min, a_max]`.
    Box,
    /// `change * bins + bin`, with `bins` accelerations evenly spaced over `[a_min, a_max]`.
    Discrete {
        /// Number of acceleration bins (>= 2).
        bins: usize,
    },
}

impl ActionMode {
    /// Parses the `action_mode=` string.
    pub fn parse(name: &str, bins: usize) -> std::result::Result<Self, String> {
        match name {
            "hybrid" => Ok(Self::Hybrid),
            "box" => Ok(Self::Box),
            "discrete" if bins >= 2 => Ok(Self::Discrete { bins }),
            "discrete" => Err(format!("accel_bins must be >= 2, got {bins}")),
            other => Err(format!(
                "unknown action_mode {other:?} (known: \"hybrid\", \"box\", \"discrete\")"
            )),
        }
    }

    /// The acceleration of discrete index `index`'s bin and whether it changes lanes.
    pub fn decode_discrete(bins: usize, index: i64, a_min: f64, a_max: f64) -> Option<Action> {
        let n = i64::try_from(bins).ok()?;
        if !(0..2 * n).contains(&index) {
            return None;
        }
        let bin = (index % n) as f64;
        Some(Action {
            accel: a_min + bin * (a_max - a_min) / (bins - 1) as f64,
            change_lane: index >= n,
        })
    }

    /// Decodes a box action; `None` if a component is not finite.
    pub fn decode_box(x: [f64; 2], a_min: f64, a_max: f64) -> Option<Action> {
        if !(x[0].is_finite() && x[1].is_finite()) {
            return None;
        }
        let u = x[1].clamp(-1.0, 1.0);
        Some(Action {
            accel: a_min + (u + 1.0) * 0.5 * (a_max - a_min),
            change_lane: x[0] > 0.0,
        })
    }
}

/// Whether observations are normalised (what the Rust networks see) or raw SI units.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObsMode {
    /// Eq. (11) divided by [`EnvConfig::obs`], float32.
    Normalized,
    /// Eq. (11) in m, m/s, m/s², float64.
    Raw,
}

impl ObsMode {
    /// Parses the `observation=` string.
    pub fn parse(name: &str) -> std::result::Result<Self, String> {
        match name {
            "normalized" => Ok(Self::Normalized),
            "raw" => Ok(Self::Raw),
            other => Err(format!(
                "unknown observation {other:?} (known: \"normalized\", \"raw\")"
            )),
        }
    }
}

/// Eq. (11) raw, in the paper's order.
pub fn raw_obs(o: &Observation) -> [f64; OBS_DIM] {
    [
        o.d_p, o.d_f, o.d_tp, o.d_tf, o.v_tp, o.v_tf, o.v_ego, o.a_ego, o.v_p, o.v_f,
    ]
}

/// The float64 state vector of `info["state"]` (what the MPC needs).
pub fn state_vector(o: &Observation) -> [f64; STATE_DIM] {
    let mut s = [0.0; STATE_DIM];
    s[..OBS_DIM].copy_from_slice(&raw_obs(o));
    s[OBS_DIM] = o.jerk;
    s[OBS_DIM + 1] = o.target_lane.map_or(-1.0, |l| l as f64);
    s[OBS_DIM + 2] = o.speed_cap.unwrap_or(f64::INFINITY);
    s
}

/// The observation a state vector describes; `Err` names the first bad component.
pub fn observation_from_state(s: &[f64]) -> std::result::Result<Observation, String> {
    if s.len() != STATE_DIM {
        return Err(format!(
            "a state has {STATE_DIM} components, got {}",
            s.len()
        ));
    }
    if let Some(i) = s[..=OBS_DIM].iter().position(|x| !x.is_finite()) {
        return Err(format!("state component {i} is not finite ({})", s[i]));
    }
    let lane = s[OBS_DIM + 1];
    let target_lane = if lane == -1.0 {
        None
    } else if lane >= 0.0 && lane.fract() == 0.0 && lane < 64.0 {
        Some(lane as usize)
    } else {
        return Err(format!(
            "state component {} (target lane) must be -1 or a lane index, got {lane}",
            OBS_DIM + 1
        ));
    };
    let cap = s[OBS_DIM + 2];
    let speed_cap = if cap == f64::INFINITY {
        None
    } else if cap.is_finite() {
        Some(cap)
    } else {
        return Err(format!(
            "state component {} (speed cap) must be finite or +inf, got {cap}",
            OBS_DIM + 2
        ));
    };
    Ok(Observation {
        d_p: s[0],
        d_f: s[1],
        d_tp: s[2],
        d_tf: s[3],
        v_tp: s[4],
        v_tf: s[5],
        v_ego: s[6],
        a_ego: s[7],
        v_p: s[8],
        v_f: s[9],
        jerk: s[OBS_DIM],
        target_lane,
        speed_cap,
    })
}

/// Finite bounds `(low, high)` of the raw observation under `cfg`. Gaps lie within the sensing
/// range (negative only in an overlap, at a collision); no speed exceeds the fastest vehicle the
/// traffic can hold, or what the ego reaches accelerating at `a_max` for the whole time limit;
/// the ego's acceleration is at most `a_max` and at least what stopping within one step from that
/// speed takes (the safety cap may brake harder than `a_min`).
pub fn raw_bounds(cfg: &EnvConfig) -> ([f64; OBS_DIM], [f64; OBS_DIM]) {
    let sim = &cfg.sim;
    let g = sim.sensing_range;
    let traffic = (sim.road.speed_limit * sim.traffic.speed_factor_max).max(sim.traffic.max_speed);
    let v = traffic
        .max(cfg.scenario.ego_speed)
        .max(cfg.scenario.leader.speed)
        + sim.ego.a_max * cfg.scenario.time_limit;
    let a_lo = (-v / sim.dt).min(sim.ego.a_min);
    let low = [-g, -g, -g, -g, 0.0, 0.0, 0.0, a_lo, 0.0, 0.0];
    let high = [g, g, g, g, v, v, v, sim.ego.a_max, v, v];
    (low, high)
}

/// [`raw_bounds`] read as the observation is ([`lanechange_eval::env::ObsReading`]): divided by
/// the scales, or centred.
pub fn normalized_bounds(cfg: &EnvConfig) -> ([f64; OBS_DIM], [f64; OBS_DIM]) {
    let (low, high) = raw_bounds(cfg);
    let s = &cfg.obs;
    if s.reading == lanechange_eval::env::ObsReading::Centred {
        // Every input is monotone in its raw value; a relative speed spans the speed range
        // either way.
        let c = &s.centred;
        let gap = |d: f64| (d.min(c.gap_clip) - c.gap_ref) / c.gap_unit;
        let v = high[6];
        let rel = v / c.rel_speed_unit;
        let l = [
            gap(low[0]).min(gap(0.0)),
            gap(low[1]).min(gap(0.0)),
            gap(low[2]).min(gap(0.0)),
            gap(low[3]).min(gap(0.0)),
            -rel,
            -rel,
            (low[6] - c.speed_ref) / c.speed_unit,
            low[7] / c.accel_unit,
            -rel,
            -rel,
        ];
        let h = [
            gap(high[0]),
            gap(high[1]),
            gap(high[2]),
            gap(high[3]),
            rel,
            rel,
            (high[6] - c.speed_ref) / c.speed_unit,
            high[7] / c.accel_unit,
            rel,
            rel,
        ];
        return (l, h);
    }
    let div = [
        s.gap, s.gap, s.gap, s.gap, s.speed, s.speed, s.speed, s.accel, s.speed, s.speed,
    ];
    let mut l = [0.0; OBS_DIM];
    let mut h = [0.0; OBS_DIM];
    for i in 0..OBS_DIM {
        l[i] = low[i] / div[i];
        h[i] = high[i] / div[i];
    }
    (l, h)
}

/// A value only ever used through `&mut` (pyo3 hands methods `&mut self` after checking the
/// borrow), made `Sync` for pyo3's class requirement by a mutex that is never contended:
/// [`Exclusive::get`] goes through `Mutex::get_mut`, which takes no lock.
pub struct Exclusive<T>(std::sync::Mutex<T>);

impl<T> Exclusive<T> {
    /// Wraps `value`.
    pub fn new(value: T) -> Self {
        Self(std::sync::Mutex::new(value))
    }

    /// The value.
    pub fn get(&mut self) -> &mut T {
        self.0
            .get_mut()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Reads the value through a shared reference (locks).
    pub fn peek<R>(&self, f: impl FnOnce(&T) -> R) -> R {
        f(&self
            .0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner))
    }
}

/// Where an environment stands between episodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Never reset.
    Fresh,
    /// An episode is running.
    Running,
    /// The last step ended the episode; the next call must reset.
    Done,
}

/// One environment with the package's seeding rule: `reset(seed=s)` runs traffic seed `s`
/// (the same episode as the Rust `LaneChangeEnv::reset(s)` and as `compare` with that seed),
/// and the `k`-th reset after it without a seed runs `training_episode_seed(s, k)`.
pub struct SeededEnv {
    /// The Rust environment.
    pub env: LaneChangeEnv,
    /// The seed of the last seeded reset.
    pub base_seed: u64,
    /// Unseeded resets since then.
    pub k: u64,
    /// The traffic seed of the running episode.
    pub episode_seed: u64,
    /// Where the episode stands.
    pub phase: Phase,
}

impl SeededEnv {
    /// Builds the environment (traffic of `seed` until the first reset).
    pub fn new(cfg: EnvConfig, seed: u64) -> Result<Self> {
        Ok(Self {
            env: LaneChangeEnv::new(cfg, seed)?,
            base_seed: seed,
            k: 0,
            episode_seed: seed,
            phase: Phase::Fresh,
        })
    }

    /// Starts an episode: seed `s` if given, else the next of the sequence.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<Observation> {
        let episode_seed = match seed {
            Some(s) => {
                self.base_seed = s;
                self.k = 0;
                s
            }
            None => {
                self.k += 1;
                training_episode_seed(self.base_seed, self.k)
            }
        };
        let obs = self.env.reset(episode_seed)?;
        self.episode_seed = episode_seed;
        self.phase = Phase::Running;
        Ok(obs)
    }

    /// One step; the caller has checked that an episode is running.
    pub fn step(&mut self, action: Action) -> Result<Step> {
        let step = self.env.step(action)?;
        if step.terminated || step.truncated {
            self.phase = Phase::Done;
        }
        Ok(step)
    }

    /// The error for a step outside a running episode.
    pub fn not_running(&self) -> Option<&'static str> {
        match self.phase {
            Phase::Running => None,
            Phase::Fresh => Some("the environment must be reset before the first step"),
            Phase::Done => Some(
                "the episode is over (terminated or truncated): call reset() before stepping again",
            ),
        }
    }
}

/// The reward terms and flags `info` carries for one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct InfoRow {
    /// `-scale * w0 |dy|` (0 when skipped).
    pub r_lane_change: f64,
    /// The gap and speed tracking terms.
    pub r_tracking: f64,
    /// `-scale * w4 |jerk|`.
    pub r_jerk: f64,
    /// The collision reward or 0.
    pub r_collision: f64,
    /// The ego changed lanes in the step.
    pub lane_changed: bool,
    /// The ego collided.
    pub collision: bool,
    /// The safe-speed cap changed the command.
    pub cap_intervened: bool,
    /// Seconds since the episode started.
    pub time: f64,
    /// The traffic seed of the episode.
    pub episode_seed: u64,
}

impl InfoRow {
    /// The row of a step.
    pub fn of_step(step: &Step, episode_seed: u64) -> Self {
        let t = &step.info.terms;
        Self {
            r_lane_change: t.lane_change,
            r_tracking: t.tracking,
            r_jerk: t.jerk,
            r_collision: t.collision,
            lane_changed: step.info.lane_changed,
            collision: matches!(step.info.status, traffic_sim::EpisodeStatus::Collision(_)),
            cap_intervened: step.info.cap_intervened,
            time: step.info.time,
            episode_seed,
        }
    }

    /// The row after a reset.
    pub fn of_reset(episode_seed: u64) -> Self {
        Self {
            episode_seed,
            ..Self::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discrete_bins_span_the_acceleration_range() {
        let a = |i| ActionMode::decode_discrete(5, i, -4.5, 2.5).unwrap();
        assert_eq!(a(0).accel, -4.5);
        assert!(!a(0).change_lane);
        assert_eq!(a(4).accel, 2.5);
        assert_eq!(a(2).accel, -1.0);
        assert!(a(5).change_lane);
        assert_eq!(a(5).accel, -4.5);
        assert!(ActionMode::decode_discrete(5, 10, -4.5, 2.5).is_none());
        assert!(ActionMode::decode_discrete(5, -1, -4.5, 2.5).is_none());
    }

    #[test]
    fn box_maps_minus_one_and_one_onto_the_bounds() {
        let a = ActionMode::decode_box([0.5, -1.0], -4.5, 2.5).unwrap();
        assert!(a.change_lane);
        assert_eq!(a.accel, -4.5);
        let a = ActionMode::decode_box([0.0, 1.0], -4.5, 2.5).unwrap();
        assert!(!a.change_lane);
        assert_eq!(a.accel, 2.5);
        assert!(ActionMode::decode_box([f64::NAN, 0.0], -4.5, 2.5).is_none());
    }

    #[test]
    fn state_vector_round_trips() {
        let o = Observation {
            d_p: 30.0,
            d_f: 200.0,
            d_tp: 12.0,
            d_tf: 7.0,
            v_tp: 13.0,
            v_tf: 12.5,
            v_ego: 12.9,
            a_ego: -0.4,
            v_p: 12.89,
            v_f: 12.9,
            jerk: 0.3,
            target_lane: Some(1),
            speed_cap: None,
        };
        assert_eq!(observation_from_state(&state_vector(&o)).unwrap(), o);
        let o = Observation {
            target_lane: None,
            speed_cap: Some(13.2),
            ..o
        };
        assert_eq!(observation_from_state(&state_vector(&o)).unwrap(), o);
        let mut s = state_vector(&o);
        s[3] = f64::NAN;
        assert!(
            observation_from_state(&s)
                .unwrap_err()
                .contains("component 3")
        );
        assert!(observation_from_state(&s[..5]).is_err());
    }
}
