//! The lane-change environment of the paper (section 3): Gymnasium-style `reset` / `step` over
//! a traffic backend ([`BackendKind`]: the embedded simulator by default, real SUMO with the cargo
//! feature `sumo`), the state of eq. (11), the hybrid action of eq. (12) and the
//! reward of eqs. (13)-(16).

use serde::{Deserialize, Serialize};
use tlacc_mpc::{State, TlaccConfig};
use traffic_sim::{
    Backend, EgoEpisode, EpisodeStatus, LaneNeighbours, SafetyChecks, ScenarioConfig, SimConfig,
    SimError, Simulation, StartProtocol, VehicleId,
};

use crate::error::{Result, invalid};
use crate::reward::{RewardConfig, RewardTerms, StepQuantities};

/// Width of the observation, eq. (11).
pub const OBS_DIM: usize = 10;

/// Everything that defines the environment.
///
/// The default is the paper's set-up as SUMO runs it: besides the paper's road, traffic and
/// reward, the ego gets the safety checks of SUMO's default modes for a vehicle driven over TraCI
/// ([`EnvConfig::safety`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    /// Road, traffic and ego (flow 0.11 veh/s by default: the paper's training density). Its
    /// `ego.safety` must stay off: the environment sets it from [`EnvConfig::safety`].
    pub sim: SimConfig,
    /// Warm-up, how the ego is placed, time limit. Default: the ego starts in traffic as the
    /// warm-up left it ([`StartProtocol::Traffic`]); the paper names its typical start (a leader
    /// at 12.89 m/s) for the illustrated episode, which `configs/eval/typical-start.toml`
    /// selects. results/README.md, "Calibration on the MPC", has the evidence. A `[scenario]`
    /// table fills what it leaves out from this default, not from `ScenarioConfig::default()` (the
    /// simulator crate's typical start).
    #[serde(deserialize_with = "scenario_over_env_default")]
    pub scenario: ScenarioConfig,
    /// Reward weights and scale.
    pub reward: RewardConfig,
    /// Observation normalisation for the networks.
    pub obs: ObsScale,
    /// Which traffic simulator runs the episodes.
    pub backend: BackendKind,
    /// The simulator's checks on the ego's commands. Default [`SafetyChecks::on`]: the safety
    /// part of what SUMO applies to a vehicle driven over TraCI unless its speed and lane-change
    /// modes are changed (the speed capped at the Krauss safe speed behind the leader, lane
    /// changes into unsafe gaps dropped). The paper ran SUMO and does not say it changed those
    /// modes. `SafetyChecks::default()` carries out every command as given.
    pub safety: SafetyChecks,
    /// The MPC controllers (TLACC, ACC, rule-based) run on this environment: their cost is the
    /// reward's ([`RewardConfig::tlacc_config`]), so they are configured beside it.
    pub mpc: MpcSettings,
    /// How long a SUMO backend may take to connect and to answer (the embedded simulator
    /// ignores it). Written to results files only when changed from the default.
    #[serde(skip_serializing_if = "SumoTimeouts::is_default")]
    pub sumo: SumoTimeouts,
}

/// The SUMO backend's timeouts, in seconds: past them a launch or a TraCI request fails with
/// [`traffic_sim::SimError::Timeout`] (a backend failure: the runner replays the episode once on
/// a new SUMO).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SumoTimeouts {
    /// How long SUMO may take to accept the TraCI connection after it starts (default 30 s).
    pub connect_s: f64,
    /// How long any TraCI reply may take (default 60 s).
    pub read_s: f64,
}

impl Default for SumoTimeouts {
    fn default() -> Self {
        Self {
            connect_s: 30.0,
            read_s: 60.0,
        }
    }
}

