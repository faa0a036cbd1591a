//! Crowds on real footage (tests/common/crowd.rs: carphone repeated in a
//! grid by ffmpeg, one real man a cell): the full-frame pass stops at the
//! model's six; tiles find all nine, one detection each; nine people are
//! counted through the tracker and reach the MQTT and CAN payloads (the
//! real broker and subscriber, cantools with the DBC); and the daemon says
//! when the detector saturates or the scene holds more people than
//! `tracking.max_persons`, instead of capping the count silently.

use common::broker::{Broker, Sub};
use common::crowd::{self, Scene, Tally};
use mocapd::formats::DetectionFrame;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The tally of each frame of `mocapd detect` with `detector` on `scene`.
fn detect(d: &Path, scene: &Scene, name: &str, detector: &str) -> Vec<Tally> {
    let (cfg, out) = (
        d.join(format!("{name}.toml")),
        d.join(format!("{name}.jsonl")),
    );
    std::fs::write(&cfg, format!("[detector]\n{detector}\n")).unwrap();
    let args = [
        "detect",
        "--config",
        &cfg.display().to_string(),
        "--source",
        &format!("y4m:{}", scene.path.display()),
        "--out",
        &out.display().to_string(),
    ];
    let o = common::run_mocapd(&args, b"", Some(Path::new(ROOT)));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| {
            let f: DetectionFrame = serde_json::from_str(l).unwrap();
            crowd::tally(scene, &f.persons)
        })
        .collect()
}

#[test]
fn tiles_find_the_nine_people_the_full_frame_caps_at_six() {
    let d = common::daemon::dir("crowd", "detect");
    let scene = crowd::mosaic(&d, 3, 3);
    let off = detect(&d, &scene, "off", "tiles = \"off\"");
    assert_eq!(off.len(), 13, "{off:?}");
    assert!(off.iter().all(|t| t.found <= 6), "{off:?}");
    let tiled = detect(
        &d,
        &scene,
        "tiles",
        "tiles = \"always\"\ntile_grid = [3, 3]\nmax_inferences = 10",
    );
    let all: Tally = tiled.iter().copied().sum();
    assert!(all.recall() >= 0.95, "{all:?}: {tiled:?}");
    let nine = tiled.iter().filter(|t| t.found == 9).count();
    assert!(nine >= 11, "nine people in {nine} of 13 mosaics: {tiled:?}");
    assert!(
        all.duplicates + all.strays <= 6,
        "one detection a person: {all:?}"
    );
}

#[test]
fn a_wide_input_sees_a_wide_mosaic_larger() {
    // 8 people in 704x288: the square 256 input sees them at 0.36, a
    // 608x256 one at 0.86 (the frame's aspect at height 256).
    let d = common::daemon::dir("crowd", "wide");
    let scene = crowd::mosaic(&d, 4, 2);
    let total = |v: Vec<Tally>| v.into_iter().sum::<Tally>();
    let square = total(detect(&d, &scene, "square", "tiles = \"off\""));
    let wide = total(detect(
        &d,
        &scene,
        "wide",
        "tiles = \"off\"\ninput_width = 608",
    ));
    assert_eq!(square.people, 120);
    assert!(
        wide.found > square.found + 3,
        "wide {wide:?}, square {square:?}"
    );
    assert_eq!((wide.duplicates, wide.strays), (0, 0), "{wide:?}");
}

/// `[sinks.mqtt]` on `broker` (every poses message) and `[sinks.can]` to
/// a candump log, with `extra` config, on the nine-person clip.
fn nine_config(d: &Path, scene: &Scene, broker: &Broker, extra: &str) -> PathBuf {
    let cfg = d.join("run.toml");
    std::fs::write(
        &cfg,
        format!(
            "[camera]\nwidth = {}\nheight = {}\nhfov_deg = 55.0\n\
             [source]\nuri = \"y4m:{}\"\npace = \"fast\"\n\
             [sinks.jsonl]\npath = \"{}\"\n\
             [sinks.mqtt]\nurl = \"mqtt://127.0.0.1:{}\"\nprefix = \"crowd\"\n\
             device_id = \"hall\"\nposes_max_hz = 1000.0\ncount_hold_s = 0.0\n\
             [sinks.can]\nlog = \"{}\"\nfd = true\nmax_hz = 20\n\
             {extra}",
            scene.width,
            scene.height,
            scene.path.display(),
            d.join("poses.jsonl").display(),
            broker.port,
            d.join("can.log").display()
        ),
    )
    .unwrap();
    cfg
}

fn run(cfg: &Path) -> String {
    let o = common::run_mocapd(
        &["run", "--config", &cfg.display().to_string()],
        b"",
        Some(Path::new(ROOT)),
    );
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    err
}

