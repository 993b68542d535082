//! The `run` record names the git revision the solver was built from (DESIGN.md §3), so a log
//! says which code wrote it: a short commit hash, `-dirty` if the tree had uncommitted
//! changes, or `unknown` for a build outside git.

mod common;

use common::{fresh_dir, run_solver, tiny_case, write_case, Log};

/// `unknown`, or at least 7 lowercase hex digits with an optional `-dirty`.
fn is_revision(s: &str) -> bool {
    if s == "unknown" {
        return true;
    }
    let hash = s.strip_suffix("-dirty").unwrap_or(s);
    hash.len() >= 7 && hash.bytes().all(|b| matches!(b, b'0'..=b'9' | b'a'..=b'f'))
}

#[test]
fn the_revision_pattern_rejects_what_git_does_not_print() {
    for ok in ["unknown", "abc1234", "abc1234-dirty", "0123456789abcdef"] {
        assert!(is_revision(ok), "{ok}");
    }
    for bad in [
        "",
        "abc123",
        "ABC1234",
        "abc1234-",
        "abc1234-clean",
        "-dirty",
        "v0.1.0",
    ] {
        assert!(!is_revision(bad), "{bad}");
    }
}

#[test]
fn a_fresh_log_names_the_revision_it_was_built_from() {
    let dir = fresh_dir("run_revision");
    let mut case = tiny_case("revision");
    case["duration"] = 0.05.into();
    let out = dir.join("r.mcap");
    run_solver(&write_case(&dir, &case), &out, Some(1));
    let log = Log::read(&out);
    let runs: Vec<_> = log.metadata.iter().filter(|(n, _)| n == "run").collect();
    assert!(runs.len() >= 2, "run written at start and end");
    for (_, run) in runs {
        let revision = run.get("revision").expect("run metadata has a revision");
        assert!(is_revision(revision), "revision: {revision:?}");
        // The same value build.rs computed for this very build.
        assert_eq!(revision, env!("WAVETANK_REVISION"));
        assert_eq!(run["version"], env!("CARGO_PKG_VERSION"));
    }
}
