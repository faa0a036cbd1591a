//! The CAN sink end to end: `mocapd run` on the carphone clip writing a
//! candump -L log (classic, then FD) next to the jsonl poses, decoded by the
//! real peer (`tests/peers/can_decode.py`: cantools and the repo's DBC, no
//! mocapd code) and compared with those poses; an absent interface; and the
//! config errors a user meets first.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

const CLIP: &str = "target/clips/carphone_pristine.y4m";
const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mocapd-can-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `.venv/bin/python`, with cantools importable (else: run setup.sh).
fn python() -> PathBuf {
    common::venv_python("cantools")
}

/// The carphone clip, fast, poses to `poses`, plus `[sinks.can]` `can`.
fn config(poses: &Path, can: &str) -> String {
    format!(
        "[camera]\nwidth = 176\nheight = 144\nhfov_deg = 55.0\n\
         [source]\nuri = \"y4m:{CLIP}\"\npace = \"fast\"\n\
         [pipeline]\nstats_interval_s = 0.5\n\
         [sinks.jsonl]\npath = \"{}\"\n\
         [sinks.can]\n{can}\n",
        poses.display()
    )
}

fn run(cfg: &Path) -> (bool, String) {
    let o = common::run_mocapd(&["run", "--config", &cfg.display().to_string()], b"", None);
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The count before `what` in the can sink's part of the final stats line.
fn can_stat(err: &str, what: &str) -> u64 {
    let last = err
        .lines()
        .rev()
        .find(|l| l.contains("stats: in"))
        .expect(err);
    let can = &last[last
        .find(" can ")
        .unwrap_or_else(|| panic!("can sink in {last}"))..];
    let Some(at) = can.find(what) else { return 0 };
    can[..at]
        .split_whitespace()
        .last()
        .unwrap()
        .parse()
        .unwrap()
}

/// Runs the peer; its JSON summary.
fn decode(dbc: &str, log: &Path, poses: &Path) -> serde_json::Value {
    let o = Command::new(python())
        .arg(Path::new(ROOT).join("tests/peers/can_decode.py"))
        .arg(Path::new(ROOT).join(dbc))
        .args([log, poses])
        .output()
        .expect("the peer runs");
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("{e}: {out}"))
}

fn json_lines(p: &Path) -> usize {
    std::fs::read_to_string(p).unwrap().lines().count()
}

#[test]
fn dbc_files_load_in_cantools_strict_without_warnings() {
    for f in ["can/mocapd.dbc", "can/mocapd_fd.dbc"] {
        let code = format!(
            "import cantools; db = cantools.database.load_file({f:?}, strict=True); \
             s = db.get_message_by_name('Status'); \
             assert s.frame_id == 0x300 and s.get_signal_by_name('PersonCount'), s; \
             print(len(db.messages))"
        );
        let o = Command::new(python())
            .current_dir(ROOT)
            .args(["-W", "error", "-c", &code])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success() && err.is_empty(), "{f}: {err}");
        assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "33", "{f}");
    }
}