#[test]
fn nine_people_are_counted_through_the_tracker_to_mqtt_and_can() {
    let d = common::daemon::dir("crowd", "nine");
    let scene = crowd::crowd(&d);
    let broker = Broker::start(&d, "allow_anonymous true");
    let sub = Sub::start(&broker, &d, "sub", &["crowd/hall/#"], &[]);
    let cfg = nine_config(
        &d,
        &scene,
        &broker,
        "[detector]\ntiles = \"auto\"\ntile_grid = [3, 3]\nmax_inferences = 10\n\
         [tracking]\nmax_persons = 12\nbirth_score = 0.3\n",
    );
    let err = run(&cfg);
    assert!(!err.contains("more people in view than"), "{err}");

    // The count through the tracker: nine in >= 95 % of the frames, at the
    // birth_score 0.3 set above. (These half-body people score 0.3-0.55,
    // so births wait for a frame above birth_score: at the default 0.4
    // nine from frame 4, 116 of 120 frames; at the paper's 0.5 from frame
    // 16, 104.)
    let poses = common::daemon::lines(&d.join("poses.jsonl"));
    assert_eq!(poses.len(), 120);
    let counts: Vec<u64> = poses.iter().map(|p| p["count"].as_u64().unwrap()).collect();
    let nine = counts.iter().filter(|&&n| n == 9).count();
    assert!(nine >= 114, "nine in {nine} of 120 frames: {counts:?}");
    for p in &poses {
        assert_eq!(
            p["persons"].as_array().unwrap().len() as u64,
            p["count"].as_u64().unwrap()
        );
    }

    // MQTT: the count topic says 9, and each poses payload is the frame's
    // poses object, nine persons and all.
    sub.wait_for("crowd/hall/count", "9", std::time::Duration::from_secs(5));
    let got: Vec<Value> = sub
        .on("crowd/hall/poses")
        .iter()
        .map(|m| serde_json::from_str(&m.payload).unwrap())
        .collect();
    assert!(got.len() >= 108, "{} poses messages", got.len());
    for p in &got {
        let same = poses.iter().find(|j| j["frame"] == p["frame"]).unwrap();
        assert_eq!(p, same);
    }
    assert!(got.iter().filter(|p| p["count"] == 9).count() >= 100);

    // CAN: cantools with the FD DBC reads nine persons a cycle, each
    // matching the poses (the peer checks every slot).
    let o = Command::new(common::venv_python("cantools"))
        .arg(Path::new(ROOT).join("tests/peers/can_decode.py"))
        .arg(Path::new(ROOT).join("can/mocapd_fd.dbc"))
        .args([d.join("can.log"), d.join("poses.jsonl")])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s: Value = serde_json::from_str(out.trim()).unwrap();
    // 20 Hz of a 30 fps stream: 80 cycles.
    assert_eq!(s["max_count"], 9, "{s}");
    assert!(s["frames"].as_array().unwrap().len() >= 75, "{s}");
    assert!(s["persons"].as_u64().unwrap() >= 9 * 70, "{s}");

    // The default tiles (auto, 2x2, 3 inferences: the grid swept over two
    // frames, each tile's people carried to the other) count nine in 116.
    let d2 = d.join("defaults");
    std::fs::create_dir_all(&d2).unwrap();
    let cfg = nine_config(
        &d2,
        &scene,
        &broker,
        "[tracking]\nmax_persons = 12\nbirth_score = 0.3\n",
    );
    run(&cfg);
    let poses = common::daemon::lines(&d2.join("poses.jsonl"));
    let counts: Vec<u64> = poses.iter().map(|p| p["count"].as_u64().unwrap()).collect();
    let nine = counts.iter().filter(|&&n| n == 9).count();
    assert!(
        nine >= 110,
        "default tiles: nine in {nine} of 120 frames: {counts:?}"
    );
}

#[test]
fn the_daemon_says_when_the_scene_holds_more_than_it_counts() {
    let d = common::daemon::dir("crowd", "saturated");
    let scene = crowd::crowd(&d);
    let broker = Broker::start(&d, "allow_anonymous true");
    // Tiles off: the detector saturates at six. Then tiles on with the
    // default tracking.max_persons (8): nine people, eight tracked.
    let cfg = nine_config(&d, &scene, &broker, "[detector]\ntiles = \"off\"\n");
    let err = run(&cfg);
    assert!(
        err.contains("WARN") && err.contains("detector saturated"),
        "{err}"
    );
    let n = stat(&err, "; detector saturated on ");
    assert!(n >= 100, "saturated on {n} frames: {err}");

    let cfg = nine_config(
        &d,
        &scene,
        &broker,
        "[detector]\ntiles = \"always\"\ntile_grid = [3, 3]\nmax_inferences = 10\n",
    );
    let err = run(&cfg);
    assert!(
        err.contains("WARN") && err.contains("more people in view than"),
        "{err}"
    );
    let poses = common::daemon::lines(&d.join("poses.jsonl"));
    assert!(poses.iter().all(|p| p["count"].as_u64().unwrap() <= 8));
}

/// The number after `what` in the final stats line.
fn stat(err: &str, what: &str) -> u64 {
    let last = err.lines().rfind(|l| l.contains("stats: in")).expect(err);
    last.split(what)
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .unwrap_or_else(|| panic!("no {what:?} in {last}"))
        .parse()
        .unwrap()
}
