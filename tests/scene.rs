//! End to end on generated scenes: `mocapd sim` writes a scene, `mocapd fit`
//! fits it, and the scene's metrics must stay within loose guards (the
//! benchmark, `cargo bench --bench accuracy`, reports the exact figures).

use mocapd::camera::Camera;
use mocapd::config::Config;
use mocapd::formats::PoseFrame;
use mocapd::sim::{evaluate, Report, TruthFrame};
use std::path::{Path, PathBuf};

mod common;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mocapd-scene-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn mocapd(args: &[&str]) {
    let o = common::run_mocapd(args, b"", None);
    assert!(
        o.status.success(),
        "mocapd {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn read<T: serde::de::DeserializeOwned>(p: &Path) -> Vec<T> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Generates `scenario`, fits it with the binary (extra TOML appended to the
/// scene's camera config) and scores the result.
fn run(scenario: &str, extra: &str) -> (Report, Vec<PoseFrame>) {
    // One folder per run: tests run in parallel.
    static RUN: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = RUN.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let d = dir(&format!("{scenario}-{n}"));
    let (det, truth, cfg, poses) = (
        d.join("det.jsonl"),
        d.join("truth.jsonl"),
        d.join("cam.toml"),
        d.join("poses.jsonl"),
    );
    let s = |p: &PathBuf| p.display().to_string();
    mocapd(&[
        "sim",
        "--scenario",
        scenario,
        "--seed",
        "7",
        "--detections",
        &s(&det),
        "--truth",
        &s(&truth),
        "--config",
        &s(&cfg),
    ]);
    let text = format!("{}\n{extra}", std::fs::read_to_string(&cfg).unwrap());
    std::fs::write(&cfg, &text).unwrap();
    mocapd(&[
        "fit",
        "--config",
        &s(&cfg),
        "--detections",
        &s(&det),
        "--out",
        &s(&poses),
    ]);
    let config = Config::from_toml(&text, "cam.toml").unwrap();
    let truth: Vec<TruthFrame> = read(&truth);
    let poses: Vec<PoseFrame> = read(&poses);
    (
        evaluate(&Camera::from_config(&config.camera), &truth, &poses),
        poses,
    )
}

#[test]
fn walk_scene_is_counted_tracked_and_fitted() {
    let (r, poses) = run("walk", "");
    eprintln!("{r}");
    assert_eq!(r.frames, 600);
    assert!(
        r.count_accuracy >= 0.9,
        "count accuracy {}",
        r.count_accuracy
    );
    assert!(
        r.recall >= 0.95 && r.precision >= 0.95,
        "recall {} precision {}",
        r.recall,
        r.precision
    );
    assert_eq!(r.id_switches, 0, "people never cross in this scene");
    assert!(r.mpjpe_mm <= 120.0, "MPJPE {} mm", r.mpjpe_mm);
    assert!(
        r.root_err_pct <= 5.0,
        "root error {} % of depth",
        r.root_err_pct
    );
    assert!(r.height_err_m <= 0.05, "height error {} m", r.height_err_m);
    // Measured from the floor: the uncertainty is the tables' spread and the
    // samples' noise, far under the adults' 0.092.
    assert!(!poses[300].persons.is_empty());
    for p in &poses[300].persons {
        assert!((0.015..0.04).contains(&p.height_sd_m), "{p:?}");
    }
    // The contract of the poses stream: count == persons, ids never reused
    // after a track ends.
    let mut ended = std::collections::HashSet::new();
    let mut live = std::collections::HashSet::new();
    for f in &poses {
        assert_eq!(f.count, f.persons.len());
        let now: std::collections::HashSet<u32> = f.persons.iter().map(|p| p.id).collect();
        for id in &now {
            assert!(!ended.contains(id), "id {id} reused in frame {}", f.frame);
        }
        ended.extend(live.difference(&now).copied());
        live = now;
    }
}

#[test]
fn distorted_lens_scene_is_fitted() {
    let (r, _) = run("distorted", "");
    eprintln!("{r}");
    assert!(r.count_accuracy >= 0.88 && r.recall >= 0.95, "{r}");
    assert!(r.root_err_pct <= 5.0, "{r}");
    // 49.7 mm on this seed; 70.1 mm without the raw-pixel residuals and the
    // limbs' refit at birth (the waver's raised arm left depth-mirrored).
    assert!(r.mpjpe_mm <= 62.0, "{r}");
}

/// The paper's optimiser: plain gradient steps with a fixed narrow kernel.
const PAPER: &str = "[fit]\nsolver = \"gradient\"\niterations = 30\nbirth_iterations = 100\nanneal = 1.0\nbirth_anneal = 1.0\n";

#[test]
fn ablations_rank_like_the_paper() {
    let (full, _) = run("walk", "");
    let (no_person, _) = run("walk", "[tracking]\npersonalize_skeleton = false\n");
    // Without personalisation every skeleton is 1.70 m: heights and absolute
    // positions get worse.
    assert!(
        no_person.height_err_m > 2.0 * full.height_err_m,
        "{no_person}\n{full}"
    );
    assert!(
        no_person.root_err_m > 1.5 * full.root_err_m,
        "{no_person}\n{full}"
    );
    assert!(no_person.mpjpe_mm > full.mpjpe_mm, "{no_person}\n{full}");
    // Without the initial localisation, the paper's optimiser starts tracks
    // 3 m ahead and loses them (paper: the fit fails completely) ...
    let (paper, _) = run("walk", PAPER);
    let (paper_no_local, _) = run(
        "walk",
        &format!("[tracking]\nlocalize_init = false\n{PAPER}"),
    );
    assert!(
        paper_no_local.recall < paper.recall - 0.1,
        "{paper_no_local}\n{paper}"
    );
    // (4.6 times on this seed; 11 before a root's speed along the line of
    // sight was capped, which keeps the lost tracks from flying away.)
    assert!(
        paper_no_local.root_err_m > 3.0 * paper.root_err_m,
        "{paper_no_local}\n{paper}"
    );
    // ... while ours (annealed kernel, four headings) recovers from there.
    let (no_local, _) = run("walk", "[tracking]\nlocalize_init = false\n");
    assert!(no_local.recall > full.recall - 0.02, "{no_local}\n{full}");
    assert!(
        no_local.root_err_m < 1.5 * full.root_err_m,
        "{no_local}\n{full}"
    );
}

#[test]
fn every_occupant_of_the_cabin_is_counted() {
    // Rear passengers show their face and one shoulder over the headrests
    // (6-7 keypoints): they start from the face's size. On this seed: count
    // accuracy 0.981, passenger recall 0.992; both shoulders required for a
    // birth, 0.000 and 0.33.
    let (r, _) = run("cabin", &mocapd::sim::in_car_keys());
    eprintln!("{r}");
    assert!(r.count_accuracy >= 0.9, "{r}");
    let passengers = r.per_motion.iter().find(|m| m.motion == "passenger");
    assert!(passengers.is_some_and(|p| p.recall >= 0.95), "{r}");
    assert!(r.precision >= 0.98, "{r}");
    assert!(r.shoulder_err_pct <= 15.0, "{r}");
}
