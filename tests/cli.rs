//! The `mocapd` binary's contract for bad input: one readable message naming
//! the file, line or key, the sysexits.h exit code, no panic, and nothing of
//! the good frames before the fault lost.

use std::path::PathBuf;
use std::process::Output;

mod common;

const CAMERA: &str =
    "[camera]\nwidth = 640\nheight = 480\nfx = 600.0\nfy = 600.0\ncx = 320.0\ncy = 240.0\n";

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("mocapd-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(name: &str, text: &str) -> String {
    let p = dir().join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

fn mocapd(args: &[&str], stdin: &str) -> Output {
    common::run_mocapd(args, stdin.as_bytes(), None)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn person() -> String {
    let kp = vec!["[300.0, 200.0, 0.9]"; 17].join(",");
    format!("{{\"score\": 0.9, \"keypoints\": [{kp}]}}")
}

fn frame(n: u32, t: f64, persons: &str) -> String {
    format!("{{\"frame\": {n}, \"t\": {t}, \"image\": {{\"width\": 640, \"height\": 480}}, \"persons\": [{persons}]}}\n")
}

fn fit_stdin(input: &str) -> Output {
    let cfg = write("cam.toml", CAMERA);
    mocapd(
        &["fit", "--config", &cfg, "--detections", "-", "--out", "-"],
        input,
    )
}

fn assert_fails(o: &Output, code: i32, needles: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(code), "stderr: {e}");
    for n in needles {
        assert!(e.contains(n), "{n:?} not in {e:?}");
    }
    assert!(
        !e.contains("panicked") && !e.contains("RUST_BACKTRACE"),
        "{e}"
    );
    assert_eq!(e.trim().lines().count(), 1, "one sentence: {e}");
}

#[test]
fn good_input_gives_one_pose_line_per_frame() {
    let input = format!(
        "{}{}{}",
        frame(0, 0.0, ""),
        frame(1, 0.033, &person()),
        frame(2, 0.066, "")
    );
    let o = fit_stdin(&input);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[1]["frame"], 1);
    assert_eq!(lines[0]["count"], 0);
}

#[test]
fn malformed_and_invalid_detections_exit_65_naming_the_line() {
    let good = frame(0, 0.0, "");
    assert_fails(
        &fit_stdin(&format!("{good}{{\"frame\": 1, ")),
        65,
        &["<stdin> line 2", "not a detections frame"],
    );
    let short = "{\"score\": 0.9, \"keypoints\": [[1, 2, 0.5]]}";
    assert_fails(
        &fit_stdin(&frame(0, 0.0, short)),
        65,
        &["line 1", "expected 17"],
    );
    let nan = person().replacen("300.0", "NaN", 1);
    assert_fails(&fit_stdin(&frame(0, 0.0, &nan)), 65, &["line 1"]);
    let inf = person().replacen("300.0", "1e999", 1);
    assert_fails(&fit_stdin(&frame(0, 0.0, &inf)), 65, &["line 1"]);
    let conf = person().replacen("0.9]", "1.7]", 1);
    assert_fails(
        &fit_stdin(&frame(0, 0.0, &conf)),
        65,
        &["keypoints[0]: confidence 1.7"],
    );
    let back = format!("{}{}", frame(0, 1.0, ""), frame(1, 0.5, ""));
    assert_fails(&fit_stdin(&back), 65, &["line 2", "backwards"]);
    let size = frame(0, 0.0, "").replace("640", "1280");
    assert_fails(&fit_stdin(&size), 65, &["1280x480", "640x480"]);
}

#[test]
fn frames_before_a_fault_are_written() {
    let input = format!("{}{}garbage\n", frame(0, 0.0, ""), frame(1, 0.1, ""));
    let o = fit_stdin(&input);
    assert_eq!(o.status.code(), Some(65));
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 2);
}

