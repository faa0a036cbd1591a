//! The daemon's log: `[log] level` and `format`, `-v` and `RUST_LOG` over
//! them, JSON lines, and the journald form (no timestamps, a syslog
//! priority prefix) when `JOURNAL_STREAM` says stderr is the journal.

use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::daemon;

const CLIP: &str = "target/clips/carphone_pristine.y4m";

/// `mocapd run` on the carphone clip with `log` as its `[log]` table.
fn run(name: &str, log: &str, args: &[&str], env: &[(&str, &str)]) -> (Output, String) {
    let d = daemon::dir("logging", name);
    let (cfg, clip) = (d.join("run.toml"), d.join("clip.y4m"));
    // The first 20 frames of the clip: enough for an entry and a stats line.
    let bytes = std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join(CLIP))
        .expect("the clip (run scripts/setup.sh)");
    let header = bytes.iter().position(|&b| b == b'\n').unwrap() + 1;
    std::fs::write(&clip, &bytes[..header + 20 * (6 + 176 * 144 * 3 / 2)]).unwrap();
    std::fs::write(
        &cfg,
        format!(
            "[camera]\nwidth = 176\nheight = 144\nhfov_deg = 55.0\n\
             [source]\nuri = \"y4m:{}\"\npace = \"fast\"\n\
             [pipeline]\nstats_interval_s = 0.2\n\
             [sinks.jsonl]\npath = \"{}\"\n[log]\n{log}\n",
            clip.display(),
            d.join("poses.jsonl").display()
        ),
    )
    .unwrap();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_mocapd"));
    cmd.args(args)
        .args(["run", "--config", &cfg.display().to_string()])
        .env_remove("RUST_LOG")
        .env_remove("JOURNAL_STREAM");
    for (k, v) in env {
        cmd.env(k, v);
    }
    let o = cmd.output().expect("mocapd runs");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    (o, err)
}

#[test]
fn json_lines_carry_level_target_and_fields() {
    let (_, err) = run("json", "format = \"json\"", &[], &[]);
    let lines: Vec<serde_json::Value> = err
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect();
    assert!(lines.len() >= 3, "{err}");
    for l in &lines {
        assert!(
            l["timestamp"].as_str().is_some_and(|t| t.ends_with('Z')),
            "{l}"
        );
        assert!(
            l["target"]
                .as_str()
                .is_some_and(|t| t.starts_with("mocapd")),
            "{l}"
        );
        assert!(l["fields"]["message"].is_string(), "{l}");
    }
    let entered = lines
        .iter()
        .find(|l| l["fields"]["message"] == "person entered")
        .unwrap_or_else(|| panic!("{err}"));
    assert_eq!(
        (&entered["level"], &entered["fields"]["id"]),
        (&"INFO".into(), &1.into())
    );
    assert!(lines.iter().any(|l| l["fields"]["message"]
        .as_str()
        .unwrap()
        .starts_with("stats: in")));
}

#[test]
fn the_level_comes_from_the_config_and_v_and_rust_log_override_it() {
    let (_, quiet) = run("warn", "level = \"warn\"", &[], &[]);
    assert!(!quiet.contains(" INFO "), "{quiet}");
    let (_, loud) = run("warn-v", "level = \"warn\"", &["-v"], &[]);
    assert!(
        loud.contains(" INFO "),
        "-v is debug, INFO included: {loud}"
    );
    let (_, env) = run(
        "warn-env",
        "level = \"warn\"",
        &["-v"],
        &[("RUST_LOG", "error")],
    );
    assert!(!env.contains(" INFO ") && !env.contains(" DEBUG "), "{env}");
    // A filter per module: only the worker's events.
    let (_, one) = run(
        "directive",
        "level = \"warn,mocapd::pipeline::worker=info\"",
        &[],
        &[],
    );
    assert!(
        one.contains("person entered") && !one.contains("stats: in"),
        "{one}"
    );
}

#[test]
fn under_journald_lines_have_a_priority_and_no_timestamp() {
    let (_, err) = run("journal", "", &[], &[("JOURNAL_STREAM", "8:4242")]);
    let first = err.lines().next().unwrap_or_else(|| panic!("{err}"));
    assert!(
        first.starts_with("<6> INFO mocapd::pipeline: mocapd running"),
        "{first}"
    );
    for l in err.lines() {
        let p = &l[..3];
        assert!(["<3>", "<4>", "<6>", "<7>"].contains(&p), "{l}");
        assert!(!l[3..].trim_start().starts_with("20"), "no timestamp: {l}");
    }
}

#[test]
fn a_bad_level_is_a_config_error_naming_the_key() {
    let d = daemon::dir("logging", "bad");
    let cfg = d.join("bad.toml");
    // check-config of a camera plus `log`: exit 78 and its stderr.
    let check = |log: &str| {
        let text = format!("[camera]\nwidth = 176\nheight = 144\nhfov_deg = 55.0\n[log]\n{log}");
        std::fs::write(&cfg, text).unwrap();
        let o = common::run_mocapd(&["check-config", &cfg.display().to_string()], b"", None);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(78), "{err}");
        err
    };
    let err = check("level = \"loud\"\nformat = \"xml\"\n");
    assert!(err.contains("log.format") || err.contains("xml"), "{err}");
    let err = check("level = \"loud\"\n");
    assert!(err.contains("log.level = \"loud\""), "{err}");
}

#[test]
fn a_reload_applies_a_new_log_level() {
    let d = daemon::dir("logging", "reload");
    let (cfg, out) = (d.join("run.toml"), d.join("poses.jsonl"));
    let clip = Path::new(env!("CARGO_MANIFEST_DIR")).join(CLIP);
    let text = |level: &str| {
        format!(
            "[camera]\nwidth = 176\nheight = 144\nhfov_deg = 55.0\n\
             [source]\nuri = \"y4m:{}\"\nloop = true\n\
             [pipeline]\nstats_interval_s = 0.2\n\
             [sinks.jsonl]\npath = \"{}\"\n[log]\nlevel = \"{level}\"\n",
            clip.display(),
            out.display()
        )
    };
    std::fs::write(&cfg, text("warn")).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_mocapd"))
        .args(["run", "--config", &cfg.display().to_string()])
        .env_remove("RUST_LOG")
        .env_remove("JOURNAL_STREAM")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("mocapd runs");
    daemon::wait_lines(&out, 10);
    std::fs::write(&cfg, text("info")).unwrap();
    daemon::signal(&child, "HUP");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let n = daemon::lines(&out).len();
    daemon::wait_lines(&out, n + 10);
    daemon::signal(&child, "TERM");
    assert!(child.wait().unwrap().success());
    let err = daemon::stderr_of(child);
    // At warn nothing of the start was logged; after the reload, info is.
    assert!(!err.contains("mocapd running"), "{err}");
    let changed = err.find("log level changed").expect(&err);
    assert!(err[changed..].contains("config reloaded"), "{err}");
    assert!(err[changed..].contains("stats: in"), "{err}");
}