#[test]
fn classic_log_decodes_with_cantools_to_the_jsonl_poses() {
    let d = dir("classic");
    let (cfg, poses, log) = (d.join("run.toml"), d.join("poses.jsonl"), d.join("can.log"));
    // 10 Hz of 30 fps: every third frame; 1 Mbit/s so 8 persons at 10 Hz fit.
    let can = format!(
        "log = \"{}\"\ninterface = \"can0\"\nmax_hz = 10\nbitrate = 1000000",
        log.display()
    );
    std::fs::write(&cfg, config(&poses, &can)).unwrap();
    let (ok, err) = run(&cfg);
    assert!(!ok && err.contains("not both"), "interface and log: {err}");

    let can = format!(
        "log = \"{}\"\nmax_hz = 10\nbitrate = 1000000",
        log.display()
    );
    std::fs::write(&cfg, config(&poses, &can)).unwrap();
    let (ok, err) = run(&cfg);
    assert!(ok, "{err}");
    assert_eq!(json_lines(&poses), 120);
    let text = std::fs::read_to_string(&log).unwrap();
    let first = text.lines().next().unwrap();
    assert!(
        first.starts_with('(') && first.contains(") mocapd 300#") && !text.contains("##"),
        "{first}"
    );
    let s = decode("can/mocapd.dbc", &log, &poses);
    let frames: Vec<u64> = s["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_u64().unwrap())
        .collect();
    let (written, limited) = (can_stat(&err, "written"), can_stat(&err, "rate-limited"));
    assert_eq!(frames.len() as u64, written, "{s}");
    if can_stat(&err, "dropped") == 0 {
        assert_eq!(frames, (0..120).step_by(3).collect::<Vec<u64>>(), "{s}");
        assert_eq!((written, limited), (40, 80), "{err}");
    }
    assert!(s["persons"].as_u64().unwrap() >= 37, "{s}");
    assert!(s["max_err_mm"].as_f64().unwrap() <= 1.0, "{s}");
    let states = s["states"].as_array().unwrap();
    assert_eq!(states.first().unwrap(), "Starting", "{s}");
    assert_eq!(states.last().unwrap(), "Stopping", "{s}");
    assert!(states[1..states.len() - 1]
        .iter()
        .all(|x| x == "Running" || x == "Degraded"));
}

#[test]
fn fd_log_decodes_with_cantools_to_the_jsonl_poses() {
    let d = dir("fd");
    let (cfg, poses, log) = (d.join("run.toml"), d.join("poses.jsonl"), d.join("can.log"));
    let can = format!("log = \"{}\"\nfd = true\nmax_hz = 30", log.display());
    std::fs::write(&cfg, config(&poses, &can)).unwrap();
    let (ok, err) = run(&cfg);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(&log).unwrap();
    let joints = text
        .lines()
        .find(|l| l.contains(" 320##"))
        .expect("an FD joints frame");
    // The flags nibble (bit-rate switch) and 64 bytes of data.
    let data = joints.split("##").nth(1).unwrap();
    assert_eq!((&data[..1], data.len()), ("1", 1 + 128), "{joints}");
    let s = decode("can/mocapd_fd.dbc", &log, &poses);
    assert_eq!(s["is_fd"], true);
    let n = s["frames"].as_array().unwrap().len() as u64;
    assert_eq!(n, can_stat(&err, "written"), "{s}");
    if can_stat(&err, "dropped") == 0 {
        assert_eq!(n, 120, "30 Hz of a 30 fps clip is every frame: {s}");
    }
    assert!(s["persons"].as_u64().unwrap() >= 110, "{s}");
    assert!(s["max_err_mm"].as_f64().unwrap() <= 1.0, "{s}");
}

#[test]
fn absent_interface_is_logged_once_and_the_other_sinks_run() {
    let d = dir("can9");
    let (cfg, poses) = (d.join("run.toml"), d.join("poses.jsonl"));
    std::fs::write(&cfg, config(&poses, "interface = \"can9\"")).unwrap();
    let (ok, err) = run(&cfg);
    assert!(ok, "exit 0 at the end of the clip: {err}");
    assert_eq!(json_lines(&poses), 120, "the jsonl sink is complete");
    let said: Vec<&str> = err
        .lines()
        .filter(|l| l.contains("sinks.can.interface = \"can9\": cannot open"))
        .collect();
    assert_eq!(said.len(), 1, "one clear line: {err}");
    assert!(said[0].contains("retrying"), "{}", said[0]);
    assert_eq!(can_stat(&err, "written"), 0, "{err}");
    assert!(can_stat(&err, "undelivered") > 0, "{err}");
}

#[test]
fn config_errors_name_the_key() {
    let d = dir("errors");
    let (cfg, poses) = (d.join("run.toml"), d.join("poses.jsonl"));
    // 8 persons at 10 Hz on 500 kbit/s is 39 % of the bus, over the 30 % budget.
    std::fs::write(&cfg, config(&poses, "log = \"x.log\"\nmax_hz = 10")).unwrap();
    let o = common::run_mocapd(&["check-config", &cfg.display().to_string()], b"", None);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(78), "{err}");
    assert!(
        err.contains("exceeds sinks.can.bus_budget = 0.3") && err.contains("sinks.can.max_hz = 10"),
        "{err}"
    );
    let bad = d.join("no/such/dir/can.log");
    std::fs::write(
        &cfg,
        config(&poses, &format!("log = \"{}\"", bad.display())),
    )
    .unwrap();
    let (ok, err) = run(&cfg);
    assert!(!ok, "{err}");
    let line = err
        .lines()
        .find(|l| l.contains("sinks.can.log"))
        .unwrap_or_else(|| panic!("sinks.can.log named in: {err}"));
    assert!(line.contains(&bad.display().to_string()), "{line}");
}

#[test]
fn a_sink_failing_mid_run_stops_alone_and_the_can_log_stays_complete() {
    let d = dir("full");
    let (cfg, log) = (d.join("run.toml"), d.join("can.log"));
    // /dev/full opens fine and fails the first write: a disk filling up.
    let can = format!("log = \"{}\"\nfd = true\nmax_hz = 30", log.display());
    std::fs::write(&cfg, config(Path::new("/dev/full"), &can)).unwrap();
    let (ok, err) = run(&cfg);
    assert!(
        ok,
        "the CAN sink still runs, so the clip plays to its end: {err}"
    );
    let failed: Vec<&str> = err.lines().filter(|l| l.contains("sink jsonl")).collect();
    assert_eq!(failed.len(), 1, "one line for the failure: {err}");
    assert!(
        failed[0].contains("ERROR")
            && failed[0].contains("/dev/full")
            && failed[0].contains("this sink is stopped, the 1 other(s) keep running"),
        "{err}"
    );
    let n = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .filter(|l| l.contains(" 300##"))
        .count() as u64;
    let written = can_stat(&err, "written");
    assert!(
        n > written,
        "a Status frame per cycle, Stopping too: {n}, {err}"
    );
    if can_stat(&err, "dropped") == 0 {
        assert_eq!(
            written, 120,
            "every frame of the clip reached the CAN log: {err}"
        );
    }
    let last = err.lines().rev().find(|l| l.contains("stats: in")).unwrap();
    assert!(
        last.contains("jsonl 0 written 0 dropped 1 errors (stopped)"),
        "{last}"
    );

    // With no other sink left, the daemon stops and says why.
    std::fs::write(
        &cfg,
        config(Path::new("/dev/full"), "").replace("[sinks.can]\n", ""),
    )
    .unwrap();
    let (ok, err) = run(&cfg);
    assert!(!ok, "{err}");
    assert!(
        err.contains("/dev/full") && err.contains("that was the last sink, so the pipeline stops"),
        "{err}"
    );
}
