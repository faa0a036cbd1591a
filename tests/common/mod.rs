//! Shared by the integration tests: running the `mocapd` binary.

pub mod broker;
pub mod crowd;
pub mod daemon;

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};

/// Runs the binary with `args`, `stdin` as its standard input, in `dir`
/// (the test's working directory when None), and collects its output.
#[allow(dead_code)] // not every test crate runs it this way
pub fn run_mocapd(args: &[&str], stdin: &[u8], dir: Option<&Path>) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_mocapd"));
    if let Some(d) = dir {
        cmd.current_dir(d);
    }
    let mut child = cmd
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the mocapd binary runs");
    // A binary that exits early (bad input) may close stdin: not an error here.
    let _ = child.stdin.take().expect("piped stdin").write_all(stdin);
    child.wait_with_output().expect("mocapd finishes")
}

/// The project's `.venv/bin/python`, checked to import `module` (a real
/// peer that scripts/setup.sh installs).
#[allow(dead_code)] // not every test crate runs a Python peer
pub fn venv_python(module: &str) -> std::path::PathBuf {
    let py = Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python");
    let ok = Command::new(&py)
        .args(["-c", &format!("import {module}")])
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        ok,
        "{} cannot import {module}: run `bash scripts/setup.sh`",
        py.display()
    );
    py
}
