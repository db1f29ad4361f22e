//! The runtime's typed error.

use thiserror::Error;

/// What can go wrong behind a runtime seam.
#[derive(Debug, Error)]
pub enum RuntimeError {
    /// A file or socket operation failed.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A peer or a recording sent something that does not decode.
    #[error("malformed input from {from}: {message}")]
    Malformed {
        /// Who sent it (a file and line, a peer address).
        from: String,
        /// What is wrong, naming the field or byte.
        message: String,
    },
    /// The other end of a link went away and the data could not be delivered.
    #[error("{what} disconnected")]
    Disconnected {
        /// Which link.
        what: String,
    },
    /// A blocking call was made from inside the async runtime, where it
    /// would stall a worker (tokio panics on a nested `block_on`).
    #[error(
        "{what}: a blocking call made from inside the async runtime (call it from a plain thread)"
    )]
    InsideRuntime {
        /// The call.
        what: String,
    },
    /// A stage failed while processing (its own error, as text).
    #[error("{stage}: {message}")]
    Stage {
        /// Which stage.
        stage: String,
        /// Its error.
        message: String,
    },
}

impl RuntimeError {
    /// An I/O error with what was being done.
    pub fn io(context: impl Into<String>, source: std::io::Error) -> RuntimeError {
        RuntimeError::Io {
            context: context.into(),
            source,
        }
    }

    /// A stage's own error, as text.
    pub fn stage(stage: impl Into<String>, e: impl std::fmt::Display) -> RuntimeError {
        RuntimeError::Stage {
            stage: stage.into(),
            message: e.to_string(),
        }
    }
}