impl SumoTimeouts {
    /// Whether these are the defaults.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    fn validate(&self) -> Result<()> {
        for (f, v) in [
            ("sumo.connect_s", self.connect_s),
            ("sumo.read_s", self.read_s),
        ] {
            // Duration::from_secs_f64 panics outside (0, u64::MAX]; a day is plenty.
            if !(v.is_finite() && v > 0.0 && v <= 86_400.0) {
                return Err(invalid(
                    f,
                    format!("must be in (0, 86400] seconds, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// Deserialises a scenario table over [`EnvConfig::default`]'s scenario, field by field (nested
/// tables too), so that leaving `start` out keeps the environment's default protocol.
fn scenario_over_env_default<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<ScenarioConfig, D::Error> {
    use serde::de::Error;
    fn overlay(base: &mut serde_json::Value, patch: serde_json::Value) {
        match (base, patch) {
            (serde_json::Value::Object(b), serde_json::Value::Object(p)) => {
                for (k, v) in p {
                    match b.get_mut(&k) {
                        Some(slot) => overlay(slot, v),
                        None => {
                            b.insert(k, v);
                        }
                    }
                }
            }
            (slot, v) => *slot = v,
        }
    }
    let patch = serde_json::Value::deserialize(d)?;
    let mut base = serde_json::to_value(EnvConfig::default().scenario).map_err(D::Error::custom)?;
    overlay(&mut base, patch);
    serde_json::from_value(base).map_err(D::Error::custom)
}

/// How the MPC controllers are set up, beyond what the reward fixes (weights, scale, gap reading).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MpcSettings {
    /// TLACC's horizon (paper: N = 5), thresholds (`j_th` in the paper's raw cost units, `k_p`),
    /// soft minimum gap and solver options. Its weights, set points, step, acceleration bounds
    /// and gap reading are replaced by the reward's and the ego's.
    pub tlacc: TlaccConfig,
    /// Whether the MPC's first input respects the safe-speed cap the simulator will apply.
    pub first_input: FirstInputBound,
    /// TLACC does not evaluate a change within this many seconds of its last one, s. Algorithm 2
    /// has no such rule (0 is the paper's literal algorithm); it relies on `k_p` to prevent
    /// frequent changes, which cannot stop an immediate change back when the vehicle it just
    /// left behind changes lanes in front of it in the same step. Default 3 s, as the
    /// rule-based baseline's cooldown.
    pub min_change_interval_s: f64,
    /// Time constant of the estimate of the current leader's speed that the MPC holds over its
    /// horizon, s. 0 (the paper, section 4.3) uses the speed measured at the current step.
    /// SUMO's Krauss driver dawdles afresh every step (a leader at its desired speed drives
    /// `v_max - U(0, sigma a dt)`), so the measured speed is mostly per-step noise that an MPC
    /// holding it for the whole horizon passes on to its own acceleration; a first-order filter
    /// with this time constant estimates the mean instead. The estimate restarts on a new
    /// leader (lane change, cut-in, a gap that jumps by more than 1 m) and never exceeds the
    /// measured speed by more than the filter's lag allows a braking leader to hide: it is
    /// clamped to at most `measured + 0.5 m/s`.
    pub leader_speed_filter_s: f64,
}

impl Default for MpcSettings {
    fn default() -> Self {
        // The paper's TLACC with the calibrated readings (results/README.md, "Calibration on the
        // MPC"): a terminal gap cost over 2 s, a jerk bound of 2.5 m/s³ and a 1 s leader-speed
        // filter.
        let mut tlacc = TlaccConfig::default();
        tlacc.mpc.terminal_lookahead_s = 2.0;
        tlacc.mpc.max_jerk = 2.5;
        Self {
            tlacc,
            first_input: FirstInputBound::default(),
            min_change_interval_s: 3.0,
            leader_speed_filter_s: 1.0,
        }
    }
}

/// The MPC's bound on the input it is about to send.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FirstInputBound {
    /// `u(0) <= (v_cap - v) / dt` with `v_cap` the safe-speed cap of [`EnvConfig::safety`]
    /// ([`Observation::speed_cap`]), raised to `a_min` where the cap brakes harder than that: the
    /// plan starts with what the simulator will carry out (the default). Without the checks
    /// there is no cap and this is [`FirstInputBound::Free`].
    #[default]
    SpeedCap,
    /// `u(0)` in `[a_min, a_max]` only: the MPC does not know the cap, plans to close in, has
    /// its command clipped, and plans again (the first sessions' reading).
    Free,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            sim: SimConfig::default(),
            scenario: ScenarioConfig {
                start: StartProtocol::Traffic,
                ..ScenarioConfig::default()
            },
            reward: RewardConfig::default(),
            obs: ObsScale::default(),
            backend: BackendKind::default(),
            safety: SafetyChecks::on(),
            mpc: MpcSettings::default(),
            sumo: SumoTimeouts::default(),
        }
    }
}

/// Which traffic simulator runs the environment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BackendKind {
    /// The embedded simulator of `traffic-sim` (the default).
    #[default]
    Embedded,
    /// Real SUMO over TraCI (cargo feature `sumo`; SUMO installed by `scripts/install-sumo.sh`).
    Sumo,
}

impl BackendKind {
    /// The name used on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::Embedded => "embedded",
            Self::Sumo => "sumo",
        }
    }

    /// Starts a backend of this kind for `sim`, seeded with `seed` (a SUMO backend with the
    /// given timeouts).
    #[cfg_attr(not(feature = "sumo"), allow(unused_variables))]
    pub fn launch(
        self,
        sim: SimConfig,
        timeouts: &SumoTimeouts,
        seed: u64,
    ) -> Result<Box<dyn Backend + Send>> {
        match self {
            Self::Embedded => Ok(Box::new(Simulation::new(sim, seed)?)),
            #[cfg(feature = "sumo")]
            Self::Sumo => Ok(Box::new(traffic_sim::sumo::SumoBackend::launch(
                sim,
                &traffic_sim::sumo::SumoOptions {
                    connect_timeout: std::time::Duration::from_secs_f64(timeouts.connect_s),
                    read_timeout: std::time::Duration::from_secs_f64(timeouts.read_s),
                    ..traffic_sim::sumo::SumoOptions::default()
                },
                seed,
            )?)),
            #[cfg(not(feature = "sumo"))]
            Self::Sumo => Err(invalid(
                "backend",
                "`sumo` needs the cargo feature `sumo`: \
                 cargo run --release --features sumo --example compare -- --backend sumo",
            )),
        }
    }
}

