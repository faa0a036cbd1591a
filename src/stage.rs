//! The tracking stage: one object that takes a frame's detections and its
//! stream time, steps the tracker (association, lifecycle, fitting) and
//! fills the poses frame of interfaces.md in place. `mocapd fit`, the daemon
//! (`mocapd run`) and the benchmarks all go through it, so the per-frame
//! loop exists once.
//!
//! Design: the poses frame is owned by the stage and refilled every frame;
//! its persons vector keeps its capacity (`max_persons`) and each person is
//! a fixed-size record, so a step allocates nothing.

use crate::coco::{self, NUM_KEYPOINTS};
use crate::config::Config;
use crate::formats::{round, DetPerson, PoseFrame, PosePerson};
use crate::track::{Event, Track, Tracker};

pub struct Stage {
    tracker: Tracker,
    poses: PoseFrame,
}

impl Stage {
    pub fn new(cfg: &Config) -> Stage {
        Stage {
            tracker: Tracker::new(cfg),
            poses: PoseFrame {
                frame: 0,
                t: 0.0,
                count: 0,
                persons: Vec::with_capacity(cfg.tracking.max_persons),
            },
        }
    }

    /// Processes frame `frame` at stream time `t` (seconds, non-decreasing)
    /// and returns its poses.
    pub fn process(&mut self, frame: u64, t: f64, persons: &[DetPerson]) -> &PoseFrame {
        self.tracker.step(t, persons);
        fill_pose_frame(&self.tracker, frame, t, &mut self.poses);
        &self.poses
    }

    /// The poses of the last processed frame.
    pub fn poses(&self) -> &PoseFrame {
        &self.poses
    }

    /// Entered/left events of the last processed frame.
    pub fn events(&self) -> &[Event] {
        self.tracker.events()
    }

    pub fn tracker_mut(&mut self) -> &mut Tracker {
        &mut self.tracker
    }

    pub fn tracker(&self) -> &Tracker {
        &self.tracker
    }

    /// Why nobody was counted in a run that saw detections, for the log;
    /// None when someone was counted or nothing was detected.
    pub fn nobody_counted_reason(&self) -> Option<String> {
        let tr = &self.tracker;
        let s = &tr.stats;
        if tr.ids_allocated() > 0 || s.candidates == 0 {
            return None;
        }
        let c = tr.tracking_config();
        Some(if s.frames < u64::from(c.birth_frames) {
            format!(
                "{} frame(s) held detections but nobody was counted: a person is confirmed after \
                 tracking.birth_frames = {} consecutive frames, so a single image or a shorter \
                 stream cannot confirm anyone (give a video, or set birth_frames = 1)",
                s.frames, c.birth_frames
            )
        } else if s.best_score <= c.birth_score {
            format!(
                "detections were seen but nobody was counted: the best person score was {:.2}, \
                 and a person is confirmed only once a detection scores above \
                 tracking.birth_score = {}",
                s.best_score, c.birth_score
            )
        } else {
            format!(
                "detections were seen but nobody was counted: no candidate was matched in \
                 tracking.birth_frames = {} consecutive frames (people moving too fast for \
                 tracking.gate = {}, or flickering detections)",
                c.birth_frames, c.gate
            )
        })
    }
}

/// Fills `out` with the tracker's confirmed tracks, rounded for the wire
/// (0.1 mm, 0.001 for scores and confidences).
pub fn fill_pose_frame(tracker: &Tracker, frame: u64, t: f64, out: &mut PoseFrame) {
    out.frame = frame;
    out.t = t;
    out.persons.clear();
    out.persons.extend(tracker.confirmed().map(pose_person));
    out.count = out.persons.len();
}

fn pose_person(tr: &Track) -> PosePerson {
    let mm = |p: glam::DVec3| p.to_array().map(|v| round(v, 1e4));
    PosePerson {
        id: tr.life.id().unwrap_or(0),
        score: round(tr.score, 1e3),
        height_m: round(tr.height_m, 1e3),
        height_sd_m: round(tr.height_sd_m, 1e3),
        root: mm(coco::mid_hip(&tr.sites)),
        keypoints3d: std::array::from_fn(|k| mm(tr.sites[k])),
        keypoints_conf: std::array::from_fn::<f64, NUM_KEYPOINTS, _>(|k| round(tr.conf[k], 1e3)),
        t_first_seen: round(tr.t_first_seen, 1e4),
    }
}
