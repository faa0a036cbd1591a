//! `mocapd run` end to end, as a user runs it: the real detector on the
//! carphone clip, SIGTERM and SIGHUP sent to the process, bad input.

use common::daemon::{lines, signal, spawn, spawn_with, stderr_of, wait_lines};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

mod common;

fn dir(name: &str) -> PathBuf {
    common::daemon::dir("daemon", name)
}

const CLIP: &str = "target/clips/carphone_pristine.y4m";

/// A carphone config writing poses to `out`.
fn config(uri: &str, pace: &str, looping: bool, out: &Path) -> String {
    format!(
        "[camera]\nwidth = 176\nheight = 144\nhfov_deg = 55.0\n\
         [source]\nuri = \"{uri}\"\npace = \"{pace}\"\nloop = {looping}\n\
         [pipeline]\nstats_interval_s = 0.5\n\
         [sinks.jsonl]\npath = \"{}\"\n",
        out.display()
    )
}

#[test]
fn carphone_clip_counts_one_person_with_one_stable_id() {
    let d = dir("carphone");
    let (cfg, out) = (d.join("run.toml"), d.join("poses.jsonl"));
    std::fs::write(&cfg, config(&format!("y4m:{CLIP}"), "fast", false, &out)).unwrap();
    let o = common::run_mocapd(&["run", "--config", &cfg.display().to_string()], b"", None);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let poses = lines(&out);
    assert_eq!(poses.len(), 120, "pace = fast processes every frame");
    let frames: Vec<u64> = poses.iter().map(|p| p["frame"].as_u64().unwrap()).collect();
    assert_eq!(frames, (0..120).collect::<Vec<_>>());
    let ones = poses.iter().filter(|p| p["count"] == 1).count();
    assert!(ones >= 114, "count 1 in {ones} of 120 frames");
    let mut ids: Vec<u64> = poses
        .iter()
        .flat_map(|p| p["persons"].as_array().unwrap().iter())
        .map(|p| p["id"].as_u64().unwrap())
        .collect();
    ids.dedup();
    assert_eq!(ids, [1], "one stable id");
    let person = &poses[60]["persons"][0];
    assert_eq!(person["keypoints_conf"].as_array().unwrap().len(), 17);
    // The man is seen from the chest up: his ankles are not measured.
    assert_eq!(person["keypoints_conf"][15], 0.0, "{person}");
    assert!(
        person["keypoints_conf"][0].as_f64().unwrap() > 0.3,
        "{person}"
    );
    assert!(person["t_first_seen"].as_f64().unwrap() < 0.1);
    // ... nor is his stature: the default height and the adults' spread.
    assert_eq!(
        (person["height_m"].as_f64(), person["height_sd_m"].as_f64()),
        (Some(1.7), Some(0.092)),
        "{person}"
    );
    assert!(
        err.contains("person entered") && err.contains("stats: in"),
        "{err}"
    );
}

#[test]
fn sigterm_drains_and_exits_within_two_seconds() {
    let d = dir("term");
    let (cfg, out) = (d.join("run.toml"), d.join("poses.jsonl"));
    std::fs::write(&cfg, config(&format!("y4m:{CLIP}"), "realtime", true, &out)).unwrap();
    let mut child = spawn(&cfg);
    wait_lines(&out, 15);
    let sent = Instant::now();
    signal(&child, "TERM");
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(sent.elapsed() < Duration::from_secs(5), "still running");
        std::thread::sleep(Duration::from_millis(10));
    };
    let took = sent.elapsed();
    let err = stderr_of(child);
    assert!(status.success(), "{status:?}: {err}");
    assert!(took < Duration::from_secs(2), "exit took {took:?}");
    // The final stats line: every frame read was processed or dropped.
    let last = err
        .lines()
        .rev()
        .find(|l| l.contains("stats: in"))
        .expect(&err);
    let count = |what: &str| -> u64 {
        let before = &last[..last
            .find(what)
            .unwrap_or_else(|| panic!("{what} in {last}"))];
        before.split_whitespace().last().unwrap().parse().unwrap()
    };
    let (read, processed, dropped) = (
        count(" in,"),
        count(" processed,"),
        count(" dropped at capture"),
    );
    assert_eq!(read, processed + dropped, "{last}");
    let poses = lines(&out);
    assert!(poses.len() >= 15);
    // Realtime playback may drop frames the worker cannot keep up with,
    // never repeat or reorder them.
    let frames: Vec<u64> = poses.iter().map(|p| p["frame"].as_u64().unwrap()).collect();
    assert!(frames.windows(2).all(|w| w[1] > w[0]), "{frames:?}");
}

