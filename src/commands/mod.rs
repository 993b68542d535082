//! The bodies of the `wavetank` commands, one module each. They print what the user asks for
//! and return how the command ended; `main` turns that into the exit code.

mod bench;
mod check;
pub mod resume;
mod run;
mod sweep;

use std::path::Path;

use crate::case::Case;
use crate::cli::CaseArgs;

pub use bench::{bench, BenchResult};
pub use check::check;
pub use resume::resume;
pub use run::run;
pub use sweep::sweep;

/// How a command that was not refused ended. Everything it had to say has been printed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    Ok,
    /// The run stopped on an error (an instability, a write error); its log is finished and
    /// its path printed.
    RunFailed,
    /// The run was stopped by this signal number; its log is finished.
    Interrupted(i32),
}

/// Why a command did not do its work; the message follows `error: ` on stderr.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Refused {
    /// Bad input, refused before anything ran or was written: a case, an option, an output
    /// path, or a case too big for the machine.
    #[error("{0}")]
    BadInput(String),
    /// The machine would not let the run start safely.
    #[error("{0}")]
    CannotStart(String),
}

/// The case file with its command-line overrides applied, or why not (the message names the
/// file, then the field).
fn load(args: &CaseArgs) -> Result<Case, Refused> {
    let text = std::fs::read_to_string(&args.case).map_err(|e| {
        bad_case(
            &args.case,
            crate::error::CaseError::Io {
                path: args.case.display().to_string(),
                message: e.to_string(),
            },
        )
    })?;
    Case::from_json_with_sets(&text, &args.sets()).map_err(|e| bad_case(&args.case, e))
}

pub(super) fn bad_case(path: &Path, e: crate::error::CaseError) -> Refused {
    Refused::BadInput(format!("{}: {e}", path.display()))
}
