//! Build script: the git revision of the source tree, for the `revision` key of the log's `run`
//! record (DESIGN.md §3), so a log says which code wrote it.
//!
//! `WAVETANK_REVISION` is `git rev-parse --short HEAD`, with `-dirty` when `git status` lists
//! anything (uncommitted or untracked files; ignored ones such as `target/` and `runs/` do not
//! count), and `unknown` when the crate is not the top of a git work tree or git is missing.

use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    let root = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let revision = revision(&root).unwrap_or_else(|| "unknown".to_string());
    println!("cargo:rustc-env=WAVETANK_REVISION={revision}");
    println!("cargo:rerun-if-changed=build.rs");
    // Without .git there is nothing to watch: cargo's default (rerun when any file of the
    // package changes) is then too eager but harmless. In git, rerun on a commit, a checkout
    // or a staged change (HEAD, the branch's ref, the index) and on any change to the files
    // that make a tree dirty.
    for watched in watched_paths(&root) {
        println!("cargo:rerun-if-changed={}", watched.display());
    }
}

/// Output of `git ARGS` run in `root`, trimmed; `None` if git is missing or fails.
fn git(root: &Path, args: &[&str]) -> Option<String> {
    // --no-optional-locks: `git status` must not rewrite the index, or the index would look
    // changed after every build and rerun this script every time.
    let out = Command::new("git")
        .arg("--no-optional-locks")
        .args(args)
        .current_dir(root)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// Whether `root` is the top of its own git work tree, not a folder inside some other
/// repository (a vendored or unpacked copy of the crate).
fn is_repo_root(root: &Path) -> bool {
    let Some(top) = git(root, &["rev-parse", "--show-toplevel"]) else {
        return false;
    };
    let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    same(Path::new(&top), root)
}

fn revision(root: &Path) -> Option<String> {
    if !is_repo_root(root) {
        return None;
    }
    let hash = git(root, &["rev-parse", "--short", "HEAD"])?;
    let status = git(root, &["status", "--porcelain"])?;
    Some(if status.is_empty() {
        hash
    } else {
        format!("{hash}-dirty")
    })
}

/// The files whose change can change the revision. In a linked worktree `.git` is a file
/// pointing elsewhere, so git itself says where HEAD, the index and the refs are.
fn watched_paths(root: &Path) -> Vec<PathBuf> {
    if !is_repo_root(root) {
        return Vec::new();
    }
    let mut git_paths = vec![
        "HEAD".to_string(),
        "index".to_string(),
        "packed-refs".to_string(),
    ];
    if let Some(branch) = git(root, &["symbolic-ref", "-q", "HEAD"]) {
        git_paths.push(branch);
    }
    let mut paths: Vec<PathBuf> = git_paths
        .iter()
        .filter_map(|p| {
            git(
                root,
                &["rev-parse", "--path-format=absolute", "--git-path", p],
            )
        })
        .map(PathBuf::from)
        .collect();
    // What the dirty flag looks at: every file git does not ignore. Each top-level entry but
    // .git and the ignored ones (target/, runs/) is watched, a folder with all it holds.
    let entries: Vec<String> = std::fs::read_dir(root)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|name| name != ".git")
        .collect();
    let mut args = vec!["check-ignore", "--"];
    args.extend(entries.iter().map(String::as_str));
    // check-ignore lists the ignored ones and fails when there are none.
    let ignored = git(root, &args).unwrap_or_default();
    let ignored: Vec<&str> = ignored.lines().collect();
    paths.extend(
        entries
            .iter()
            .filter(|name| !ignored.contains(&name.as_str()))
            .map(|name| root.join(name)),
    );
    // A path that does not exist would make cargo rerun the script on every build.
    paths.retain(|p| p.exists());
    paths
}
