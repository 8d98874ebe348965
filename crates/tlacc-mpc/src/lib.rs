//! Condensed linear MPC for car following and the TLACC lane-change decision.
//!
//! This crate reproduces section 4 and Algorithm 2 of the PASAC lane-change
//! paper: a point-mass model predictive controller whose cost tracks a safe
//! gap to the preceding and following vehicles, a safe speed and zero jerk,
//! and the two-lane adaptive cruise control (TLACC) rule that compares the
//! optimal costs of staying and of changing lanes.
//!
//! * [`Model`]: `x(k+1) = A x(k) + B u(k)` with the paper's eq. (21), state
//!   `x = [d_p, d_f, v_ego, v_p, v_f, a, j]` ([`State`]) and input `u` the
//!   commanded acceleration.
//! * [`Condensed`]: `X = Phi x0 + Gamma U` over the horizon, built with faer.
//! * [`LaneMpc`]: the cost of eq. (22) over the predicted steps `k = 1..N`,
//!   plus a soft minimum gap and input bounds, as a linear program (absolute
//!   values via epigraph variables) or, optionally, a quadratic program
//!   (squared tracking terms), solved by clarabel. The problem is built once
//!   per lane kind; each solve only rewrites the right-hand side.
//! * [`Tlacc`]: Algorithm 2 on top of two [`LaneMpc`]s.
//! * [`CostWeights`]: the weights and set points in one plain serde struct,
//!   shared with the reward of the learning agent.
//! * [`fallback_accel`]: a documented safe braking action for when a solve
//!   fails; solve errors carry it.
//!
//! # Example
//!
//! ```
//! use tlacc_mpc::{LaneKind, LaneMpc, MpcConfig, State, Tlacc, TlaccConfig, plan_cost};
//!
//! // Leader 30 m ahead, 1 m/s slower; follower 20 m behind.
//! let x0 = State::from_array([30.0, 20.0, 13.89, 12.89, 13.0, 0.0, 0.0]);
//!
//! let config = MpcConfig::default();
//! let mut mpc = LaneMpc::new(&config, LaneKind::Current)?;
//! let plan = mpc.solve(&x0)?;
//! // Jerk is expensive, so the optimum is to hold the acceleration at 0;
//! // the cost is then the gap term alone, 0.5 * (4.9 + 4.8 + 4.7 + 4.6 + 4.5).
//! assert!((plan.cost - 11.75).abs() <= 1e-6 * 11.75);
//! assert_eq!(plan.u.len(), config.horizon);
//! assert!((plan_cost(&config, LaneKind::Current, &x0, &plan.u)? - plan.cost).abs() < 1e-12);
//!
//! // TLACC: the current lane costs more than J_th = 0.8, so the target lane
//! // is solved too; an empty target lane (far vehicles) is no better here.
//! let mut tlacc = Tlacc::new(&TlaccConfig::default())?;
//! let target = x0.with_absent_preceding().with_absent_following();
//! let d = tlacc.decide(&x0, &target)?;
//! assert!(!d.change);
//! assert!(d.cost_target.is_some());
//! # Ok::<(), tlacc_mpc::MpcError>(())
//! ```
//!
//! # Erratum in the paper's state definition
//!
//! The paper calls `x4` and `x5` the speed differences `v_p - v_ego` and
//! `v_ego - v_f`, but its `A` computes `d_p(k+1) = d_p - Ts v_ego + Ts x4`,
//! which is only the gap dynamics if `x4 = v_p` (with a difference the ego
//! speed would be subtracted twice); likewise `x5 = v_f`. The crate
//! implements the consistent reading: `x4` and `x5` are the neighbours'
//! **absolute** speeds, held constant over the horizon as in section 4.3.
//!
//! # Absent neighbours
//!
//! A lane without a preceding or following vehicle is encoded as a far
//! vehicle: gap [`State::FAR_GAP`] = 1000 m at the ego's speed
//! ([`State::with_absent_preceding`], [`State::with_absent_following`]). The
//! gap then stays constant over the horizon, so its term is a constant that
//! does not influence the plan (it does enter `J`, which TLACC compares, just
//! as the paper's cost would with a distant vehicle). Non-finite states are
//! rejected rather than guessed at.
//!
//! # Problem size
//!
//! The literal formulation has, at `N = 5`, 25 variables and 50 rows in the
//! current lane (35 and 70 in the target lane). [`Formulation`] applies four
//! exact reductions: constant terms are evaluated directly, the minimum-gap
//! slack is merged into the gap's epigraph, the last input is tied to the
//! previous one (15 x 33 and 18 x 42 so far), and terms whose linear piece
//! cannot change within the input bounds become linear costs. The last one
//! depends on the state, so [`LaneMpc`] keeps one prebuilt structure per
//! pattern met (at most [`MAX_STRUCTURES`]); typical states solve about
//! 9 x 17. Each structure is built once and then only has `b` and `q`
//! rewritten in place. See [`Formulation`] and the crate's
//! `BENCHMARKS-mpc.md` for what each step buys.

#![deny(missing_docs)]

mod condense;
mod config;
mod cost;
mod error;
mod fallback;
mod model;
mod problem;
mod structure;
mod terms;
mod tlacc;

pub use condense::Condensed;
pub use config::{
    CostForm, CostWeights, Formulation, GapCost, LaneKind, MAX_HORIZON, MpcConfig, SolverOptions,
    TlaccConfig,
};
pub use cost::plan_cost;
pub use error::{ConfigError, MpcError, SolveStatus};
pub use fallback::fallback_accel;
pub use model::{ACCEL, D_F, D_P, JERK, Model, STATE_DIM, STATE_NAMES, State, V_EGO, V_F, V_P};
pub use problem::{LaneMpc, MAX_STRUCTURES, Plan};
pub use tlacc::{Decision, Tlacc};

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
