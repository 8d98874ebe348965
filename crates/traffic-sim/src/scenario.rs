//! Episodes for one externally controlled ego vehicle: warm-up, the paper's typical start, and
//! the end conditions (collision, road end, time limit).

use serde::{Deserialize, Serialize};

use crate::backend::Backend;
use crate::car_following::{CarFollowing, LeaderInfo};
use crate::config::SimConfig;
use crate::error::{Result, SimError, check_positive, check_range, invalid};
use crate::sensing::{LaneNeighbours, Neighbour, Neighbours};
use crate::sim::{Collision, Control, Simulation, VehicleId, VehicleSpec, VehicleState};

/// A slower leader placed ahead of the ego at the start (the paper's "typical initial condition":
/// the leader at 12.89 m/s, the ego at 13.89 m/s; the paper gives no gap).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LeaderStart {
    /// Bumper-to-bumper gap ahead of the ego, m. Ours: the paper gives only the two speeds.
    pub gap: f64,
    /// Its speed at the start, m/s (paper: 12.89).
    pub speed: f64,
    /// Its desired speed for the rest of the episode.
    pub desired_speed: LeaderDesiredSpeed,
}

impl Default for LeaderStart {
    fn default() -> Self {
        Self {
            gap: 30.0,
            speed: 12.89,
            desired_speed: LeaderDesiredSpeed::Start,
        }
    }
}

/// What the placed leader drives at after the start. The paper names only its initial speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LeaderDesiredSpeed {
    /// Its start speed: its speed factor is fixed to `speed / speed_limit`, so it keeps driving
    /// slower than the ego wants to for the whole episode.
    #[default]
    Start,
    /// Its own, drawn from the traffic's speed-factor distribution like any inserted vehicle: a
    /// SUMO vehicle given a departure speed then accelerates to its own desired speed.
    Drawn,
}

/// How an episode places the ego.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartProtocol {
    /// The typical initial condition: the ego behind [`ScenarioConfig::leader`].
    #[default]
    Typical,
    /// The ego alone in the cleared region, behind whatever traffic the warm-up left ahead.
    Traffic,
}

/// How an ego episode starts and ends.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScenarioConfig {
    /// Traffic-only warm-up before the ego appears, s. The default, 80 s, lets vehicles inserted at
    /// the start reach the road end (1000 m at 13.89 m/s takes 72 s), so the ego starts in steady
    /// traffic.
    pub warm_up: f64,
    /// `Some(s)`: on a backend that can ([`Backend::prefill`]), the first `warm_up - s` seconds of
    /// the warm-up are not simulated but filled in directly ([`Simulation::prefill`]), and only the
    /// last `s` seconds are simulated, so that dawdling and lane changes act before the ego
    /// appears. Default 10 s: it cuts the per-episode warm-up from 800 steps to 100 with the same
    /// traffic statistics (tested in `tests/warm_up.rs`). `None` simulates the whole warm-up.
    pub warm_up_settle: Option<f64>,
    /// The ego's lane.
    pub ego_lane: usize,
    /// The ego's front-bumper position, m (the paper's 50 m buffer at the road start).
    pub ego_position: f64,
    /// The ego's initial speed, m/s (paper: 13.89).
    pub ego_speed: f64,
    /// Whether the ego starts behind a placed leader or in traffic as the warm-up left it.
    pub start: StartProtocol,
    /// The placed leader of [`StartProtocol::Typical`] (paper: 12.89 m/s); unused otherwise.
    pub leader: LeaderStart,
    /// Traffic in the ego's lane within this distance behind the ego's rear or ahead of the
    /// placed leader (or the ego, without leader) is removed when the ego appears, m.
    pub clearance: f64,
    /// Episode time limit after the ego appears, s (truncation).
    pub time_limit: f64,
}

impl Default for ScenarioConfig {
    fn default() -> Self {
        Self {
            warm_up: 80.0,
            warm_up_settle: Some(10.0),
            ego_lane: 0,
            ego_position: 50.0,
            ego_speed: 13.89,
            start: StartProtocol::Typical,
            leader: LeaderStart::default(),
            clearance: 15.0,
            time_limit: 120.0,
        }
    }
}

