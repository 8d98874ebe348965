//! The one error type of the crate.

use thiserror::Error;

/// Everything that can go wrong when building or driving a simulation.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// A configuration field holds a value outside its valid range.
    #[error("invalid config field `{field}`: {reason}")]
    InvalidConfig {
        /// Dotted path of the offending field, e.g. `road.length`.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A lane index that the road does not have.
    #[error("unknown lane {lane}: the road has {lanes} lane(s)")]
    UnknownLane {
        /// The requested lane.
        lane: usize,
        /// Number of lanes on the road.
        lanes: usize,
    },
    /// A vehicle id that is not (or no longer) in the simulation.
    #[error("unknown vehicle {0}")]
    UnknownVehicle(u64),
    /// A command (acceleration or speed) that is NaN or infinite.
    #[error("non-finite {what} command {value} for vehicle {vehicle}")]
    NonFiniteCommand {
        /// `acceleration` or `speed`.
        what: &'static str,
        /// The rejected value.
        value: f64,
        /// The vehicle it was meant for.
        vehicle: u64,
    },
    /// A command sent to a vehicle driven by its car-following model.
    #[error("vehicle {0} is driven by its car-following model and takes no external command")]
    NotExternallyControlled(u64),
    /// A vehicle cannot be placed where it was asked to be.
    #[error("cannot place vehicle: {0}")]
    Placement(String),
    /// A step was asked of an episode that has already ended.
    #[error("the episode has ended ({0}); reset it first")]
    EpisodeOver(&'static str),
    /// The backend cannot do what was asked (for example, list every vehicle for a renderer).
    #[error("the {backend} backend does not support {what}")]
    Unsupported {
        /// The backend's name.
        backend: &'static str,
        /// What was asked.
        what: &'static str,
    },
    /// A malformed platoon trajectory file or row.
    #[error("platoon input: {0}")]
    PlatoonInput(String),
    /// No working SUMO binary was found (feature `sumo`).
    #[error("SUMO not found: {hint}")]
    SumoNotFound {
        /// Where it was looked for and how to install it.
        hint: String,
    },
    /// SUMO could not be started, or its scenario files could not be written (feature `sumo`).
    #[error("cannot launch SUMO: {0}")]
    SumoLaunch(String),
    /// SUMO answered a TraCI command with an error or "not implemented" status.
    #[error("TraCI command 0x{command:02x} failed ({status}): {message}")]
    Traci {
        /// The TraCI command id.
        command: u8,
        /// `error` or `not implemented`.
        status: &'static str,
        /// SUMO's own description.
        message: String,
    },
    /// A TraCI reply that does not parse: truncated, wrong type or wrong command.
    #[error("malformed TraCI reply: {0}")]
    TraciProtocol(String),
    /// The SUMO process closed the connection or exited.
    #[error("SUMO crashed or closed the connection: {0}")]
    SumoCrashed(String),
    /// SUMO did not accept the connection or answer within the timeout.
    #[error("timed out waiting for SUMO: {0}")]
    Timeout(String),
}

impl SimError {
    /// Whether the simulator process itself failed (a remote backend crashed or went silent),
    /// as opposed to a bad request: the episode is lost, a new backend can replay it.
    pub fn is_backend_failure(&self) -> bool {
        matches!(self, Self::SumoCrashed(_) | Self::Timeout(_))
    }
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, SimError>;

pub(crate) fn invalid(field: &'static str, reason: impl Into<String>) -> SimError {
    SimError::InvalidConfig {
        field,
        reason: reason.into(),
    }
}

/// Checks that `value` is finite and inside `[lo, hi]`.
pub(crate) fn check_range(field: &'static str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if !value.is_finite() {
        return Err(invalid(field, format!("must be finite, got {value}")));
    }
    if value < lo || value > hi {
        return Err(invalid(
            field,
            format!("must lie in [{lo}, {hi}], got {value}"),
        ));
    }
    Ok(())
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<()> {
    if !value.is_finite() || value <= 0.0 {
        return Err(invalid(
            field,
            format!("must be finite and > 0, got {value}"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::SimError;

    #[test]
    fn only_process_failures_count_as_backend_failures() {
        assert!(SimError::SumoCrashed("reset".into()).is_backend_failure());
        assert!(SimError::Timeout("no reply".into()).is_backend_failure());
        assert!(!SimError::UnknownVehicle(3).is_backend_failure());
        assert!(!SimError::TraciProtocol("short".into()).is_backend_failure());
    }
}
