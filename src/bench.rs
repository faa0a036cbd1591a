//! In-process benchmark runs: a simulated scene through the tracker under a
//! config, timed per frame, and scored against its ground truth. Used by
//! `cargo bench`, `mocapd bench` and the integration tests.

use crate::config::Config;
use crate::offline::pose_frame;
use crate::sim::{evaluate, Report, Scene};
use crate::track::Tracker;
use std::time::Instant;

/// The result of one scene run.
pub struct Run {
    pub report: Report,
    /// Per frame with at least one fitted person: step time / persons, ns.
    pub ns_per_person: Vec<f64>,
}

/// The scene's camera with optional extra TOML sections (e.g. `[fit]`).
pub fn scene_config(scene: &Scene, extra: &str) -> Config {
    let text = format!("{}\n{extra}", scene.camera_toml);
    Config::from_toml(&text, "<scene config>").expect("scene configs are valid")
}

/// Runs `scene` through a tracker built from `cfg`.
pub fn run_scene(cfg: &Config, scene: &Scene) -> Run {
    let mut tracker = Tracker::new(cfg);
    let mut poses = Vec::with_capacity(scene.detections.len());
    let mut ns_per_person = Vec::with_capacity(scene.detections.len());
    for f in &scene.detections {
        let start = Instant::now();
        tracker.step(&f.persons);
        let ns = start.elapsed().as_nanos() as f64;
        let fitted = tracker.stats.fitted_last_step;
        if fitted > 0 {
            ns_per_person.push(ns / fitted as f64);
        }
        poses.push(pose_frame(&tracker, f.frame, f.t));
    }
    let report = evaluate(tracker.camera(), &scene.truth, &poses);
    Run {
        report,
        ns_per_person,
    }
}

/// The `q`-quantile (0..=1) of `v`, NaN if empty.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[((s.len() - 1) as f64 * q).round() as usize]
}