impl ScenarioConfig {
    /// Checks every field against the road of `sim`.
    pub fn validate(&self, sim: &SimConfig) -> Result<()> {
        check_range("scenario.warm_up", self.warm_up, 0.0, 1e5)?;
        if let Some(settle) = self.warm_up_settle {
            check_range("scenario.warm_up_settle", settle, 0.0, 1e5)?;
        }
        if self.ego_lane >= sim.road.lanes {
            return Err(SimError::UnknownLane {
                lane: self.ego_lane,
                lanes: sim.road.lanes,
            });
        }
        check_range(
            "scenario.ego_position",
            self.ego_position,
            sim.ego.length,
            sim.road.length,
        )?;
        check_range("scenario.ego_speed", self.ego_speed, 0.0, 1e3)?;
        if self.start == StartProtocol::Typical {
            let l = self.leader;
            check_range("scenario.leader.gap", l.gap, 0.0, sim.road.length)?;
            check_positive("scenario.leader.speed", l.speed)?;
            if self.ego_position + l.gap + sim.traffic.length > sim.road.length {
                return Err(invalid(
                    "scenario.leader.gap",
                    "the leader would start beyond the road end",
                ));
            }
        }
        check_range("scenario.clearance", self.clearance, 0.0, 1e4)?;
        check_positive("scenario.time_limit", self.time_limit)?;
        Ok(())
    }
}

/// Where an episode stands after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EpisodeStatus {
    /// Still going.
    Running,
    /// The ego collided (termination).
    Collision(Collision),
    /// The ego's front reached the road end (termination).
    ReachedEnd,
    /// The time limit ran out (truncation).
    TimeLimit,
}

impl EpisodeStatus {
    /// Whether the episode is over for any reason.
    pub fn is_over(&self) -> bool {
        !matches!(self, Self::Running)
    }
    fn name(&self) -> &'static str {
        match self {
            Self::Running => "running",
            Self::Collision(_) => "collision",
            Self::ReachedEnd => "road end",
            Self::TimeLimit => "time limit",
        }
    }
}

/// One ego vehicle in traffic, episode by episode, on any [`Backend`] (the embedded
/// [`Simulation`] by default). Resetting reuses every buffer.
///
/// The ego's state and neighbours are read once after every step (and reset) and kept, so that
/// reading them is free on every backend.
pub struct EgoEpisode<B: Backend = Simulation> {
    sim: B,
    scenario: ScenarioConfig,
    ego: VehicleId,
    ego_state: VehicleState,
    neighbours: Neighbours,
    start_step: u64,
    status: EpisodeStatus,
    seed: u64,
}

impl EgoEpisode<Simulation> {
    /// Validates both configs and starts the first episode with `seed` on the embedded simulator.
    pub fn new(sim: SimConfig, scenario: ScenarioConfig, seed: u64) -> Result<Self> {
        scenario.validate(&sim)?;
        Self::with_backend(Simulation::new(sim, seed)?, scenario, seed)
    }

    /// The underlying simulation.
    pub fn sim(&self) -> &Simulation {
        &self.sim
    }
}

impl<B: Backend> EgoEpisode<B> {
    /// Validates the scenario against the backend's config and starts the first episode with
    /// `seed` on `backend`.
    pub fn with_backend(backend: B, scenario: ScenarioConfig, seed: u64) -> Result<Self> {
        scenario.validate(backend.config())?;
        let lane = LaneNeighbours {
            lane: 0,
            leader: Neighbour::absent(0.0, 0.0),
            follower: Neighbour::absent(0.0, 0.0),
        };
        let mut ep = Self {
            sim: backend,
            scenario,
            ego: 0,
            ego_state: VehicleState {
                id: 0,
                lane: 0,
                pos: 0.0,
                speed: 0.0,
                accel: 0.0,
                jerk: 0.0,
                length: 0.0,
                max_speed: 0.0,
                lateral: 0.0,
                control: Control::Acceleration,
            },
            neighbours: Neighbours {
                own: lane,
                left: None,
                right: None,
            },
            start_step: 0,
            status: EpisodeStatus::Running,
            seed,
        };
        ep.reset(seed)?;
        Ok(ep)
    }

    /// Starts a new episode: empty road, warm-up, then the ego (and its leader) placed.
    pub fn reset(&mut self, seed: u64) -> Result<()> {
        let sc = self.scenario;
        self.seed = seed;
        self.sim.reset(seed)?;
        let cfg = *self.sim.config();
        let simulated = match sc.warm_up_settle {
            Some(settle) if settle < sc.warm_up && self.sim.prefill(sc.warm_up - settle)? => settle,
            _ => sc.warm_up,
        };
        self.sim.advance((simulated / cfg.dt).round() as u64)?;
        let ego_rear = sc.ego_position - cfg.ego.length;
        let leader = (sc.start == StartProtocol::Typical).then_some(sc.leader);
        let ahead = match leader {
            Some(l) => sc.ego_position + l.gap + cfg.traffic.length,
            None => sc.ego_position,
        };
        self.sim.clear_region(
            sc.ego_lane,
            ego_rear - sc.clearance,
            ahead + sc.clearance + cfg.traffic.length,
        )?;
        self.ego = self.sim.add_vehicle(VehicleSpec {
            lane: sc.ego_lane,
            pos: sc.ego_position,
            speed: sc.ego_speed,
            control: Control::Acceleration,
            speed_factor: None,
        })?;
        if let Some(l) = leader {
            self.sim.add_vehicle(VehicleSpec {
                lane: sc.ego_lane,
                pos: ahead,
                speed: l.speed,
                control: Control::Model,
                speed_factor: match l.desired_speed {
                    LeaderDesiredSpeed::Start => Some(l.speed / cfg.road.speed_limit),
                    LeaderDesiredSpeed::Drawn => None,
                },
            })?;
        }
        self.sim.flush_insertions()?;
        self.start_step = self.sim.steps();
        self.status = EpisodeStatus::Running;
        self.read_ego()
    }

