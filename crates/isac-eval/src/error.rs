use thiserror::Error;

/// Input the evaluation cannot score, always naming the field at fault.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EvalError {
    /// A configuration value is out of its domain.
    #[error("eval config field `{field}`: {message}")]
    Config {
        /// Dotted name of the field, e.g. `gospa.c_m`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A record carries a value that cannot be scored (NaN time, infinite position, ...).
    #[error("{record}: field `{field}`: {message}")]
    Record {
        /// Which record, e.g. `truth[12]` or `tracks[3]`.
        record: String,
        /// The field at fault.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// Two records claim the same slot (same target or track at the same time).
    #[error("{record}: duplicate: {message}")]
    Duplicate {
        /// Which record, e.g. `tracks[7]`.
        record: String,
        /// What collides.
        message: String,
    },
    /// Campaign input that cannot be combined.
    #[error("campaign: {0}")]
    Campaign(String),
}

/// Shorthand for a `Record` error.
pub(crate) fn record_err(record: String, field: &str, message: impl Into<String>) -> EvalError {
    EvalError::Record {
        record,
        field: field.to_string(),
        message: message.into(),
    }
}
