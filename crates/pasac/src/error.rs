//! Typed errors of the crate.

use std::path::PathBuf;

/// A configuration value outside its valid range (see [`PasacConfig::validate`](crate::PasacConfig::validate)).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid config field `{field}`: {reason}")]
pub struct ConfigError {
    /// The offending field, as named in [`PasacConfig`](crate::PasacConfig).
    pub field: &'static str,
    /// Why the value was rejected.
    pub reason: String,
}

/// An action space that cannot be used (see [`HybridActionSpace::new`](crate::HybridActionSpace::new)).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpaceError {
    /// `num_discrete` was zero.
    #[error("a hybrid action space needs at least one discrete action")]
    NoDiscreteActions,
    /// `per_action` was given but its length is not the number of discrete actions.
    #[error("per-action parameter lists: expected {expected} (one per discrete action), got {got}")]
    PerActionLength {
        /// The number of discrete actions.
        expected: usize,
        /// The number of per-action lists given.
        got: usize,
    },
    /// A bound was not finite or had `low >= high`.
    #[error("continuous dimension {index}: bounds [{low}, {high}] must be finite with low < high")]
    BadBound {
        /// Index of the dimension in the flat continuous vector.
        index: usize,
        /// The lower bound given.
        low: f32,
        /// The upper bound given.
        high: f32,
    },
    /// The discrete actions' codes
    /// ([`HybridActionSpace::with_action_codes`](crate::HybridActionSpace::with_action_codes))
    /// do not fit the space.
    #[error("action codes: {reason}")]
    ActionCodes {
        /// What is wrong with them.
        reason: String,
    },
}

/// Anything [`Agent::new`](crate::Agent::new) can reject.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AgentError {
    /// The configuration did not validate.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The observation dimension was zero.
    #[error("observation dimension must be at least 1")]
    ZeroObservationDim,
    /// The replay buffer could not be created (its size overflows or cannot be allocated).
    #[error(transparent)]
    Buffer(#[from] DataError),
    /// The action space does not validate (a deserialised space, say).
    #[error(transparent)]
    Space(#[from] SpaceError),
    /// [`ParamHeads::Coded`](crate::ParamHeads::Coded) does not fit the action space.
    #[error("{reason}")]
    ParamHeads {
        /// What the space lacks.
        reason: String,
    },
}

/// Errors of [`Agent::save`](crate::Agent::save) and [`Agent::load`](crate::Agent::load).
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// Reading, writing or renaming the file failed.
    #[error("checkpoint I/O on {path}: {source}")]
    Io {
        /// The file involved.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file does not start with the PASAC checkpoint magic bytes.
    #[error("not a pasac checkpoint (bad magic bytes)")]
    BadMagic,
    /// The file was written by an incompatible format version.
    #[error("unsupported checkpoint format version {found} (this build reads version {supported})")]
    UnsupportedVersion {
        /// The version stored in the file.
        found: u32,
        /// The version this build reads and writes.
        supported: u32,
    },
    /// The file is shorter than its header says, or its checksum does not match its contents.
    #[error("corrupt checkpoint: {0}")]
    Corrupt(String),
    /// The networks stored do not fit the configuration stored (or the caller's expectations).
    #[error("checkpoint does not match: {0}")]
    Mismatch(String),
    /// The stored configuration or action space no longer validates.
    #[error("checkpoint holds an invalid agent description: {0}")]
    Invalid(String),
}

/// Data handed to the agent, its replay buffer or its action space that they cannot use: a
/// slice of the wrong width, a value that is not finite, or a loss that stopped being finite.
///
/// Each is caught where it enters, so a NaN never reaches the replay buffer or the networks
/// silently.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DataError {
    /// A slice had the wrong number of values.
    #[error("{what}: expected {expected} values, got {got}")]
    Length {
        /// What the slice was (observation, next observation, action weights, ...).
        what: &'static str,
        /// The width the agent or space expects.
        expected: usize,
        /// The width given.
        got: usize,
    },
    /// A value was NaN or infinite.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// What the value belonged to (observation, reward, actor output, ...).
        what: &'static str,
        /// Its index in that slice (0 for a scalar).
        index: usize,
        /// The value itself.
        value: f32,
    },
    /// An action's discrete index was not below the number of discrete actions.
    #[error("discrete action {index} out of range (the space has {count})")]
    DiscreteOutOfRange {
        /// The index given.
        index: usize,
        /// The number of discrete actions.
        count: usize,
    },
    /// A gradient step produced a non-finite loss; the networks were left as they were before it.
    #[error("update {update}: {which} is not finite ({value}); the step was not applied")]
    NonFiniteLoss {
        /// The gradient step (counting from 1) that failed.
        update: u64,
        /// Which loss or statistic (q_loss, v_loss, actor_loss, ...).
        which: &'static str,
        /// Its value.
        value: f32,
    },
    /// A replay buffer with a zero capacity or width.
    #[error(
        "replay buffer sizes must be positive (capacity {capacity}, obs_dim {obs_dim}, act_dim {act_dim})"
    )]
    ZeroSizedBuffer {
        /// Transitions requested.
        capacity: usize,
        /// Observation width.
        obs_dim: usize,
        /// Action width.
        act_dim: usize,
    },
    /// A replay buffer whose storage does not fit in memory (or in `usize`).
    #[error("a replay buffer of {capacity} transitions of {width} values cannot be allocated")]
    BufferTooLarge {
        /// Transitions requested.
        capacity: usize,
        /// Values per stored observation or action.
        width: usize,
    },
    /// Sampling was asked of an empty replay buffer.
    #[error("sampling from an empty replay buffer")]
    EmptyBuffer,
}

/// The first non-finite value of `values`, as a [`DataError::NonFinite`] named `what`.
pub(crate) fn check_finite(what: &'static str, values: &[f32]) -> Result<(), DataError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(DataError::NonFinite {
            what,
            index,
            value: values[index],
        }),
    }
}

/// A [`DataError::Length`] unless `got == expected`.
pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), DataError> {
    if got == expected {
        Ok(())
    } else {
        Err(DataError::Length {
            what,
            expected,
            got,
        })
    }
}
