//! # lanechange
//!
//! Discretionary lane-change decision and control, reproducing Lin, Liu and Zheng (2024),
//! "Discretionary Lane-Change Decision and Control via Parameterized Soft Actor-Critic for Hybrid
//! Action Space". This root crate re-exports the workspace's crates and hosts the examples
//! (`cargo run --release --example compare`) and the criterion benches.
//!
//! - [`traffic_sim`]: the embedded traffic simulator, exact to SUMO's Krauss.
//! - [`tlacc_mpc`]: the condensed-QP MPC and the TLACC lane decision.
//! - [`pasac`]: the hybrid-action Soft Actor-Critic on burn.
//! - [`eval`]: the lane-change environment, controllers, experiments, tables and plots.
//! - [`hybrid_envs`]: the Platform and Hard Move benchmarks, ported from the originals.
//! - [`interrupt`]: SIGINT / SIGTERM as a request to stop at a training state.
//!
//! ```
//! use lanechange::traffic_sim::{EgoEpisode, ScenarioConfig, SimConfig};
//!
//! let mut ep = EgoEpisode::new(SimConfig::default(), ScenarioConfig::default(), 1)?;
//! ep.step(0.0, None)?;
//! assert!(ep.ego()?.pos > 50.0);
//! # Ok::<(), lanechange::traffic_sim::SimError>(())
//! ```

pub mod interrupt;

pub use hybrid_envs;
pub use lanechange_eval as eval;
pub use pasac;
pub use tlacc_mpc;
pub use traffic_sim;