impl std::str::FromStr for BackendKind {
    type Err = crate::EvalError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "embedded" => Ok(Self::Embedded),
            "sumo" => Ok(Self::Sumo),
            other => Err(invalid(
                "backend",
                format!("unknown backend `{other}` (known: embedded, sumo)"),
            )),
        }
    }
}

impl EnvConfig {
    /// The default environment at flow `density` (veh/s).
    pub fn with_density(density: f64) -> Self {
        let mut cfg = Self::default();
        cfg.sim.flow.rate = density;
        cfg
    }

    /// The simulator configuration the backend runs: [`EnvConfig::sim`] with the ego's checks
    /// from [`EnvConfig::safety`].
    pub fn sim_config(&self) -> SimConfig {
        let mut sim = self.sim;
        sim.ego.safety = self.safety;
        sim
    }

    /// Checks every part.
    pub fn validate(&self) -> Result<()> {
        if self.sim.ego.safety != SafetyChecks::default() {
            // One place decides; a second that could disagree would be silently overridden.
            return Err(invalid(
                "sim.ego.safety",
                "set the ego's safety checks with `safety`, not `sim.ego.safety`",
            ));
        }
        self.sim.validate()?;
        self.scenario.validate(&self.sim)?;
        self.reward.validate()?;
        let hold = self.mpc.min_change_interval_s;
        if !(hold.is_finite() && hold >= 0.0) {
            return Err(invalid(
                "mpc.min_change_interval_s",
                format!("must be finite and >= 0, got {hold}"),
            ));
        }
        let tau = self.mpc.leader_speed_filter_s;
        if !(tau.is_finite() && (0.0..=60.0).contains(&tau)) {
            return Err(invalid(
                "mpc.leader_speed_filter_s",
                format!("must be finite and in [0, 60] s, got {tau}"),
            ));
        }
        self.mpc
            .tlacc
            .validate()
            .map_err(|e| invalid("mpc.tlacc", e.to_string()))?;
        self.reward
            .tlacc_config(
                &self.mpc.tlacc,
                self.sim.dt,
                self.sim.ego.a_min,
                self.sim.ego.a_max,
            )
            .validate()
            .map_err(|e| invalid("mpc.tlacc", e.to_string()))?;
        self.sumo.validate()?;
        self.obs.validate()
    }
}

