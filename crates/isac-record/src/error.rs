//! The recorder's typed error.

use std::path::Path;
use thiserror::Error;

/// What can go wrong reading or writing a run file.
#[derive(Debug, Error)]
pub enum RecordError {
    /// The file could not be read or written.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A line or row does not parse.
    #[error("{file}: line {line}: {message}")]
    Malformed {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// What is wrong, naming the field.
        message: String,
    },
    /// The run directory holds the marker of a run that did not finish.
    #[error(
        "{dir}: this run did not finish (it holds an `{marker}` marker: the run was \
         interrupted or failed); rerun it, or remove the directory"
    )]
    Incomplete {
        /// The run directory.
        dir: String,
        /// The marker's file name.
        marker: &'static str,
    },
    /// An output directory that cannot be used.
    #[error("{dir}: {message}")]
    Dest {
        /// The directory.
        dir: String,
        /// Why.
        message: String,
    },
    /// Another writer holds the run directory.
    #[error("{dir}: another isac process ({holder}) is writing this run directory; wait for it, or choose another --out")]
    Locked {
        /// The destination directory.
        dir: String,
        /// Who holds it (`pid N`).
        holder: String,
    },
}

impl RecordError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> RecordError {
        RecordError::Io {
            file: path.display().to_string(),
            source,
        }
    }

    pub(crate) fn malformed(file: &str, line: usize, message: impl Into<String>) -> RecordError {
        RecordError::Malformed {
            file: file.to_string(),
            line,
            message: message.into(),
        }
    }
}
