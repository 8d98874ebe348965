//! # lanechange-eval
//!
//! The paper's lane-change experiment, composed from the workspace's crates:
//! [`env::LaneChangeEnv`] (state eq. 11, hybrid action eq. 12, reward eqs. 13-16 over the
//! embedded traffic simulator or, with the feature `sumo`, real SUMO), the [`controllers`]
//! compared (PASAC, TLACC-MPC, ACC only, a rule-based lane changer; several PASAC checkpoints as
//! one policy, [`ensemble`]), the episode [`runner`], PASAC
//! [`train`]ing (with training states, so that a killed run resumes bit for bit:
//! [`train::TrainRun`]; or several learners on one stream, saved as an ensemble:
//! [`train::TrainConfig::members`]; or a run's last checkpoints listed as one:
//! [`train::TrainConfig::snapshots`]; or a learner correcting the MPC's acceleration:
//! [`train::ActionReading::MpcResidual`]), the [`probe`] of a controller (the empty road; PASAC's lane decision
//! behind a slow leader), a top-down [`render`]er with GIF clips ([`video`]), and the metrics,
//! tables and figures of Tables 3-4 and Figures 3-6, keyed by a table row ([`ControllerId`]: a
//! [`ControllerKind`] under a name, so that several PASAC rows, [`rows`], sit side by side) and
//! [`Density`]; every episode's reward is kept by term ([`reward::TermSums`]). By default the
//! ego runs under the safety checks of SUMO's default modes for a vehicle driven over TraCI
//! ([`env::EnvConfig::safety`]). Every reading the paper leaves open is a field of
//! [`env::EnvConfig`] (the reward's gap cost and scale, the start protocol, the MPC's bound on
//! its first input, ...), with defaults calibrated on TLACC against the paper's MPC.
//!
//! ```
//! use lanechange_eval::controllers::TlaccController;
//! use lanechange_eval::env::{EnvConfig, LaneChangeEnv};
//! use lanechange_eval::runner::run_episode;
//!
//! let cfg = EnvConfig::default();
//! let mut env = LaneChangeEnv::new(cfg, 1)?;
//! let mut mpc = TlaccController::new(&cfg)?;
//! let result = run_episode(&mut env, &mut mpc, 7, false)?;
//! assert!(!result.collided && result.steps > 500);
//! # Ok::<(), lanechange_eval::EvalError>(())
//! ```

pub mod controllers;
pub mod ensemble;
pub mod env;
pub mod error;
pub mod keys;
pub mod metrics;
pub mod plots;
pub mod probe;
pub mod record;
pub mod render;
pub mod report;
pub mod reward;
pub mod rows;
pub mod runner;
pub mod train;
pub mod video;

pub use error::{EvalError, Result};
pub use keys::{ControllerId, ControllerKind, Density};
