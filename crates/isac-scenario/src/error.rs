use thiserror::Error;

/// A scenario that cannot be used, always naming the file and the field.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// Path as given.
        file: String,
        /// Underlying error.
        source: std::io::Error,
    },
    /// A scenario argument is neither a file nor an embedded scene.
    #[error("{arg}: no such file, and not an embedded scenario ({embedded}; `isac scenarios` lists them)")]
    NotFound {
        /// The argument as given.
        arg: String,
        /// The embedded names, comma-separated.
        embedded: String,
    },
    /// The file is not TOML at all.
    #[error("{file}: not valid TOML: {message}")]
    Syntax {
        /// Path as given.
        file: String,
        /// Parser message (one line).
        message: String,
    },
    /// A field is unknown, missing, of the wrong type, or has a bad value.
    #[error("{file}: field `{field}`: {message}")]
    Field {
        /// Path as given.
        file: String,
        /// Dotted path of the field, e.g. `targets[1].speed_mps`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A `key=value` override is malformed.
    #[error("override `{arg}`: {message}")]
    Override {
        /// The override as given.
        arg: String,
        /// What is wrong.
        message: String,
    },
    /// A field error that concerns a key an override wrote (the field came
    /// from `arg`, not from the file).
    #[error("{inner} (from override {arg})")]
    FromOverride {
        /// The field error.
        inner: Box<ScenarioError>,
        /// The override as given, `key=value`.
        arg: String,
    },
}
