//! Crowds on real footage: a mosaic of 9 real carphone frames (ffmpeg's
//! `tile` filter, 9 consecutive frames in a 3x3 grid, so nine real people
//! a frame). The full-frame pass stops at the model's six; tiles find all
//! nine, one detection each; and the daemon says when the detector
//! saturates instead of capping the count silently.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The 3x3 mosaic of the carphone clip (13 frames, 528x432; the last one
/// holds only 3 people), made once per test run.
fn mosaic(d: &Path) -> PathBuf {
    let out = d.join("grid3.y4m");
    let ok = Command::new("ffmpeg")
        .args(["-loglevel", "error", "-y", "-i"])
        .arg(Path::new(ROOT).join("target/clips/carphone_pristine.y4m"))
        .args(["-vf", "tile=3x3", "-pix_fmt", "yuv420p"])
        .arg(&out)
        .status()
        .expect("ffmpeg runs (run scripts/setup.sh)")
        .success();
    assert!(ok, "ffmpeg made no mosaic");
    out
}

/// People per frame (score >= 0.25) that `mocapd detect` finds with `detector`.
fn counts(d: &Path, clip: &Path, name: &str, detector: &str) -> Vec<usize> {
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
        &format!("y4m:{}", clip.display()),
        "--out",
        &out.display().to_string(),
    ];
    let o = common::run_mocapd(&args, b"", Some(Path::new(ROOT)));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            v["persons"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|p| p["score"].as_f64().unwrap() >= 0.25)
                .count()
        })
        .collect()
}

#[test]
fn tiles_find_the_nine_people_the_full_frame_caps_at_six() {
    let d = common::daemon::dir("crowd", "detect");
    let clip = mosaic(&d);
    let off = counts(&d, &clip, "off", "tiles = \"off\"");
    assert_eq!(off.len(), 14, "{off:?}");
    // The 13 full mosaics: the model's six at most.
    assert!(off[..13].iter().all(|&n| n <= 6), "{off:?}");
    let tiled = counts(
        &d,
        &clip,
        "tiles",
        "tiles = \"always\"\ntile_grid = [3, 3]\nmax_inferences = 10",
    );
    let nine = tiled[..13].iter().filter(|&&n| n == 9).count();
    assert!(nine >= 10, "nine people in {nine} of 13 mosaics: {tiled:?}");
    assert!(
        tiled[..13].iter().all(|&n| (8..=11).contains(&n)),
        "{tiled:?}"
    );
    assert_eq!(tiled[13], 3, "the last mosaic holds 3: {tiled:?}");
}

#[test]
fn the_daemon_says_when_the_detector_saturates() {
    let d = common::daemon::dir("crowd", "run");
    let clip = mosaic(&d);
    let (cfg, out) = (d.join("run.toml"), d.join("poses.jsonl"));
    std::fs::write(
        &cfg,
        format!(
            "[camera]\nwidth = 528\nheight = 432\nhfov_deg = 55.0\n\
             [detector]\ntiles = \"off\"\n\
             [source]\nuri = \"y4m:{}\"\npace = \"fast\"\n\
             [sinks.jsonl]\npath = \"{}\"\n",
            clip.display(),
            out.display()
        ),
    )
    .unwrap();
    let o = common::run_mocapd(
        &["run", "--config", &cfg.display().to_string()],
        b"",
        Some(Path::new(ROOT)),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("WARN") && err.contains("detector saturated"),
        "{err}"
    );
    // The final stats line counts the saturated frames.
    let last = err.lines().rfind(|l| l.contains("stats: in")).expect(&err);
    let n: u64 = last
        .split("; detector saturated on ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .unwrap_or_else(|| panic!("no saturation in {last}"))
        .parse()
        .unwrap();
    assert!((10..=13).contains(&n), "{last}");
}