/// How the observation of eq. (11) is turned into the networks' input. Only the learner sees
/// it; it travels with a checkpoint in its `train_config.json` (`env.obs`), which
/// [`crate::controllers::PasacController::load`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObsReading {
    /// Every gap divided by [`ObsScale::gap`], every speed by [`ObsScale::speed`], the
    /// acceleration by [`ObsScale::accel`] (the default; every committed checkpoint before the
    /// tuning). 1 m/s of speed error is 0.067 input units around 0.93.
    #[default]
    Scaled,
    /// Centred on the set point, so that the quantities the reward charges are the inputs'
    /// deviations from 0: each gap `(min(d, centred.gap_clip) - centred.gap_ref) /
    /// centred.gap_unit`, each neighbour's speed relative to the ego's, `(v - v_ego) /
    /// centred.rel_speed_unit`, the ego's speed error `(v_ego - centred.speed_ref) /
    /// centred.speed_unit`, and `a_ego / centred.accel_unit`.
    Centred,
}

impl ObsReading {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// The constants of [`ObsReading::Centred`]. The defaults put `d_safe` (25 m) and the set speed
/// (13.89 m/s) at 0 and 1 m/s of speed error at 1 input unit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CentredObs {
    /// Gaps beyond this are read as this, m (a gap that far cannot matter within seconds).
    pub gap_clip: f64,
    /// The gap read as 0, m.
    pub gap_ref: f64,
    /// Metres per input unit of a gap.
    pub gap_unit: f64,
    /// The ego speed read as 0, m/s.
    pub speed_ref: f64,
    /// m/s per input unit of the ego's speed error.
    pub speed_unit: f64,
    /// m/s per input unit of a neighbour's speed relative to the ego's.
    pub rel_speed_unit: f64,
    /// m/s² per input unit of the ego's acceleration.
    pub accel_unit: f64,
}

impl Default for CentredObs {
    fn default() -> Self {
        Self {
            gap_clip: 100.0,
            gap_ref: 25.0,
            gap_unit: 25.0,
            speed_ref: 13.89,
            speed_unit: 1.0,
            rel_speed_unit: 2.0,
            accel_unit: 1.5,
        }
    }
}

impl CentredObs {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// Normalisation of the observation for the networks ([`ObsReading`]): by default every gap is
/// divided by `gap`, every speed by `speed`, the acceleration by `accel`. Raw values stay
/// available in [`Observation`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObsScale {
    /// Gap scale, m (the default 100 m maps the 200 m sensing range to 2).
    pub gap: f64,
    /// Speed scale, m/s.
    pub speed: f64,
    /// Acceleration scale, m/s².
    pub accel: f64,
    /// Which reading: [`ObsReading::Scaled`] (the default, by `gap`, `speed` and `accel`) or
    /// [`ObsReading::Centred`] (by `centred`). Omitted from serialised configs while the
    /// default, so files written before the field existed read and write back unchanged.
    #[serde(skip_serializing_if = "ObsReading::is_default")]
    pub reading: ObsReading,
    /// The constants of the centred reading. Omitted while the default.
    #[serde(skip_serializing_if = "CentredObs::is_default")]
    pub centred: CentredObs,
}

