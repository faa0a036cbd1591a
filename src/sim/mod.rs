//! Benchmark simulation. This file owns the scenario catalogue: for every
//! [`Scenario`], its name, duration, camera (as `[camera]` TOML text, so a
//! scene uses exactly what `mocapd fit` will) and choreography (one
//! [`Script`] of floor keyframes per person, and the gait and gesture joint
//! angles people move with). `scene` turns a scenario into ground truth and
//! noisy detections; `eval` scores poses against the truth.
//!
//! Floor coordinates `(a, b)` are metres: `a` lateral (positive to the
//! camera's right), `b` forward along the floor from the point below the
//! camera. Scripts of `Walk` and `Distorted` keep people apart in the image
//! (no two people ever swap left/right order while both are in view), so
//! every ID switch a tracker makes there is its own fault.

pub mod eval;
pub mod scene;

pub use eval::{evaluate, Report};
pub use scene::{generate, Scene, TruthFrame, TruthPerson};

use crate::body::skeleton::{clamp_to_limits, dof, NUM_DOFS};
use std::f64::consts::{PI, TAU};

/// Frame rate of every scenario.
pub const FPS: f64 = 30.0;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scenario {
    /// 20 s, 5 people (1 to 3 at once) entering, walking, gesturing, leaving.
    Walk,
    /// The `Walk` story re-staged for a wide-angle lens with strong distortion.
    Distorted,
    /// 10 s, two people walking past each other; the nearer occludes the other.
    Crossing,
}

/// One person's part: straight walks between floor keyframes `(t, a, b)`
/// (a repeated position = standing). The person exists from the first
/// keyframe's time to the last's.
#[derive(Clone, Copy, Debug)]
pub struct Script {
    pub keys: &'static [(f64, f64, f64)],
    /// Waves and gestures with the arms while standing (facing the camera).
    pub gestures: bool,
}

const fn script(keys: &'static [(f64, f64, f64)], gestures: bool) -> Script {
    Script { keys, gestures }
}

/// Pinhole 640x480, f = 600 (56 deg horizontal field): fully visible from
/// about 2.8 m; in view laterally while |a| < 0.53 b.
const WALK: [Script; 5] = [
    // Stands waving on the right, then walks out to the right.
    script(&[(0.0, 1.6, 5.0), (10.0, 1.6, 5.0), (12.8, 5.2, 5.0)], true),
    // Walks in from 11 m on the left towards the camera, leaves to the left.
    script(
        &[(0.0, -1.0, 11.0), (6.0, -1.0, 3.2), (7.5, -3.2, 3.2)],
        false,
    ),
    // Crosses the whole view left to right at 6.5 m, behind everyone's time.
    script(&[(7.0, -4.2, 6.5), (14.5, 4.8, 6.5)], false),
    // Enters from the left close by, turns and walks away to 10 m.
    script(
        &[
            (11.0, -2.4, 3.0),
            (12.4, -0.6, 3.0),
            (17.8, -0.6, 10.0),
            (20.0, -0.6, 10.0),
        ],
        false,
    ),
    // Walks in from 13.5 m on the right, stops at 5.2 m and gestures.
    script(
        &[(11.6, 1.2, 13.5), (18.0, 1.2, 5.2), (20.0, 1.2, 5.2)],
        true,
    ),
];

/// Wide angle, f = 270 with barrel distortion: the image edge is at ideal
/// |a| ~ 1.5 b, so the same story is staged closer and wider.
const DISTORTED: [Script; 5] = [
    script(&[(0.0, 2.4, 3.0), (10.0, 2.4, 3.0), (12.8, 6.0, 3.0)], true),
    script(
        &[(0.0, -1.2, 9.0), (5.0, -1.2, 2.4), (7.5, -4.6, 2.4)],
        false,
    ),
    script(&[(7.5, -5.9, 3.6), (16.5, 5.9, 3.6)], false),
    script(
        &[
            (13.0, -3.6, 2.2),
            (15.1, -0.9, 2.2),
            (18.8, -0.9, 7.0),
            (20.0, -0.9, 7.0),
        ],
        false,
    ),
    script(
        &[(13.5, 2.0, 10.0), (18.5, 2.0, 3.5), (20.0, 2.0, 3.5)],
        true,
    ),
];

/// Both meet in the middle of the image at t = 5 s.
const CROSSING: [Script; 2] = [
    script(&[(0.0, -4.5, 4.0), (10.0, 4.5, 4.0)], false),
    script(&[(0.0, 6.0, 7.0), (10.0, -6.0, 7.0)], false),
];

