//! # lanechange-traffic-sim
//!
//! A fast, deterministic traffic simulator for lane-change research: a straight multi-lane road
//! with SUMO-style traffic, and externally controlled vehicles (the ego) driven by acceleration or
//! speed commands.
//!
//! - **Car following** behind one trait, [`CarFollowing`]: SUMO's [`Krauss`] exactly as SUMO 1.28
//!   computes it (semi-implicit Euler, discrete stop speed, emergency braking, dawdling), checked
//!   step by step against SUMO's own output, and the [`Idm`] (with highway-env's preset).
//! - **Lane changes** of the traffic by MOBIL with a keep-right bias and safety checks
//!   ([`LaneChangeConfig`]), instantaneous, switchable off.
//! - **Inflow** like SUMO's `probability` flow: each step a vehicle arrives with probability
//!   `rate * dt` into a random lane, inserted at the highest safe speed behind the last vehicle of
//!   that lane, waiting while that is not possible.
//! - **Gaps** are bumper to bumper everywhere: the leader's rear minus one's own front, with no
//!   minGap subtracted (SUMO's `getLeader` subtracts it; Krauss uses the gap minus minGap inside).
//! - **Sensing** of the six neighbours ([`Neighbours`]) and **collision** detection for every
//!   externally controlled vehicle.
//! - **Safety checks** on the ego's commands as SUMO applies them over TraCI ([`SafetyChecks`]:
//!   speed capped at the Krauss safe speed, unsafe lane changes dropped), off by default.
//! - **Episodes** for one ego ([`EgoEpisode`]): warm-up (mostly prefilled, see
//!   [`Simulation::prefill`]), the paper's typical start, end at the road end, a collision or a
//!   time limit.
//! - **Backends**: [`Backend`] is what an episode needs from a simulator; the embedded
//!   [`Simulation`] implements it, and so does real SUMO over TraCI (`sumo::SumoBackend`, cargo
//!   feature `sumo`).
//! - **Determinism**: one seed drives everything; the same seed and commands give bit-identical
//!   trajectories.
//!
//! Step order follows SUMO: every speed is planned from the same snapshot, then all vehicles move,
//! vehicles past the road end leave, lane changes happen (requests of external vehicles first),
//! then new vehicles are inserted.
//!
//! ```
//! use traffic_sim::{EgoEpisode, EpisodeStatus, ScenarioConfig, SimConfig};
//!
//! let mut ep = EgoEpisode::new(SimConfig::default(), ScenarioConfig::default(), 7)?;
//! let mut status = EpisodeStatus::Running;
//! while !status.is_over() {
//!     // Hold the speed limit with a crude proportional rule, and never change lanes.
//!     let ego = ep.ego()?;
//!     let n = ep.neighbours()?;
//!     let accel = if n.own.leader.gap < 20.0 { -2.0 } else { 13.89 - ego.speed };
//!     status = ep.step(accel, None)?;
//! }
//! assert!(ep.elapsed() > 10.0);
//! # Ok::<(), traffic_sim::SimError>(())
//! ```
//!
//! The README's example, run as a test here:
//!
//! ```
//! use traffic_sim::{EgoEpisode, EpisodeStatus, ScenarioConfig, SimConfig};
//!
//! let mut ep = EgoEpisode::new(SimConfig::default(), ScenarioConfig::default(), 7)?;
//! let lead = ep.neighbours()?.own.leader;
//! assert!((lead.gap - 30.0).abs() < 1e-9 && lead.speed == 12.89);
//! let mut status = ep.step(0.0, None)?;
//! while !status.is_over() {
//!     status = ep.step(0.0, None)?;
//! }
//! assert!(matches!(status, EpisodeStatus::Collision(_)) && ep.elapsed() <= 30.1 + 1e-9);
//! # Ok::<(), traffic_sim::SimError>(())
//! ```

pub mod backend;
pub mod car_following;
pub mod config;
pub mod error;
pub mod idm;
pub mod krauss;
pub mod mobil;
pub mod platoon;
pub mod scenario;
pub mod sensing;
pub mod sim;
#[cfg(feature = "sumo")]
pub mod sumo;

pub use backend::Backend;
pub use car_following::{CarFollowModel, CarFollowing, CarFollowingKind, LeaderInfo};
pub use config::{
    EgoConfig, FlowConfig, LaneChangeConfig, RoadConfig, SafetyChecks, SimConfig, VehicleType,
};
pub use error::{Result, SimError};
pub use idm::Idm;
pub use krauss::Krauss;
pub use scenario::{
    EgoEpisode, EpisodeStatus, LeaderDesiredSpeed, LeaderStart, ScenarioConfig, StartProtocol,
};
pub use sensing::{LaneNeighbours, Neighbour, Neighbours};
pub use sim::{
    Collision, CollisionSide, Control, SimStats, Simulation, VehicleId, VehicleSpec, VehicleState,
};
