//! mocapd as a systemd service: the unit passes `systemd-analyze verify`
//! and is scored by `systemd-analyze security`, and the daemon speaks the
//! notify protocol (`Type=notify`, `WatchdogSec=`) to a listener on a real
//! datagram socket, as systemd would: READY once frames flow, WATCHDOG only
//! while they do, STATUS, STOPPING. (PID 1 here is not systemd, so the unit
//! itself is not started.)

use std::io::Write;
use std::os::unix::net::UnixDatagram;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::daemon;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const CLIP: &str = "target/clips/carphone_pristine.y4m";

/// The unit with ExecStart on the binary under test (verify checks that
/// the command exists).
fn unit_under_test(d: &Path) -> PathBuf {
    let text = std::fs::read_to_string(Path::new(ROOT).join("systemd/mocapd.service")).unwrap();
    assert!(text.contains("ExecStart=/usr/bin/mocapd run"), "{text}");
    let p = d.join("mocapd.service");
    std::fs::write(
        &p,
        text.replace("/usr/bin/mocapd", env!("CARGO_BIN_EXE_mocapd")),
    )
    .unwrap();
    p
}

#[test]
fn the_unit_verifies_and_its_exposure_is_low() {
    let d = daemon::dir("service", "unit");
    let unit = unit_under_test(&d);
    let o = Command::new("systemd-analyze")
        .arg("verify")
        .arg(&unit)
        .output()
        .expect("systemd-analyze is on the machine");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && err.trim().is_empty(), "verify: {err}");

    let o = Command::new("systemd-analyze")
        .args(["security", "--offline=true", "--no-pager"])
        .arg(&unit)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    let line = out
        .lines()
        .find(|l| l.contains("Overall exposure level"))
        .unwrap_or_else(|| panic!("no score: {out}"));
    let score: f64 = line
        .split("mocapd.service: ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    println!("systemd-analyze security: {score} ({line})");
    // 0 is a fully locked-down unit, 10 an unprotected one; under 2 is
    // "OK". The network, the devices and /proc/cpuinfo (ONNX Runtime reads
    // it) are what keep it above 0.
    assert!(score <= 2.0, "exposure {score}: {out}");
}

#[test]
fn the_sysusers_file_creates_the_user_in_a_dry_run() {
    // An empty root: the answer does not depend on this machine's users.
    let root = daemon::dir("service", "sysroot");
    std::fs::create_dir_all(root.join("etc")).unwrap();
    let o = Command::new("systemd-sysusers")
        .arg("--dry-run")
        .arg(format!("--root={}", root.display()))
        .arg(Path::new(ROOT).join("systemd/mocapd.sysusers"))
        .output()
        .expect("systemd-sysusers is on the machine");
    let all = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "{all}");
    assert!(
        all.contains("Creating user 'mocapd'") && all.contains("Would write /etc/passwd"),
        "the user would be created: {all}"
    );
    assert!(!all.contains("ignoring"), "{all}");
}

/// A Y4M header and frames of the carphone clip.
fn clip() -> (Vec<u8>, Vec<Vec<u8>>) {
    let bytes = std::fs::read(Path::new(ROOT).join(CLIP)).expect("run scripts/setup.sh");
    let split = bytes.iter().position(|&b| b == b'\n').unwrap() + 1;
    let frame_len = 6 + 176 * 144 * 3 / 2;
    let frames = bytes[split..]
        .chunks(frame_len)
        .map(<[u8]>::to_vec)
        .collect();
    (bytes[..split].to_vec(), frames)
}

/// Messages received on `sock` within `wait`.
fn receive(sock: &UnixDatagram, wait: Duration) -> Vec<String> {
    let end = Instant::now() + wait;
    let mut got = Vec::new();
    let mut buf = [0u8; 4096];
    while Instant::now() < end {
        if let Ok(n) = sock.recv(&mut buf) {
            got.extend(
                String::from_utf8_lossy(&buf[..n])
                    .lines()
                    .map(str::to_string),
            );
        }
    }
    got
}

#[test]
fn notify_ready_once_frames_flow_watchdog_only_while_they_do() {
    let d = daemon::dir("service", "notify");
    let sock_path = d.join("notify.sock");
    let _ = std::fs::remove_file(&sock_path);
    let sock = UnixDatagram::bind(&sock_path).unwrap();
    sock.set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let (cfg, poses) = (d.join("run.toml"), d.join("poses.jsonl"));
    std::fs::write(
        &cfg,
        format!(
            "[camera]\nwidth = 176\nheight = 144\nhfov_deg = 55.0\n\
             [source]\nuri = \"y4m:-\"\npace = \"fast\"\n\
             [sinks.jsonl]\npath = \"{}\"\n",
            poses.display()
        ),
    )
    .unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_mocapd"))
        .args(["run", "--config", &cfg.display().to_string()])
        .env("NOTIFY_SOCKET", &sock_path)
        .env("WATCHDOG_USEC", "1000000")
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (header, frames) = clip();
    let mut stdin = child.stdin.take().unwrap();
    stdin.write_all(&header).unwrap();

    // Loading the model: no frame yet, so neither READY nor a ping.
    let early = receive(&sock, Duration::from_millis(1500));
    assert!(!early.iter().any(|m| m == "READY=1"), "{early:?}");
    assert!(!early.iter().any(|m| m == "WATCHDOG=1"), "{early:?}");

    // Frames flow (about 10 a second): READY, pings every half period, STATUS.
    let feed = |stdin: &mut std::process::ChildStdin, range: std::ops::Range<usize>| {
        for f in &frames[range] {
            stdin.write_all(f).unwrap();
            std::thread::sleep(Duration::from_millis(100));
        }
    };
    feed(&mut stdin, 0..30);
    // A loaded machine may still be working through the pipe.
    daemon::wait_lines(&poses, 30);
    // What arrived meanwhile waits in the socket's queue.
    let got = receive(&sock, Duration::from_millis(300));
    assert_eq!(
        got.iter().filter(|m| *m == "READY=1").count(),
        1,
        "READY once: {got:?}"
    );
    let pings = got.iter().filter(|m| *m == "WATCHDOG=1").count();
    assert!(
        pings >= 4,
        "pings while frames flow (3 s, every 0.5 s): {got:?}"
    );
    assert!(
        got.iter()
            .any(|m| m.starts_with("STATUS=") && m.contains("frames processed")),
        "{got:?}"
    );

    // Stdin open, no frames: the pipeline makes no progress, no pings
    // (after the one due for the last frames, within half a period).
    let _ = receive(&sock, Duration::from_millis(700));
    let stalled = receive(&sock, Duration::from_millis(2500));
    assert!(
        !stalled.iter().any(|m| m == "WATCHDOG=1"),
        "no ping while stuck: {stalled:?}"
    );
    // Frames again: pings again.
    feed(&mut stdin, 30..50);
    let again = receive(&sock, Duration::from_millis(200));
    assert!(again.iter().any(|m| m == "WATCHDOG=1"), "{again:?}");

    daemon::wait_lines(&poses, 50);
    daemon::signal(&child, "TERM");
    let last = receive(&sock, Duration::from_millis(1000));
    assert!(last.iter().any(|m| m == "STOPPING=1"), "{last:?}");
    drop(stdin);
    let status = child.wait().unwrap();
    let err = daemon::stderr_of(child);
    assert!(status.success(), "{err}");
    assert!(err.contains("systemd watchdog on"), "{err}");
    assert_eq!(daemon::lines(&poses).len(), 50, "{err}");
}