impl Scenario {
    pub const ALL: [Scenario; 3] = [Scenario::Walk, Scenario::Distorted, Scenario::Crossing];

    pub fn name(self) -> &'static str {
        match self {
            Scenario::Walk => "walk",
            Scenario::Distorted => "distorted",
            Scenario::Crossing => "crossing",
        }
    }

    /// Length of the scenario in seconds.
    pub fn duration(self) -> f64 {
        match self {
            Scenario::Walk | Scenario::Distorted => 20.0,
            Scenario::Crossing => 10.0,
        }
    }

    pub fn scripts(self) -> &'static [Script] {
        match self {
            Scenario::Walk => &WALK,
            Scenario::Distorted => &DISTORTED,
            Scenario::Crossing => &CROSSING,
        }
    }

    /// A complete `[camera]` table: 640x480 mounted 1.6 m high looking 10 deg
    /// down. `Distorted` is a ~110 deg wide-angle lens with OpenCV radial and
    /// tangential distortion (k3 = 0 keeps the radial map monotonic across the
    /// whole image; a negative k3 would fold back before the raw corners).
    pub fn camera_toml(self) -> String {
        let lens = match self {
            Scenario::Walk | Scenario::Crossing => "fx = 600.0\nfy = 600.0\n".to_string(),
            Scenario::Distorted => "fx = 270.0\nfy = 270.0\ndistortion = { model = \"opencv\", \
                 coeffs = [-0.28, 0.08, 0.0005, -0.0003, 0.0] }\n"
                .to_string(),
        };
        format!(
            "[camera]\nwidth = 640\nheight = 480\n{lens}cx = 320.0\ncy = 240.0\n\
             height_m = 1.6\npitch_deg = 10.0\n"
        )
    }
}

impl std::fmt::Display for Scenario {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Scenario {
    type Err = String;
    fn from_str(s: &str) -> Result<Scenario, String> {
        Scenario::ALL
            .into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| {
                let names: Vec<_> = Scenario::ALL.iter().map(|c| c.name()).collect();
                format!(
                    "unknown scenario \"{s}\" (use one of: {})",
                    names.join(", ")
                )
            })
    }
}

