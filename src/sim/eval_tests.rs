//! Tests of `sim::eval`: each metric moves when, and only when, its
//! error is made, on predictions built from the truth.

use super::*;
use crate::body::{skeleton::dof, BodyDims, Pose, Skeleton, NUM_DOFS};
use glam::DMat3;

/// Two people drifting sideways (and accelerating) at 4 m and 6 m for
/// 10 frames at 30 fps, the left elbow bending.
fn truth() -> Vec<TruthFrame> {
    let skel = Skeleton::new(BodyDims::from_stature(1.7));
    let mut pose = Pose::default();
    let person = |f: u64, id: u32, x: f64, z: f64, pose: &mut Pose| {
        let mut q = [0.0; NUM_DOFS];
        let root = DVec3::new(x + 0.04 * f as f64, 0.3 + 0.01 * (f * f) as f64, z);
        q[..3].copy_from_slice(&root.to_array());
        q[dof::L_ELBOW] = -0.1 * f as f64;
        skel.forward(&q, pose);
        let keypoints3d = (0..17).map(|k| skel.site(pose, k).to_array()).collect();
        let (height_m, root, in_view) = (1.7, root.to_array(), true);
        TruthPerson {
            gt_id: id,
            height_m,
            root,
            keypoints3d,
            in_view,
            motion: ["walk", "dance"][id as usize - 1].into(),
            hidden: Vec::new(),
        }
    };
    let frame = |f: u64| {
        let persons = vec![
            person(f, 1, -1.0, 4.0, &mut pose),
            person(f, 2, 1.5, 6.0, &mut pose),
        ];
        TruthFrame {
            frame: f,
            t: f as f64 / 30.0,
            persons,
        }
    };
    (0..10).map(frame).collect()
}

/// The prediction that is exactly truth person `t` (id = gt_id).
fn pose_of(t: &TruthPerson) -> PosePerson {
    t.as_pose(t.gt_id)
}

/// Scores the predictions `persons_of` makes for each truth frame (by index).
fn score_with(
    truth: &[TruthFrame],
    persons_of: impl Fn(usize, &TruthFrame) -> Vec<PosePerson>,
) -> Report {
    let frame = |(i, tf): (usize, &TruthFrame)| {
        let persons = persons_of(i, tf);
        PoseFrame {
            frame: tf.frame,
            t: tf.t,
            count: persons.len(),
            persons,
        }
    };
    let poses: Vec<PoseFrame> = truth.iter().enumerate().map(frame).collect();
    evaluate(
        &Camera::pinhole(640, 480, 600.0, 600.0, 320.0, 240.0),
        truth,
        &poses,
    )
}

/// Scores predictions made from the truth (id = gt_id) after `edit`
/// (which returns false to drop the person).
fn score(truth: &[TruthFrame], edit: impl Fn(usize, &mut PosePerson) -> bool) -> Report {
    score_with(truth, |i, tf| {
        (tf.persons.iter())
            .filter_map(|t| {
                let mut p = pose_of(t);
                edit(i, &mut p).then_some(p)
            })
            .collect()
    })
}