#[test]
fn sighup_reloads_a_good_config_and_keeps_running_on_a_bad_one() {
    let d = dir("hup");
    let (cfg, out) = (d.join("run.toml"), d.join("poses.jsonl"));
    let good = config(&format!("y4m:{CLIP}"), "realtime", true, &out);
    std::fs::write(&cfg, &good).unwrap();
    let mut child = spawn(&cfg);
    wait_lines(&out, 10);
    std::fs::write(&cfg, format!("{good}[fit]\niterations = 0\n")).unwrap();
    signal(&child, "HUP");
    let n = lines(&out).len();
    wait_lines(&out, n + 15);
    assert!(
        child.try_wait().unwrap().is_none(),
        "a bad reload stopped the daemon"
    );
    std::fs::write(&cfg, format!("{good}[fit]\niterations = 8\n")).unwrap();
    signal(&child, "HUP");
    std::thread::sleep(Duration::from_millis(800));
    let n = lines(&out).len();
    wait_lines(&out, n + 15);
    signal(&child, "TERM");
    let status = child.wait().unwrap();
    let err = stderr_of(child);
    assert!(status.success(), "{err}");
    assert!(
        err.contains("reload refused") && err.contains("fit.iterations = 0"),
        "{err}"
    );
    assert!(err.contains("config reloaded"), "{err}");
    // Frame numbers keep rising across the rebuild, and the id is not reused.
    let poses = lines(&out);
    let frames: Vec<u64> = poses.iter().map(|p| p["frame"].as_u64().unwrap()).collect();
    assert!(frames.windows(2).all(|w| w[1] > w[0]), "{frames:?}");
    let ts: Vec<f64> = poses.iter().map(|p| p["t"].as_f64().unwrap()).collect();
    assert!(ts.windows(2).all(|w| w[1] >= w[0]), "t goes backwards");
    // The rebuilt pipeline starts at the frame the log names; its ids
    // continue above every id of the old one.
    let reload_line = err
        .lines()
        .rfind(|l| l.contains("config reloaded"))
        .unwrap();
    let at: u64 = reload_line
        .split("next_frame=")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .unwrap()
        .parse()
        .unwrap();
    let ids = |keep: &dyn Fn(u64) -> bool| -> Vec<u64> {
        poses
            .iter()
            .filter(|p| keep(p["frame"].as_u64().unwrap()))
            .flat_map(|p| p["persons"].as_array().unwrap().iter())
            .map(|p| p["id"].as_u64().unwrap())
            .collect()
    };
    let (before, after) = (ids(&|f| f < at), ids(&|f| f >= at));
    let old_max = *before
        .iter()
        .max()
        .expect("someone counted before the reload");
    assert!(!after.is_empty(), "nobody counted after the reload");
    assert!(
        after.iter().all(|&i| i > old_max),
        "an id was reused: {before:?} then {after:?}"
    );
}

/// The carphone clip's header line and its 120 frames (each with its
/// `FRAME` line).
fn clip_frames() -> (Vec<u8>, Vec<Vec<u8>>) {
    let clip = std::fs::read(CLIP).unwrap();
    let h = clip.iter().position(|&b| b == b'\n').unwrap() + 1;
    let len = (clip.len() - h) / 120;
    let frames = clip[h..].chunks(len).map(<[u8]>::to_vec).collect();
    (clip[..h].to_vec(), frames)
}

#[test]
fn a_stdin_stream_survives_damaged_frames_and_a_reload_keeps_it() {
    let d = dir("stdin");
    let (cfg, out) = (d.join("run.toml"), d.join("poses.jsonl"));
    let good = config("y4m:-", "fast", false, &out);
    std::fs::write(&cfg, &good).unwrap();
    let mut child = spawn_with(&cfg, std::process::Stdio::piped());
    let mut stdin = child.stdin.take().unwrap();
    let (header, frames) = clip_frames();
    // 360 frames, as from a pipe: frame 100 with a broken FRAME tag,
    // frame 250 cut 100 bytes short.
    let feed = std::thread::spawn(move || {
        stdin.write_all(&header).unwrap();
        for i in 0..360 {
            let mut f = frames[i % 120].clone();
            match i {
                100 => f[3] = b'X',
                250 => f.truncate(f.len() - 100),
                _ => {}
            }
            stdin.write_all(&f).unwrap();
            std::thread::sleep(Duration::from_millis(3));
        }
    });
    wait_lines(&out, 60);
    std::fs::write(&cfg, format!("{good}[fit]\niterations = 8\n")).unwrap();
    signal(&child, "HUP");
    std::thread::sleep(Duration::from_millis(1500));
    let n = lines(&out).len();
    wait_lines(&out, n + 10);
    // A new source cannot be opened on stdin: refused, the stream goes on.
    std::fs::write(&cfg, good.replace("y4m:-", &format!("y4m:{CLIP}"))).unwrap();
    signal(&child, "HUP");
    feed.join().unwrap();
    let status = child.wait().unwrap();
    let err = stderr_of(child);
    assert!(status.success(), "{err}");
    assert!(
        err.contains("config reloaded") && err.contains("kept"),
        "{err}"
    );
    assert!(
        err.contains("reload refused") && err.contains("stdin (y4m:-) cannot be opened again"),
        "{err}"
    );
    for at in ["at frame 100:", "at frame 250:"] {
        assert!(err.contains(&format!("damaged stream {at}")), "{at}: {err}");
    }
    // The reload went on in the same stream: the frame numbers are the
    // stream's own, the two damaged frames missing, the last one 359.
    let poses = lines(&out);
    let frames: Vec<u64> = poses.iter().map(|p| p["frame"].as_u64().unwrap()).collect();
    assert!(frames.windows(2).all(|w| w[1] > w[0]), "{frames:?}");
    assert_eq!(frames.last(), Some(&359), "{frames:?}");
    assert!(
        !frames.contains(&100) && !frames.contains(&250),
        "{frames:?}"
    );
    assert!(frames.contains(&101) && frames.contains(&251), "{frames:?}");
    assert!(poses.len() >= 350, "{} of 358 frames written", poses.len());
}

