//! `wavetank check CASE`: validate a case and print the numbers to know before a long run.

use std::path::Path;

use crate::check::{CaseSummary, Resources};
use crate::cli::CheckArgs;

use super::{bad_case, load, Ended, Refused};

/// Print the case summary and the resource estimates, and warn when `run` would refuse it.
/// `check` builds the case to time it, so it refuses one that would not fit in memory unless
/// `--force`.
pub fn check(args: &CheckArgs) -> Result<Ended, Refused> {
    let case = load(&args.case)?;
    let res = Resources::estimate(&case);
    if let Some(why) = res.refusal(None).filter(|_| !args.force) {
        return Err(Refused::BadInput(format!(
            "{}: the case {why}; {} (use --force to try anyway)",
            args.case.case.display(),
            res.render()
        )));
    }
    let summary = CaseSummary::of(&case).map_err(|e| bad_case(&args.case.case, e))?;
    print!("{}", summary.render(&case));
    println!("  {}", res.render());
    // The disk `run` would write to by default, or the current one before `runs/` exists.
    let dir = Path::new("runs");
    let dir = if dir.is_dir() { dir } else { Path::new(".") };
    if let Some(why) = res.refusal(Some(dir)) {
        println!("  warning: `run` would refuse this case: it {why}");
    }
    Ok(Ended::Ok)
}
