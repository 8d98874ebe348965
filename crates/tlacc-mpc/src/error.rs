//! Typed errors: every failure names the field, value or solver status involved.

use std::fmt;

use thiserror::Error;

use crate::config::LaneKind;

/// A configuration value that cannot define a well-posed controller.
///
/// Returned by [`MpcConfig::validate`](crate::MpcConfig::validate) and
/// [`TlaccConfig::validate`](crate::TlaccConfig::validate), and therefore by
/// every constructor, so a controller never exists with a bad configuration.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// A field that must be a finite number is NaN or infinite.
    #[error("config field `{field}` must be finite, got {value}")]
    NonFinite {
        /// Dotted path of the field, e.g. `weights.w1`.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The sampling time must be strictly positive.
    #[error("sampling time `ts` must be > 0, got {0}")]
    NonPositiveTs(f64),
    /// The prediction horizon must contain at least one step.
    #[error("prediction horizon must be >= 1, got 0")]
    ZeroHorizon,
    /// The prediction horizon is larger than [`MAX_HORIZON`](crate::MAX_HORIZON).
    #[error("prediction horizon {got} exceeds the supported maximum {max}")]
    HorizonTooLong {
        /// Requested horizon.
        got: usize,
        /// Largest accepted horizon.
        max: usize,
    },
    /// The input bounds leave no room for a decision.
    #[error("acceleration bounds need a_min < a_max, got a_min = {a_min}, a_max = {a_max}")]
    InvalidAccelBounds {
        /// Lower bound on the commanded acceleration.
        a_min: f64,
        /// Upper bound on the commanded acceleration.
        a_max: f64,
    },
    /// A weight, penalty or margin that must be non-negative is negative.
    #[error("config field `{field}` must be >= 0, got {value}")]
    Negative {
        /// Dotted path of the field.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A solver tolerance is not strictly positive.
    #[error("solver option `{field}` must be > 0, got {value}")]
    NonPositiveTolerance {
        /// Name of the tolerance.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The solver iteration limit is zero.
    #[error("solver option `max_iter` must be >= 1, got 0")]
    ZeroMaxIter,
    /// Two options that cannot be combined.
    #[error("unsupported configuration: {0}")]
    Unsupported(&'static str),
}

/// Termination status of the interior-point solver, mirrored from clarabel so
/// that this crate's public API does not change with clarabel's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SolveStatus {
    /// The solver has not run.
    Unsolved,
    /// Solved to the requested tolerances.
    Solved,
    /// Primal infeasibility certificate found (cannot happen for a valid
    /// configuration: all gap constraints are soft).
    PrimalInfeasible,
    /// Dual infeasibility (unboundedness) certificate found.
    DualInfeasible,
    /// Solved to reduced accuracy only.
    AlmostSolved,
    /// Primal infeasible to reduced accuracy.
    AlmostPrimalInfeasible,
    /// Dual infeasible to reduced accuracy.
    AlmostDualInfeasible,
    /// Iteration limit reached.
    MaxIterations,
    /// Time limit reached.
    MaxTime,
    /// Numerical breakdown inside the solver.
    NumericalError,
    /// The solver stopped making progress.
    InsufficientProgress,
    /// Stopped by a user callback.
    CallbackTerminated,
}

impl SolveStatus {
    pub(crate) fn from_clarabel(status: clarabel::solver::SolverStatus) -> Self {
        use clarabel::solver::SolverStatus as S;
        match status {
            S::Unsolved => Self::Unsolved,
            S::Solved => Self::Solved,
            S::PrimalInfeasible => Self::PrimalInfeasible,
            S::DualInfeasible => Self::DualInfeasible,
            S::AlmostSolved => Self::AlmostSolved,
            S::AlmostPrimalInfeasible => Self::AlmostPrimalInfeasible,
            S::AlmostDualInfeasible => Self::AlmostDualInfeasible,
            S::MaxIterations => Self::MaxIterations,
            S::MaxTime => Self::MaxTime,
            S::NumericalError => Self::NumericalError,
            S::InsufficientProgress => Self::InsufficientProgress,
            S::CallbackTerminated => Self::CallbackTerminated,
        }
    }

    /// The status as a stable identifier, e.g. `"MaxIterations"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Unsolved => "Unsolved",
            Self::Solved => "Solved",
            Self::PrimalInfeasible => "PrimalInfeasible",
            Self::DualInfeasible => "DualInfeasible",
            Self::AlmostSolved => "AlmostSolved",
            Self::AlmostPrimalInfeasible => "AlmostPrimalInfeasible",
            Self::AlmostDualInfeasible => "AlmostDualInfeasible",
            Self::MaxIterations => "MaxIterations",
            Self::MaxTime => "MaxTime",
            Self::NumericalError => "NumericalError",
            Self::InsufficientProgress => "InsufficientProgress",
            Self::CallbackTerminated => "CallbackTerminated",
        }
    }
}