fn near(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

#[test]
fn perfect_predictions_score_perfectly() {
    let r = score(&truth(), |_, _| true);
    assert_eq!((r.frames, r.matched, r.id_switches), (10, 20, 0));
    assert!(near(r.count_accuracy, 1.0) && near(r.count_mae, 0.0));
    assert!(near(r.recall, 1.0) && near(r.precision, 1.0));
    assert!(r.mpjpe_mm < 1e-9 && r.pa_mpjpe_mm < 1e-6 && r.root_err_m < 1e-12);
    assert!(r.accel_err < 1e-9 && r.height_err_m < 1e-12, "{r}");
}

#[test]
fn offsets_show_in_the_right_metric() {
    let t = truth();
    let d = DVec3::new(0.1, -0.05, 0.2);
    let shift = |a: &mut [f64; 3]| *a = (v3(a) + d).to_array();
    let r = score(&t, |_, p| {
        p.keypoints3d.iter_mut().for_each(shift);
        shift(&mut p.root);
        true
    });
    assert!(r.mpjpe_mm < 1e-9 && near(r.root_err_m, d.length()), "{r}");
    assert!(near(
        r.root_err_pct,
        (d.length() / 4.0 + d.length() / 6.0) * 50.0
    ));
    let r = score(&t, |_, p| {
        p.keypoints3d[coco::LEFT_WRIST][0] += 0.010;
        p.height_m += 0.05;
        true
    });
    let wrist = coco::BODY_JOINTS
        .iter()
        .position(|&k| k == coco::LEFT_WRIST)
        .unwrap();
    assert!(near(r.joint_err_mm[wrist], 10.0), "{r}");
    assert!(
        (0..J)
            .filter(|&j| j != wrist)
            .all(|j| r.joint_err_mm[j] < 1e-9),
        "{r}"
    );
    assert!(
        near(r.mpjpe_mm, 10.0 / 12.0) && near(r.root_err_m, 0.0),
        "{r}"
    );
    assert!(near(r.height_err_m, 0.05) && r.accel_err < 1e-9);
}

#[test]
fn procrustes_removes_scale_rotation_and_translation() {
    let t = truth();
    let rot = DMat3::from_axis_angle(DVec3::new(0.3, 1.0, -0.2).normalize(), 0.25);
    let r = score(&t, |_, p| {
        let c = v3(&p.root);
        for k in &mut p.keypoints3d {
            *k = (c + rot * (v3(k) - c) * 1.1 + DVec3::new(0.05, 0.0, 0.1)).to_array();
        }
        true
    });
    assert_eq!(r.matched, 20);
    assert!(r.mpjpe_mm > 10.0 && r.pa_mpjpe_mm < 1e-6, "{r}");
    // A mirrored (non-planar: bent elbow) skeleton is not a rotation of it.
    let tj = joints(&t[9].persons[0].keypoints3d).unwrap();
    let mirrored = tj.map(|v| DVec3::new(-v.x, v.y, v.z));
    assert!(procrustes_error(&mirrored, &tj) > 0.01);
}

#[test]
fn id_change_and_missing_person() {
    let t = truth();
    let r = score(&t, |i, p| {
        p.id += 6 * u32::from(p.id == 1 && i >= 5);
        true
    });
    assert_eq!(r.id_switches, 1);
    // Person 2 missed in 4 of 10 frames.
    let r = score(&t, |i, p| p.id != 2 || i >= 4);
    assert!(near(r.count_accuracy, 0.6) && near(r.count_mae, 0.4), "{r}");
    assert!(near(r.recall, 16.0 / 20.0) && near(r.precision, 1.0));
    // A prediction 1 m off is not matched: one false positive, one miss.
    let r = score(&t, |i, p| {
        if i == 0 && p.id == 1 {
            p.keypoints3d.iter_mut().for_each(|k| k[0] += 1.0);
        }
        true
    });
    assert_eq!((r.matched, r.predictions, r.truth_persons), (19, 20, 20));
    assert_eq!(r.duplicates, 0, "1 m off is no second track");
}

#[test]
fn a_poor_track_of_a_missed_person_is_no_duplicate() {
    // Persons x predictions; person 0 matched by prediction 0, person 1
    // by none. Prediction 1 lies within the gate of person 0 only: a
    // second track. Prediction 2 is within it too, but nearer person 1.
    let costs = [0.1, 0.8, 0.9, 5.0, 1.5, 0.6];
    assert_eq!(duplicates_in(&costs, &[Some(0), None], 3), 1);
    // With person 1 matched by prediction 2, prediction 1 stays one.
    assert_eq!(duplicates_in(&costs, &[Some(0), Some(2)], 3), 1);
    // Beyond the gate nothing is a duplicate.
    let far = [0.1, 1.2, 5.0, 5.0];
    assert_eq!(duplicates_in(&far, &[Some(0), None], 2), 0);
}

#[test]
fn a_second_track_on_a_tracked_person_is_a_duplicate() {
    let mut t = truth();
    // Person 1 tracked twice in frames 3..6: the copy 5 cm off.
    let twice = |i: usize, tf: &TruthFrame| {
        let mut persons: Vec<PosePerson> = (tf.persons.iter()).map(pose_of).collect();
        if (3..6).contains(&i) {
            let mut copy = persons[0].clone();
            copy.id = 9;
            copy.keypoints3d.iter_mut().for_each(|k| k[0] += 0.05);
            persons.push(copy);
        }
        persons
    };
    let r = score_with(&t, twice);
    assert_eq!((r.duplicates, r.id_switches, r.matched), (3, 0, 20), "{r}");
    assert!(r.to_string().contains("duplicates      3"), "{r}");
    // With that person out of view (not scored), the copies near them lie
    // beyond the gate of everyone scored: no duplicate.
    t.iter_mut().for_each(|f| f.persons[0].in_view = false);
    let r = score_with(&t, twice);
    assert_eq!(r.duplicates, 0, "{r}");
}

#[test]
fn each_motion_is_scored_apart() {
    // Person 1 walks, person 2 dances; the dancer's wrist is 10 mm off,
    // and the dancer is missed in the first 5 frames.
    let r = score(&truth(), |i, p| {
        if p.id == 2 {
            p.keypoints3d[coco::LEFT_WRIST][1] += 0.010;
        }
        p.id == 1 || i >= 5
    });
    let names: Vec<&str> = r.per_motion.iter().map(|m| m.motion.as_str()).collect();
    assert_eq!(names, ["dance", "walk"]);
    let (dance, walk) = (&r.per_motion[0], &r.per_motion[1]);
    assert_eq!((walk.truth_persons, walk.matched), (10, 10));
    assert_eq!((dance.truth_persons, dance.matched), (10, 5));
    assert!(near(dance.recall, 0.5) && near(walk.recall, 1.0));
    assert!(
        walk.mpjpe_mm < 1e-9 && near(dance.mpjpe_mm, 10.0 / 12.0),
        "{r}"
    );
    assert!(near(r.mpjpe_mm, 5.0 * (10.0 / 12.0) / 15.0));
    let text = r.to_string();
    assert!(
        text.contains("  dance") && text.contains("recall 0.500 of 10"),
        "{text}"
    );
}

#[test]
fn the_upper_body_is_scored_at_the_shoulder_centre() {
    let t = truth();
    let d = DVec3::new(0.1, -0.05, 0.2);
    let shift = |a: &mut [f64; 3]| *a = (v3(a) + d).to_array();
    let r = score(&t, |_, p| {
        p.keypoints3d.iter_mut().for_each(shift);
        p.keypoints3d[coco::RIGHT_WRIST][2] += 0.014;
        true
    });
    assert!(near(r.upper_mpjpe_mm, 14.0 / 7.0), "{r}");
    assert!(near(r.shoulder_err_m, d.length()), "{r}");
    let pct = (d.length() / t[0].persons[0].keypoints3d[5][2]) * 100.0;
    assert!((r.shoulder_err_pct - pct).abs() < 2.0, "{r}");
    // A shoulder 20 mm off moves the centre by 10 mm and every
    // upper-body point with it, but for itself.
    let r = score(&t, |_, p| {
        p.keypoints3d[coco::LEFT_SHOULDER][0] += 0.020;
        true
    });
    assert!(near(r.shoulder_err_m, 0.010), "{r}");
    assert!(near(r.upper_mpjpe_mm, 10.0), "{r}");
    assert!(r.per_motion.iter().all(|m| near(m.shoulder_err_m, 0.010)));
}

#[test]
fn hidden_joints_take_no_part_in_matching() {
    // Legs 3 m off: unmatched, unless the truth's legs are hidden.
    let legs_off = |_: usize, p: &mut PosePerson| {
        (11..17).for_each(|k| p.keypoints3d[k][0] += 3.0);
        true
    };
    assert_eq!(score(&truth(), legs_off).matched, 0);
    let mut t = truth();
    for p in t.iter_mut().flat_map(|f| f.persons.iter_mut()) {
        p.hidden = (11..17).collect();
    }
    let r = score(&t, legs_off);
    assert_eq!(r.matched, 20, "{r}");
    assert!(r.upper_mpjpe_mm < 1e-9 && r.mpjpe_mm > 100.0, "{r}");
}

#[test]
fn lengths_differ_and_display() {
    let t = truth();
    let r = score(&t[..6], |_, _| true);
    let cam = Camera::pinhole(640, 480, 600.0, 600.0, 320.0, 240.0);
    let empty_frame = |f: u64| PoseFrame {
        frame: f,
        t: f as f64 / 30.0,
        count: 0,
        persons: vec![],
    };
    let poses: Vec<PoseFrame> = (0..6).map(empty_frame).collect();
    let short = evaluate(&cam, &t, &poses);
    assert_eq!(
        (short.frames, short.truth_frames, short.pose_frames),
        (6, 10, 6)
    );
    assert!(near(short.recall, 0.0) && short.mpjpe_mm.is_nan());
    let empty = evaluate(&cam, &[], &[]);
    assert!(empty.mpjpe_mm.is_nan() && empty.frames == 0);
    let text = format!("{r}\n{empty}");
    for label in [
        "count accuracy",
        "PA-MPJPE",
        "ID switches",
        "accel error",
        "upper body",
        "n/a",
    ] {
        assert!(text.contains(label), "{text}");
    }
}