impl Default for ObsScale {
    fn default() -> Self {
        Self {
            gap: 100.0,
            speed: 15.0,
            accel: 4.5,
            reading: ObsReading::Scaled,
            centred: CentredObs::default(),
        }
    }
}

impl ObsScale {
    /// The centred reading with its default constants.
    pub fn centred() -> Self {
        Self {
            reading: ObsReading::Centred,
            ..Self::default()
        }
    }

    fn validate(&self) -> Result<()> {
        let c = &self.centred;
        for (f, v) in [
            ("obs.gap", self.gap),
            ("obs.speed", self.speed),
            ("obs.accel", self.accel),
            ("obs.centred.gap_clip", c.gap_clip),
            ("obs.centred.gap_unit", c.gap_unit),
            ("obs.centred.speed_unit", c.speed_unit),
            ("obs.centred.rel_speed_unit", c.rel_speed_unit),
            ("obs.centred.accel_unit", c.accel_unit),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(f, format!("must be finite and > 0, got {v}")));
            }
        }
        for (f, v) in [
            ("obs.centred.gap_ref", c.gap_ref),
            ("obs.centred.speed_ref", c.speed_ref),
        ] {
            if !v.is_finite() {
                return Err(invalid(f, format!("must be finite, got {v}")));
            }
        }
        Ok(())
    }
}

/// The state of eq. (11) plus what the MPC needs (jerk, presence flags), raw units.
///
/// An absent neighbour (none within the 200 m sensing range) has gap = the sensing range and the
/// ego's own speed (traffic-sim's convention); a target lane that does not exist (one-lane road)
/// reads gap 0 and the ego's speed, i.e. "blocked".
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Observation {
    /// Gap to the preceding vehicle, m.
    pub d_p: f64,
    /// Gap to the following vehicle, m.
    pub d_f: f64,
    /// Gap to the preceding vehicle in the target lane, m.
    pub d_tp: f64,
    /// Gap to the following vehicle in the target lane, m.
    pub d_tf: f64,
    /// Speed of the target lane's preceding vehicle, m/s.
    pub v_tp: f64,
    /// Speed of the target lane's following vehicle, m/s.
    pub v_tf: f64,
    /// Ego speed, m/s.
    pub v_ego: f64,
    /// Ego acceleration, m/s².
    pub a_ego: f64,
    /// Speed of the preceding vehicle, m/s.
    pub v_p: f64,
    /// Speed of the following vehicle, m/s.
    pub v_f: f64,
    /// Ego jerk, m/s³ (not in eq. 11; the MPC's state has it).
    pub jerk: f64,
    /// The target lane (the other lane), if the road has one.
    pub target_lane: Option<usize>,
    /// The safe-speed cap the simulator will apply to the ego's next speed, m/s (`None` without
    /// the check or without a leader): see [`traffic_sim::EgoEpisode::speed_cap`].
    pub speed_cap: Option<f64>,
}

impl Observation {
    /// Eq. (11) in the paper's order, read as `scale` says ([`ObsReading`]).
    pub fn normalized(&self, scale: &ObsScale) -> [f32; OBS_DIM] {
        if scale.reading == ObsReading::Centred {
            let c = &scale.centred;
            let gap = |d: f64| (d.min(c.gap_clip) - c.gap_ref) / c.gap_unit;
            let rel = |v: f64| (v - self.v_ego) / c.rel_speed_unit;
            return [
                gap(self.d_p),
                gap(self.d_f),
                gap(self.d_tp),
                gap(self.d_tf),
                rel(self.v_tp),
                rel(self.v_tf),
                (self.v_ego - c.speed_ref) / c.speed_unit,
                self.a_ego / c.accel_unit,
                rel(self.v_p),
                rel(self.v_f),
            ]
            .map(|x| x as f32);
        }
        let (g, v) = (scale.gap, scale.speed);
        [
            self.d_p / g,
            self.d_f / g,
            self.d_tp / g,
            self.d_tf / g,
            self.v_tp / v,
            self.v_tf / v,
            self.v_ego / v,
            self.a_ego / scale.accel,
            self.v_p / v,
            self.v_f / v,
        ]
        .map(|x| x as f32)
    }

