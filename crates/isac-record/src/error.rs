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
    /// A field of a JSON file is missing or of the wrong type.
    #[error("{file}: field `{field}`: {message}")]
    Field {
        /// The file.
        file: String,
        /// The field at fault.
        field: String,
        /// What is wrong.
        message: String,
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
    /// The output names something that is not a directory.
    #[error(
        "{dir}: exists and is not a directory; the output must name a directory (new or a run's)"
    )]
    NotADirectory {
        /// The path given.
        dir: String,
    },
    /// The output directory holds files and replacing it was not asked for.
    #[error("{dir}: exists and is not empty (an earlier run?); ask to replace it, or choose another output directory")]
    NotEmpty {
        /// The directory.
        dir: String,
    },
    /// Replacing was asked for a directory that is not a run's.
    #[error("{dir}: only run directories (with manifest.json or summary.json) are replaced; this one holds other files")]
    NotARun {
        /// The directory.
        dir: String,
    },
    /// The output is a mount point, which the commit's rename cannot replace.
    #[error("{dir}: is a mount point: a finished run is renamed onto its directory, which a mount point refuses; choose a directory inside it")]
    MountPoint {
        /// The directory.
        dir: String,
    },
    /// The file system has less free space than the run projects.
    #[error("{dir}: has {free_mb} MB free and the run projects {needed_mb} MB of output; free space or choose another output directory")]
    NoSpace {
        /// The directory.
        dir: String,
        /// Free space, MB.
        free_mb: u64,
        /// Projected output, MB.
        needed_mb: u64,
    },
    /// Another writer holds the run directory.
    #[error("{dir}: another isac process ({holder}) is writing this run directory; wait for it, or choose another output directory")]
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

/// An output directory that cannot be used, and why.
pub(crate) fn dest_err(dir: &std::path::Path, message: impl Into<String>) -> RecordError {
    RecordError::Dest {
        dir: dir.display().to_string(),
        message: message.into(),
    }
}
