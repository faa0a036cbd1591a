//! In-process benchmark runs: a simulated scene through the tracker under a
//! config, timed per frame, and scored against its ground truth. Used by
//! `cargo bench`, `mocapd bench` and the integration tests.

use crate::config::Config;
use crate::sim::{evaluate, Report, Scene};
use crate::stage::Stage;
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
    run_frames(cfg, scene, |_| true)
}

/// Runs the frames of `scene` that `keep(index)` selects (e.g. every other
/// one, as a daemon dropping frames would) and scores them against the
/// same frames' truth.
pub fn run_frames(cfg: &Config, scene: &Scene, keep: impl Fn(usize) -> bool) -> Run {
    let mut stage = Stage::new(cfg);
    let mut poses = Vec::with_capacity(scene.detections.len());
    let mut truth = Vec::with_capacity(scene.truth.len());
    let mut ns_per_person = Vec::with_capacity(scene.detections.len());
    for (i, f) in scene.detections.iter().enumerate() {
        if !keep(i) {
            continue;
        }
        let start = Instant::now();
        stage.process(f.frame, f.t, &f.persons);
        let ns = start.elapsed().as_nanos() as f64;
        let fitted = stage.tracker().stats.fitted_last_step;
        if fitted > 0 {
            ns_per_person.push(ns / fitted as f64);
        }
        poses.push(stage.poses().clone());
        truth.push(scene.truth[i].clone());
    }
    let report = evaluate(stage.tracker().camera(), &truth, &poses);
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
