//! Running `mocapd run` as a process in the integration tests: scratch
//! folders, spawning, signals, reading its JSON lines and its log.
#![allow(dead_code)] // each test crate uses its own part of it

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A scratch folder for one test (`suite` names the test file).
pub fn dir(suite: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mocapd-{suite}-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub fn spawn(cfg: &Path) -> Child {
    spawn_with(cfg, Stdio::null())
}

/// `spawn` with `stdin` for the daemon's standard input (a `y4m:-` feed).
pub fn spawn_with(cfg: &Path, stdin: Stdio) -> Child {
    Command::new(env!("CARGO_BIN_EXE_mocapd"))
        .args(["run", "--config", &cfg.display().to_string()])
        .stdin(stdin)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("mocapd runs")
}

pub fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{sig}"), &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -{sig}");
}

pub fn lines(p: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(p).unwrap_or_default();
    assert!(text.is_empty() || text.ends_with('\n'), "last line cut");
    text.lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

pub fn wait_lines(p: &Path, n: usize) {
    let start = Instant::now();
    while std::fs::read_to_string(p).map_or(0, |t| t.lines().count()) < n {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no {n} lines in {}",
            p.display()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

pub fn stderr_of(mut child: Child) -> String {
    let mut s = String::new();
    child.stderr.take().unwrap().read_to_string(&mut s).unwrap();
    s
}