    /// The MPC states `(current lane, target lane)` with gaps capped as in the reward; the target
    /// is `None` without a target lane.
    pub fn mpc_states(&self, reward: &RewardConfig) -> (State, Option<State>) {
        let cap = |g: f64| reward.effective_gap(g);
        let current = State {
            d_p: cap(self.d_p),
            d_f: cap(self.d_f),
            v_ego: self.v_ego,
            v_p: self.v_p,
            v_f: self.v_f,
            a: self.a_ego,
            j: self.jerk,
        };
        let target = self.target_lane.map(|_| State {
            d_p: cap(self.d_tp),
            d_f: cap(self.d_tf),
            v_p: self.v_tp,
            v_f: self.v_tf,
            ..current
        });
        (current, target)
    }
}

/// The hybrid action of eq. (12).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Action {
    /// Commanded acceleration, m/s² (clipped to `[a_min, a_max]` by the simulator).
    pub accel: f64,
    /// `true` = 1, change to the target lane now; `false` = 0, keep the lane.
    pub change_lane: bool,
}

/// What a step reports besides observation and reward.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// The safe-speed cap changed the commanded next speed by more than 1e-9 m/s.
    pub cap_intervened: bool,
    /// The reward's parts.
    pub terms: RewardTerms,
    /// The ego changed lanes in this step.
    pub lane_changed: bool,
    /// The simulator's episode status.
    pub status: EpisodeStatus,
    /// Seconds since the episode started.
    pub time: f64,
}

/// One step's result, as Gymnasium's `step`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The next observation.
    pub obs: Observation,
    /// The reward.
    pub reward: f64,
    /// Collision or road end: no bootstrapping.
    pub terminated: bool,
    /// Time limit: bootstrap through it.
    pub truncated: bool,
    /// Details.
    pub info: StepInfo,
}

/// The environment.
pub struct LaneChangeEnv {
    cfg: EnvConfig,
    episode: EgoEpisode<Box<dyn Backend + Send>>,
    obs: Observation,
    initial_leader: Option<VehicleId>,
}