#[test]
fn config_faults_exit_78_naming_the_key() {
    let no_camera = write("nocam.toml", "[tracking]\nbirth_frames = 2\n");
    let o = mocapd(
        &[
            "fit",
            "--config",
            &no_camera,
            "--detections",
            "-",
            "--out",
            "-",
        ],
        "",
    );
    assert_fails(&o, 78, &["nocam.toml", "camera"]);
    let unknown = write("unknown.toml", &format!("{CAMERA}[fit]\nspeed = 3\n"));
    let o = mocapd(&["check-config", &unknown], "");
    assert_eq!(o.status.code(), Some(78));
    assert!(stderr(&o).contains("speed"), "{}", stderr(&o));
    let bad = write(
        "bad.toml",
        &format!("{CAMERA}[fit]\niterations = 0\n[tracking]\ngate = -1\n"),
    );
    let o = mocapd(&["check-config", &bad], "");
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(78));
    assert!(
        e.contains("fit.iterations") && e.contains("tracking.gate"),
        "{e}"
    );
    let ok = write("ok.toml", CAMERA);
    let o = mocapd(&["check-config", &ok], "");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("no effect"), "{}", stderr(&o));
    // Valid but without effect: a warning naming the keys, exit 0.
    let tilted = write("tilted.toml", &format!("{CAMERA}pitch_deg = 24.0\n"));
    let o = mocapd(&["check-config", &tilted], "");
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("tilted.toml") && e.contains("camera.pitch_deg = 24") && e.contains("height_m"),
        "{e}"
    );
}

#[test]
fn check_config_lists_every_problem_at_once_with_its_line() {
    let text = "[camera]\nwidth = 0\nheight = \"tall\"\nhfov_deg = 55.0\ncolour = \"red\"\n\
                [fit]\niterations = 1000\n\
                [source]\nuri = \"y4m:x.y4m\"\npace = \"slow\"\n\
                [sinks.mqtt]\nurl = \"http//broker\"\n\
                [log]\nlevel = \"loud\"\n";
    let o = mocapd(&["check-config", &write("many.toml", text)], "");
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(78), "{e}");
    let lines: Vec<&str> = e.lines().collect();
    let want = [
        ("camera.width = 0", "(line 2)"),
        ("line 3 at `camera.height`: invalid type", ""),
        ("line 5 at `camera.colour`: unknown field `colour`", ""),
        ("fit.iterations = 1000", "(line 7)"),
        ("line 10 at `source.pace`: unknown variant `slow`", ""),
        ("sinks.mqtt.url = \"http//broker\"", "(line 12)"),
        ("log.level = \"loud\"", "(line 14)"),
    ];
    assert_eq!(lines.len(), want.len() + 1, "{e}");
    for (l, (head, tail)) in lines.iter().zip(want) {
        let l = l.split_once(": ").unwrap().1;
        assert!(
            l.starts_with(head) && l.ends_with(tail),
            "{l} / {head} ... {tail}"
        );
    }
    assert!(lines[7].ends_with("7 problem(s)"), "{e}");
    // Every syntax error, not only the first.
    let o = mocapd(
        &[
            "check-config",
            &write("syntax.toml", "[camera]\nwidth = = 3\n[fit\n"),
        ],
        "",
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(78), "{e}");
    assert!(e.contains("line 2") && e.contains("line 3"), "{e}");
    // A daemon's config is checked as `run` would: it needs a sink.
    let o = mocapd(
        &[
            "check-config",
            &write(
                "nosink.toml",
                &format!("{CAMERA}[source]\nuri = \"y4m:-\"\n"),
            ),
        ],
        "",
    );
    assert!(stderr(&o).contains("no sink"), "{}", stderr(&o));
}

#[test]
fn io_and_usage_faults() {
    let cfg = write("cam2.toml", CAMERA);
    let o = mocapd(
        &[
            "fit",
            "--config",
            &cfg,
            "--detections",
            "/nonexistent/d.jsonl",
            "--out",
            "-",
        ],
        "",
    );
    assert_fails(&o, 74, &["/nonexistent/d.jsonl"]);
    let o = mocapd(&["check-config", "/nonexistent/c.toml"], "");
    assert_fails(&o, 74, &["/nonexistent/c.toml"]);
    let o = mocapd(&["fit", "--config"], "");
    assert_eq!(o.status.code(), Some(64));
    let o = mocapd(&["frobnicate"], "");
    assert_eq!(o.status.code(), Some(64));
    assert!(mocapd(&["--help"], "").status.success());
}