/// Joint angles: gait at `phase` with amplitude `amp` (0 standing, 1 walking),
/// blended with arm gestures of weight `gesture` while standing.
pub(crate) fn angles(phase: f64, amp: f64, gesture: f64, t: f64, yaw: f64) -> [f64; NUM_DOFS] {
    use dof::*;
    let mut q = [0.0; NUM_DOFS];
    let s = phase.sin();
    let knee = |ph: f64| amp * (0.1 + 0.6 * (ph + 2.6).sin().max(0.0)) + (1.0 - amp) * 0.05;
    q[YAW] = yaw;
    q[PITCH] = 0.03 * amp;
    q[ROLL] = 0.03 * s * amp;
    q[SPINE] = 0.04 * amp + 0.02 * (2.0 * phase).sin() * amp;
    q[SPINE + 2] = 0.08 * s * amp;
    q[NECK] = 0.05 + 0.03 * (0.7 * t).sin();
    q[NECK + 2] = 0.1 * (0.4 * t).sin();
    q[L_HIP] = -0.35 * s * amp;
    q[R_HIP] = 0.35 * s * amp;
    q[L_KNEE] = knee(phase);
    q[R_KNEE] = knee(phase + PI);
    // Arms (shoulder flex, abduction, twist, elbow; left then right):
    // opposite-phase swing, blended into gestures when standing.
    let walk_l = [0.3 * s * amp, -0.12, 0.0, -0.3];
    let walk_r = [-0.3 * s * amp, 0.12, 0.0, -0.3];
    let wave = |period: f64, off: f64| 0.5 + 0.5 * (TAU * t / period + off).sin();
    let wave_l = [
        -0.3,
        -1.2 - 0.9 * wave(5.0, 0.0),
        0.2,
        -0.9 - 0.6 * (TAU * 1.2 * t).sin(),
    ];
    let wave_r = [
        -0.3 - 0.6 * wave(3.7, 1.0),
        0.2 + 0.3 * wave(4.3, 0.0),
        0.0,
        -0.7 - 0.5 * (TAU * t / 2.1).sin(),
    ];
    let g = gesture * (1.0 - amp);
    for (i, d) in [L_SHOULDER, L_SHOULDER + 1, L_SHOULDER + 2, L_ELBOW]
        .into_iter()
        .enumerate()
    {
        q[d] = (1.0 - g) * walk_l[i] + g * wave_l[i];
    }
    for (i, d) in [R_SHOULDER, R_SHOULDER + 1, R_SHOULDER + 2, R_ELBOW]
        .into_iter()
        .enumerate()
    {
        q[d] = (1.0 - g) * walk_r[i] + g * wave_r[i];
    }
    q[SPINE + 2] += g * 0.15 * (TAU * t / 6.0).sin();
    q[NECK + 2] += g * 0.3 * (TAU * t / 7.0).sin();
    clamp_to_limits(&mut q);
    q
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::DetPerson;
    use glam::{DVec2, DVec3};

    #[test]
    fn names_round_trip_and_cameras_parse() {
        for s in Scenario::ALL {
            assert_eq!(s.name().parse::<Scenario>(), Ok(s));
            let cfg = crate::config::Config::from_toml(&s.camera_toml(), s.name()).unwrap();
            assert_eq!((cfg.camera.width, cfg.camera.height), (640, 480));
            for p in s.scripts() {
                assert!(p.keys.windows(2).all(|w| w[1].0 > w[0].0), "{s}");
                assert!(p.keys[p.keys.len() - 1].0 <= s.duration());
            }
        }
        assert!("nope".parse::<Scenario>().unwrap_err().contains("walk"));
    }

    /// Per frame, the in-view truth persons as (gt_id, raw u of the root).
    fn in_view_u(scene: &Scene) -> Vec<Vec<(u32, f64)>> {
        let cam = scene.camera();
        let u = |p: &TruthPerson| cam.project_raw(DVec3::from_array(p.root)).x;
        let frames = scene.truth.iter().map(|t| {
            let live = t.persons.iter().filter(|p| p.in_view);
            live.map(|p| (p.gt_id, u(p))).collect()
        });
        frames.collect()
    }

    #[test]
    fn people_come_and_go_without_crossing() {
        for sc in Scenario::ALL {
            let scene = generate(sc, 3, 1.0);
            let frames = in_view_u(&scene);
            let counts: Vec<usize> = frames.iter().map(Vec::len).collect();
            let heights = scene
                .truth
                .iter()
                .flat_map(|t| t.persons.iter().map(|p| p.height_m));
            assert!(
                heights.into_iter().all(|h| (1.45..2.05).contains(&h)),
                "{sc}"
            );
            // Left/right order of each pair while both are in view.
            let mut order = std::collections::HashMap::new();
            let mut swaps = 0;
            for f in &frames {
                for &(a, ua) in f {
                    for &(b, ub) in f.iter().filter(|(b, _)| *b > a) {
                        let prev = order.insert((a, b), ua < ub);
                        swaps += usize::from(prev.is_some_and(|o| o != (ua < ub)));
                    }
                }
            }
            let max = *counts.iter().max().unwrap();
            if sc == Scenario::Crossing {
                assert_eq!((swaps, max), (1, 2));
                assert_eq!((counts[0], counts[150], counts[299]), (0, 2, 0));
                continue;
            }
            assert_eq!(swaps, 0, "{sc}: people cross in the image");
            assert!(
                max == 3 && counts.iter().all(|&c| c >= 1),
                "{sc}: {counts:?}"
            );
            // Everyone is in view at some point; people both enter and leave.
            for id in 1..=5 {
                let seen: Vec<bool> = (frames.iter())
                    .map(|f| f.iter().any(|(g, _)| *g == id))
                    .collect();
                assert!(seen.iter().any(|&s| s), "{sc}: person {id} never in view");
            }
            let changes = counts.windows(2).filter(|w| w[0] != w[1]).count();
            assert!(changes >= 4, "{sc}: {changes} count changes");
        }
    }

    #[test]
    fn detections_pass_the_reader() {
        use crate::formats::{DetectionReader, ImageSize};
        for sc in Scenario::ALL {
            for noise in [1.0, 2.5] {
                let scene = generate(sc, 9, noise);
                let text: Vec<String> = (scene.detections.iter())
                    .map(|f| serde_json::to_string(f).unwrap())
                    .collect();
                let text = text.join("\n");
                let size = Some(ImageSize {
                    width: 640,
                    height: 480,
                });
                let mut reader = DetectionReader::new(text.as_bytes(), sc.name(), size);
                let mut n = 0;
                while let Some(f) = reader.next_frame().unwrap() {
                    assert_eq!(f.persons.len(), scene.detections[n].persons.len());
                    n += 1;
                }
                assert_eq!(n, scene.detections.len());
            }
        }
    }

    #[test]
    fn the_nearer_person_occludes_the_farther() {
        let scene = generate(Scenario::Crossing, 4, 0.0);
        let cam = scene.camera();
        // Frame 150 (t = 5 s): both in the image centre; person 2 is behind.
        let confident = |frame: usize, id: u32| {
            let t = scene.truth[frame]
                .persons
                .iter()
                .find(|p| p.gt_id == id)
                .unwrap();
            let raw = t
                .keypoints3d
                .iter()
                .map(|k| cam.project_raw(DVec3::from_array(*k)));
            let raw: Vec<_> = raw.collect();
            let det = scene.detections[frame].persons.iter().find(|d| {
                d.keypoints
                    .iter()
                    .zip(&raw)
                    .any(|(k, r)| k[2] > 0.0 && k[0] == r.x && k[1] == r.y)
            });
            det.map_or(0, |d| d.keypoints.iter().filter(|k| k[2] >= 0.55).count())
        };
        assert_eq!((confident(100, 2), confident(150, 1)), (17, 17));
        assert!(confident(150, 2) <= 6, "{}", confident(150, 2));
    }

    #[test]
    fn deterministic_and_truth_independent_of_noise() {
        let a = generate(Scenario::Walk, 11, 1.0);
        let b = generate(Scenario::Walk, 11, 1.0);
        let c = generate(Scenario::Walk, 12, 1.0);
        let json = |s: &Scene| serde_json::to_string(&s.truth).unwrap();
        assert_eq!(a.detections, b.detections);
        assert_eq!(json(&a), json(&b));
        assert_ne!(a.detections, c.detections);
        assert_eq!(json(&a), json(&generate(Scenario::Walk, 11, 2.0)));
        assert_eq!((a.truth.len(), a.fps), (600, 30.0));
        for (i, (d, t)) in a.detections.iter().zip(&a.truth).enumerate() {
            assert!(d.frame == i as u64 && t.frame == i as u64 && d.t == t.t);
            assert_eq!((d.image.width, d.image.height), (640, 480));
        }
    }

    #[test]
    fn zero_noise_detections_are_exact_projections() {
        for sc in Scenario::ALL {
            let s = generate(sc, 5, 0.0);
            let cam = s.camera();
            for (d, t) in s.detections.iter().zip(&s.truth) {
                for p in t.persons.iter().filter(|p| p.in_view) {
                    let raw: Vec<DVec2> = p
                        .keypoints3d
                        .iter()
                        .map(|k| cam.project_raw(DVec3::from_array(*k)))
                        .collect();
                    let exact = |det: &DetPerson| {
                        let shown: Vec<_> = det
                            .keypoints
                            .iter()
                            .zip(&raw)
                            .filter(|(k, _)| k[2] > 0.0)
                            .collect();
                        shown.len() >= 4 && shown.iter().all(|(k, r)| k[0] == r.x && k[1] == r.y)
                    };
                    assert!(
                        d.persons.iter().any(exact),
                        "{sc} frame {} person {}",
                        t.frame,
                        p.gt_id
                    );
                }
                let live = t.persons.iter().filter(|p| p.in_view).count();
                assert!(
                    d.persons.len() >= live,
                    "no ghosts or drops can hide a person"
                );
            }
        }
    }

    #[test]
    fn truth_replayed_as_poses_scores_perfectly() {
        use crate::formats::{PoseFrame, PosePerson};
        let scene = generate(Scenario::Distorted, 2, 1.0);
        let frame = |t: &TruthFrame| {
            let live = t.persons.iter().filter(|p| p.in_view);
            let persons: Vec<PosePerson> = (live.map(|p| PosePerson {
                id: p.gt_id + 10,
                score: 0.9,
                height_m: p.height_m,
                root: p.root,
                keypoints3d: p.keypoints3d.clone(),
            }))
            .collect();
            PoseFrame {
                frame: t.frame,
                t: t.t,
                count: persons.len(),
                persons,
            }
        };
        let poses: Vec<PoseFrame> = scene.truth.iter().map(frame).collect();
        let r = evaluate(&scene.camera(), &scene.truth, &poses);
        assert!(
            r.recall == 1.0 && r.precision == 1.0 && r.count_accuracy == 1.0,
            "{r}"
        );
        assert!(
            r.mpjpe_mm < 1e-9 && r.accel_err < 1e-6 && r.id_switches == 0,
            "{r}"
        );
    }
}
