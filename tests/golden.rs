//! The golden log: `tests/golden/golden.json` re-run and diffed against the committed
//! `tests/golden/golden.mcap` with `wavetank-analyze diff`, so any change in results fails CI
//! unless the log is re-blessed on purpose:
//!
//! ```sh
//! WAVETANK_BLESS=1 cargo test --release --test golden
//! ```
//!
//! The case is ~270 steps, short enough that rounding differences (a compiler or libm update,
//! ~1e-15 per operation) stay far below the tolerance, while a 1e-5 relative change of one
//! physics constant (gravity) is caught (tested below).

use std::path::{Path, PathBuf};
use std::process::Command;

/// |a − b| ≤ ATOL + RTOL · max(|a|, |b|) on every numeric field.
const RTOL: &str = "1e-7";
const ATOL: &str = "1e-10";

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn analyzer() -> PathBuf {
    let exe = Path::new(env!("CARGO_BIN_EXE_wavetank"));
    let a = exe.with_file_name(format!("wavetank-analyze{}", std::env::consts::EXE_SUFFIX));
    assert!(
        a.exists(),
        "{} is not built: run the tests with --workspace",
        a.display()
    );
    a
}

fn run_golden(out: &Path, extra: &[&str]) {
    let status = Command::new(env!("CARGO_BIN_EXE_wavetank"))
        .arg("run")
        .arg(golden_dir().join("golden.json"))
        .arg("--out")
        .arg(out)
        .args(["--force", "--quiet"])
        .args(extra)
        .status()
        .unwrap();
    assert!(status.success(), "wavetank run failed: {status}");
}

fn diff(a: &Path, b: &Path) -> (i32, String) {
    let o = Command::new(analyzer())
        .arg("diff")
        .arg(a)
        .arg(b)
        .args(["--rtol", RTOL, "--atol", ATOL])
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
    )
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wavetank-golden-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn golden_log_is_reproduced() {
    let fresh = scratch("fresh.mcap");
    run_golden(&fresh, &[]);
    let golden = golden_dir().join("golden.mcap");
    if std::env::var_os("WAVETANK_BLESS").is_some() {
        std::fs::copy(&fresh, &golden).unwrap();
        eprintln!("re-blessed {}", golden.display());
        return;
    }
    let (code, out) = diff(&golden, &fresh);
    assert_eq!(
        code, 0,
        "the results changed against the golden log:\n{out}"
    );
}

#[test]
fn golden_diff_catches_a_small_change_of_one_constant() {
    let fresh = scratch("gravity.mcap");
    run_golden(&fresh, &["--set", "physics.gravity=9.8101"]);
    let (code, out) = diff(&golden_dir().join("golden.mcap"), &fresh);
    assert_eq!(code, 1, "a 1e-5 change of gravity went unnoticed:\n{out}");
}
