//! The analyzer's error type. Library code returns these; only `main` turns them into exit
//! codes (2 for every variant here: the input could not be used).

use thiserror::Error;

/// Why a log (or a command line) could not be used.
#[derive(Debug, Error)]
pub enum Error {
    #[error("cannot read {path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// An output file or directory that cannot be written (`export`).
    #[error("cannot write {path}: {reason}")]
    Write {
        path: String,
        reason: std::io::Error,
    },
    #[error("{path} is empty (0 bytes): not an MCAP log")]
    Empty { path: String },
    #[error("{path} is not an MCAP file (it does not start with the MCAP magic bytes)")]
    NotMcap { path: String },
    #[error("{path} is corrupt: {detail}")]
    Corrupt { path: String, detail: String },
    #[error("{path} is truncated: {detail}")]
    Truncated { path: String, detail: String },
    #[error("{path}: {detail}")]
    Undecodable { path: String, detail: String },
    #[error("{0}")]
    BadArgument(String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