impl fmt::Display for SolveStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Everything that can go wrong while building or running the controller.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MpcError {
    /// The configuration was rejected; nothing was built.
    #[error("invalid configuration: {0}")]
    Config(#[from] ConfigError),
    /// A state component is NaN or infinite. Absent neighbours must be
    /// encoded as far vehicles (see [`State::FAR_GAP`](crate::State::FAR_GAP)), not as infinity.
    #[error("state component `{name}` (index {index}) must be finite, got {value}")]
    NonFiniteState {
        /// Index into `[d_p, d_f, v_ego, v_p, v_f, a, j]`.
        index: usize,
        /// Name of the component.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// An input sequence has the wrong number of entries for the horizon.
    #[error("input sequence has {got} entries, the horizon needs {expected}")]
    InputLength {
        /// Entries supplied.
        got: usize,
        /// Entries expected (the horizon N).
        expected: usize,
    },
    /// An input of a plan is NaN or infinite.
    #[error("input u[{index}] must be finite, got {value}")]
    NonFiniteInput {
        /// Step index in the plan.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// The upper bound given for the first input is NaN.
    #[error("the first input's upper bound must not be NaN")]
    NanInputBound,
    /// clarabel refused the problem data at setup or update. This indicates
    /// a bug in the problem construction rather than bad user input.
    #[error("solver setup failed: {0}")]
    SolverSetup(String),
    /// The solver ran but did not report `Solved`. `fallback_accel` is
    /// [`fallback_accel`](crate::fallback_accel) of the state that was being
    /// solved, ready to apply.
    #[error(
        "{lane} lane solve failed with status {status}; fallback acceleration {fallback_accel} m/s^2"
    )]
    SolveFailed {
        /// Lane whose problem failed.
        lane: LaneKind,
        /// Solver status at termination.
        status: SolveStatus,
        /// Safe braking acceleration computed from the state.
        fallback_accel: f64,
    },
    /// The solver claimed success but the plan's cost is not finite.
    #[error(
        "{lane} lane plan has non-finite cost {cost}; fallback acceleration {fallback_accel} m/s^2"
    )]
    NonFiniteCost {
        /// Lane whose plan is unusable.
        lane: LaneKind,
        /// The cost that was computed.
        cost: f64,
        /// Safe braking acceleration computed from the state.
        fallback_accel: f64,
    },
}

impl MpcError {
    /// The fallback acceleration carried by solve failures, if any.
    ///
    /// Input and configuration errors carry none: the caller has no valid
    /// state to brake from, so it must decide itself.
    pub fn fallback_accel(&self) -> Option<f64> {
        match self {
            Self::SolveFailed { fallback_accel, .. }
            | Self::NonFiniteCost { fallback_accel, .. } => Some(*fallback_accel),
            _ => None,
        }
    }

    /// The solver status carried by [`MpcError::SolveFailed`], if any.
    pub fn solve_status(&self) -> Option<SolveStatus> {
        match self {
            Self::SolveFailed { status, .. } => Some(*status),
            _ => None,
        }
    }
}