impl LaneChangeEnv {
    /// Validates `cfg` and starts an episode with `seed`.
    pub fn new(cfg: EnvConfig, seed: u64) -> Result<Self> {
        cfg.validate()?;
        let backend = cfg.backend.launch(cfg.sim_config(), &cfg.sumo, seed)?;
        let episode = EgoEpisode::with_backend(backend, cfg.scenario, seed)?;
        let mut env = Self {
            cfg,
            episode,
            obs: Observation::default(),
            initial_leader: None,
        };
        env.obs = env.observe()?;
        env.initial_leader = env.episode.neighbours()?.own.leader.id;
        Ok(env)
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    /// Starts a new episode; the same seed gives the same traffic whatever the controller.
    pub fn reset(&mut self, seed: u64) -> Result<Observation> {
        self.episode.reset(seed)?;
        self.obs = self.observe()?;
        self.initial_leader = self.episode.neighbours()?.own.leader.id;
        Ok(self.obs)
    }

    /// Adds a vehicle to the running episode (a custom scenario: a blocked adjacent lane, say)
    /// and observes again, so that the next decision sees it.
    pub fn add_vehicle(&mut self, spec: traffic_sim::VehicleSpec) -> Result<VehicleId> {
        let id = self.episode.backend_mut().add_vehicle(spec)?;
        self.episode.backend_mut().flush_insertions()?;
        self.episode.refresh()?;
        self.obs = self.observe()?;
        Ok(id)
    }

    /// The vehicle the ego started behind, if one was sensed at the start.
    pub fn initial_leader(&self) -> Option<VehicleId> {
        self.initial_leader
    }

    /// Whether the ego is now ahead of the vehicle it started behind (`None` without one). A
    /// leader that has left the road is ahead of the ego.
    pub fn passed_initial_leader(&mut self) -> Result<Option<bool>> {
        let Some(id) = self.initial_leader else {
            return Ok(None);
        };
        let ego = self.episode.ego()?;
        match self.episode.backend_mut().vehicle(id) {
            Ok(v) => Ok(Some(v.pos < ego.pos)),
            Err(SimError::UnknownVehicle(_)) => Ok(Some(false)),
            Err(e) => Err(e.into()),
        }
    }

    /// The current observation.
    pub fn observation(&self) -> Observation {
        self.obs
    }

    /// The underlying episode (simulator access for figures and tests).
    pub fn episode(&self) -> &EgoEpisode<Box<dyn Backend + Send>> {
        &self.episode
    }

    /// The underlying episode, mutably: queries of a remote backend need it (the renderer's
    /// list of every vehicle, [`crate::render::Scene::capture`]).
    pub fn episode_mut(&mut self) -> &mut EgoEpisode<Box<dyn Backend + Send>> {
        &mut self.episode
    }

    fn observe(&self) -> Result<Observation> {
        let ego = self.episode.ego()?;
        let n = self.episode.neighbours()?;
        // Target lane = the other lane: left if there is one, else right.
        let target: Option<&LaneNeighbours> = n.left.as_ref().or(n.right.as_ref());
        let (d_tp, d_tf, v_tp, v_tf) = match target {
            Some(t) => (
                t.leader.gap,
                t.follower.gap,
                t.leader.speed,
                t.follower.speed,
            ),
            None => (0.0, 0.0, ego.speed, ego.speed),
        };
        Ok(Observation {
            d_p: n.own.leader.gap,
            d_f: n.own.follower.gap,
            d_tp,
            d_tf,
            v_tp,
            v_tf,
            v_ego: ego.speed,
            a_ego: ego.accel,
            v_p: n.own.leader.speed,
            v_f: n.own.follower.speed,
            jerk: ego.jerk,
            target_lane: target.map(|t| t.lane),
            speed_cap: self.episode.speed_cap(),
        })
    }

    /// Applies `action` for one step of `dt`. A change request without a target lane is a no-op.
    pub fn step(&mut self, action: Action) -> Result<Step> {
        if !action.accel.is_finite() {
            return Err(invalid(
                "action.accel",
                format!("must be finite, got {}", action.accel),
            ));
        }
        let before = self.episode.ego()?;
        let target = if action.change_lane {
            self.obs.target_lane
        } else {
            None
        };
        let commanded = before.speed
            + action
                .accel
                .clamp(self.cfg.sim.ego.a_min, self.cfg.sim.ego.a_max)
                * self.cfg.sim.dt;
        let cap_intervened = self
            .obs
            .speed_cap
            .is_some_and(|cap| commanded.max(0.0) - cap.max(0.0) > 1e-9);
        let status = self.episode.step(action.accel, target)?;
        let after = self.episode.ego()?;
        let obs = self.observe()?;
        let collided = matches!(status, EpisodeStatus::Collision(_));
        let dy = after.lateral - before.lateral;
        let terms = self.cfg.reward.terms(&StepQuantities {
            d_p: obs.d_p,
            d_f: obs.d_f,
            v: obs.v_ego,
            jerk: obs.jerk,
            dy,
            d_p_before: self.obs.d_p,
            collided,
            dt: self.cfg.sim.dt,
        });
        self.obs = obs;
        Ok(Step {
            obs,
            reward: terms.total(),
            terminated: matches!(
                status,
                EpisodeStatus::Collision(_) | EpisodeStatus::ReachedEnd
            ),
            truncated: matches!(status, EpisodeStatus::TimeLimit),
            info: StepInfo {
                cap_intervened,
                terms,
                lane_changed: after.lane != before.lane,
                status,
                time: self.episode.elapsed(),
            },
        })
    }
}
