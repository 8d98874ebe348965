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
