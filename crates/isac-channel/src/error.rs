//! The crate's one error type.

use thiserror::Error;

/// Why a channel request cannot be served. Every variant names the offending
/// input so that a CLI can print it as is.
#[derive(Debug, Error)]
pub enum ChannelError {
    /// A time outside the scenario's timeline `[0, duration]`.
    #[error("time {t_s} s is outside the scenario timeline 0..{duration_s} s")]
    TimeOutOfRange {
        /// Requested time, s.
        t_s: f64,
        /// Scenario duration, s.
        duration_s: f64,
    },
    /// A configuration value the channel cannot use (field named).
    #[error("field `{field}`: {message}")]
    Config {
        /// Dotted field name, e.g. `channel.polarization`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The path file could not be read.
    #[error("path file {file}: cannot read: {source}")]
    PathFileIo {
        /// Path as given.
        file: String,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The path file is not valid (JSON syntax, schema or content).
    #[error("path file {file}: {message}")]
    PathFile {
        /// Path as given.
        file: String,
        /// What is wrong, naming the step / path / field.
        message: String,
    },
}

impl ChannelError {
    /// Shorthand for a [`ChannelError::Config`].
    pub fn config(field: impl Into<String>, message: impl Into<String>) -> Self {
        ChannelError::Config {
            field: field.into(),
            message: message.into(),
        }
    }
}
