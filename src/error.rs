//! Error types. Library code returns these; only `main` turns them into exit codes.

use thiserror::Error;

/// A case value that failed validation, named by its field path (e.g. `wavemaker.period`).
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field}: {message}")]
pub struct FieldError {
    pub field: String,
    pub message: String,
}

/// Why a case could not be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CaseError {
    #[error("malformed JSON at line {line}, column {column}: {message}")]
    Json {
        line: usize,
        column: usize,
        message: String,
    },
    #[error(transparent)]
    Field(#[from] FieldError),
    #[error("--set {expression}: {message}")]
    Set { expression: String, message: String },
    #[error("cannot read case file {path}: {message}")]
    Io { path: String, message: String },
}

impl CaseError {
    /// The field this error is about, where it names one (for `--set`, the key path it set).
    pub fn field(&self) -> Option<&str> {
        match self {
            CaseError::Field(f) => Some(&f.field),
            CaseError::Set { expression, .. } => expression
                .split_once('=')
                .map(|(path, _)| path.trim())
                .filter(|path| !path.is_empty()),
            _ => None,
        }
    }
}