    /// Reads the ego's state and neighbours again, after vehicles were added or removed through
    /// [`EgoEpisode::backend_mut`].
    pub fn refresh(&mut self) -> Result<()> {
        self.read_ego()
    }

    fn read_ego(&mut self) -> Result<()> {
        self.ego_state = self.sim.vehicle(self.ego)?;
        self.neighbours = self.sim.neighbours(self.ego)?;
        Ok(())
    }

    /// Applies `accel` (clipped to the ego bounds) over the next step and, if `target_lane` is
    /// given, changes the ego to that adjacent lane at the end of the step's movement.
    pub fn step(&mut self, accel: f64, target_lane: Option<usize>) -> Result<EpisodeStatus> {
        if self.status.is_over() {
            return Err(SimError::EpisodeOver(self.status.name()));
        }
        self.sim.set_acceleration(self.ego, accel)?;
        if let Some(lane) = target_lane {
            self.sim.request_lane_change(self.ego, lane)?;
        }
        self.sim.step()?;
        let collision = self
            .sim
            .collisions()
            .iter()
            .find(|c| c.vehicle == self.ego)
            .copied();
        let read = self.read_ego();
        if let Some(c) = collision {
            // A backend may have taken a collider off the road: then the last state stands.
            self.status = EpisodeStatus::Collision(c);
            return Ok(self.status);
        }
        read?;
        self.status = if self.ego_state.pos >= self.sim.config().road.length {
            EpisodeStatus::ReachedEnd
        } else if self.elapsed() >= self.scenario.time_limit - 1e-9 {
            EpisodeStatus::TimeLimit
        } else {
            EpisodeStatus::Running
        };
        Ok(self.status)
    }

    /// The speed the safe-speed check ([`crate::SafetyChecks::safe_speed`]) caps the ego's next
    /// speed at, given the state after the last step: the car-following model's safe speed behind
    /// the ego's current leader (`None` when the check is off or no leader is sensed). A command
    /// whose next speed `v + a dt` stays at or below it is carried out unchanged. Computed with this
    /// crate's car-following model from the sensed leader, which is what the embedded simulator
    /// applies; on real SUMO it is the same formula (Krauss `vsafe`, matched to SUMO within 1e-6
    /// by the reference tests), not a value read back from SUMO.
    pub fn speed_cap(&self) -> Option<f64> {
        let cfg = self.sim.config();
        let leader = self.neighbours.own.leader;
        if !cfg.ego.safety.safe_speed || !leader.is_present() {
            return None;
        }
        let info = LeaderInfo {
            gap: leader.gap,
            speed: leader.speed,
            decel: cfg.traffic.apparent_decel,
        };
        Some(
            cfg.car_follow_model()
                .safe_speed(self.ego_state.speed, &info, cfg.dt)
                .max(0.0),
        )
    }

    /// Seconds since the ego appeared.
    pub fn elapsed(&self) -> f64 {
        (self.sim.steps() - self.start_step) as f64 * self.sim.config().dt
    }

    /// The status after the last step.
    pub fn status(&self) -> EpisodeStatus {
        self.status
    }

    /// The seed of the current episode.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The ego's id.
    pub fn ego_id(&self) -> VehicleId {
        self.ego
    }

    /// Every vehicle on the road ([`Backend::all_vehicles`]).
    ///
    /// # Errors
    /// [`SimError::Unsupported`] from a backend that cannot list them.
    pub fn all_vehicles(&mut self) -> Result<Vec<VehicleState>> {
        self.sim.all_vehicles()
    }

    /// The ego's state after the last step.
    pub fn ego(&self) -> Result<VehicleState> {
        Ok(self.ego_state)
    }

    /// The ego's six neighbours after the last step.
    pub fn neighbours(&self) -> Result<Neighbours> {
        Ok(self.neighbours)
    }

    /// The backend.
    pub fn backend(&self) -> &B {
        &self.sim
    }

    /// The backend, mutably (for extra vehicles or commands between steps).
    pub fn backend_mut(&mut self) -> &mut B {
        &mut self.sim
    }

    /// The scenario.
    pub fn scenario(&self) -> &ScenarioConfig {
        &self.scenario
    }
}
