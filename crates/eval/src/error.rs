//! The crate's error type.

use thiserror::Error;

/// What can go wrong in the environment, a controller or an experiment.
#[derive(Debug, Error)]
pub enum EvalError {
    /// The traffic simulator rejected a config or command.
    #[error("simulator: {0}")]
    Sim(#[from] traffic_sim::SimError),
    /// The MPC rejected a config or failed to solve.
    #[error("mpc: {0}")]
    Mpc(#[from] tlacc_mpc::MpcError),
    /// An MPC configuration is invalid.
    #[error("mpc config: {0}")]
    MpcConfig(#[from] tlacc_mpc::ConfigError),
    /// The PASAC agent rejected a config.
    #[error("pasac: {0}")]
    Agent(#[from] pasac::AgentError),
    /// The PASAC agent rejected an observation or produced a non-finite action.
    #[error("pasac: {0}")]
    Data(#[from] pasac::DataError),
    /// A PASAC checkpoint could not be read or written.
    #[error("checkpoint: {0}")]
    Checkpoint(#[from] pasac::CheckpointError),
    /// An invalid experiment setting.
    #[error("invalid {field}: {reason}")]
    Invalid {
        /// The setting.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The disk holding an output folder has less room than the run's first write needs
    /// (checked before any training).
    #[error("{path}: {available} bytes free, the first training state needs about {need}")]
    NoSpace {
        /// The folder.
        path: String,
        /// Bytes needed.
        need: u64,
        /// Bytes available.
        available: u64,
    },
    /// A config file does not parse.
    #[error("config {path}: {reason}")]
    Config {
        /// The file.
        path: String,
        /// The parser's message.
        reason: String,
    },
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, EvalError>;

pub(crate) fn invalid(field: &'static str, reason: impl Into<String>) -> EvalError {
    EvalError::Invalid {
        field,
        reason: reason.into(),
    }
}