fn run_fails(cfg_text: &str, name: &str, code: i32, needles: &[&str]) -> PathBuf {
    let d = dir(name);
    let cfg = d.join("run.toml");
    std::fs::write(
        &cfg,
        cfg_text.replace("OUT", &d.join("poses.jsonl").display().to_string()),
    )
    .unwrap();
    let o = common::run_mocapd(&["run", "--config", &cfg.display().to_string()], b"", None);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "{name}: {err}");
    let last = err.trim().lines().last().unwrap_or("");
    for n in needles {
        assert!(last.contains(n), "{name}: {n:?} not in {last:?}");
    }
    assert!(!err.contains("panicked"), "{err}");
    d.join("poses.jsonl")
}

#[test]
fn bad_input_is_one_clear_sentence_with_its_exit_code() {
    let cam = "[camera]\nwidth = 176\nheight = 144\nhfov_deg = 55.0\n";
    let sink = "[sinks.jsonl]\npath = \"OUT\"\n";
    run_fails(
        &format!("{cam}{sink}"),
        "nosource",
        78,
        &["[source] is missing"],
    );
    run_fails(
        &format!("{cam}[source]\nuri = \"y4m:{CLIP}\"\n"),
        "nosink",
        78,
        &["no sink"],
    );
    run_fails(
        &format!("{cam}[source]\nuri = \"y4m:/nonexistent.y4m\"\n{sink}"),
        "missing",
        74,
        &["/nonexistent.y4m"],
    );
    run_fails(
        &format!("{cam}[source]\nuri = \"v4l2:/dev/video99\"\n{sink}"),
        "nodevice",
        74,
        &["/dev/video99"],
    );
    run_fails(
        &format!("{cam}[source]\nuri = \"y4m:{CLIP}\"\n[sinks.jsonl]\npath = \"/nonexistent/dir/p.jsonl\"\n"),
        "sinkpath",
        74,
        &["sinks.jsonl.path", "/nonexistent/dir/p.jsonl"],
    );
    run_fails(
        &format!("[camera]\nwidth = 640\nheight = 480\nhfov_deg = 55.0\n[source]\nuri = \"y4m:{CLIP}\"\npace = \"fast\"\n{sink}"),
        "size",
        78,
        &["176x144", "640x480"],
    );
    run_fails(
        &format!("{cam}[source]\nuri = \"y4m:{CLIP}\"\npace = \"slow\"\n{sink}"),
        "pace",
        78,
        &["pace", "line 7", "unknown variant `slow`"],
    );
    // A file that ends mid-frame: exit 65, the frames before it kept.
    let d = dir("cut");
    let clip = std::fs::read(CLIP).unwrap();
    let cut = d.join("cut.y4m");
    std::fs::write(&cut, &clip[..clip.len() / 2]).unwrap();
    let poses = run_fails(
        &format!(
            "{cam}[source]\nuri = \"y4m:{}\"\npace = \"fast\"\n{sink}",
            cut.display()
        ),
        "cut",
        65,
        &["truncated", "frame 59"],
    );
    assert_eq!(
        lines(&poses).len(),
        59,
        "the whole frames before the cut are kept"
    );
}

#[test]
fn a_single_photo_says_why_nobody_was_counted() {
    let d = dir("photo");
    let photos = d.join("photos");
    std::fs::create_dir_all(&photos).unwrap();
    std::fs::copy("tests/data/carphone_f30_422.jpg", photos.join("a.jpg")).unwrap();
    let out = d.join("poses.jsonl");
    let cfg = d.join("run.toml");
    std::fs::write(
        &cfg,
        config(&format!("images:{}", photos.display()), "fast", false, &out),
    )
    .unwrap();
    let o = common::run_mocapd(&["run", "--config", &cfg.display().to_string()], b"", None);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert_eq!(lines(&out).len(), 1);
    assert!(err.contains("birth_frames = 2 consecutive frames"), "{err}");
}
