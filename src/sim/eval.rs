//! Benchmark metrics: scores a poses stream against scene ground truth. Owns
//! the per-frame one-to-one matching of in-view truth persons to predicted
//! persons (2D body-joint distance, gated at half the person's 2D height) and
//! every metric of [`Report`]: person count, recall/precision, root-aligned
//! and Procrustes-aligned MPJPE, root and height errors, ID switches and
//! acceleration error; and the upper body's own figures, for people whose
//! lower body is never seen (a car's occupants): the MPJPE of the head and
//! arms aligned at the shoulder centre, and that centre's error.
//! Keypoints a scene's fixed occluders hide (`TruthPerson::hidden`) do not
//! take part in matching: a prediction is matched on what could be seen.
//!
//! Means over an empty set are NaN (printed as "n/a"). Frames are aligned by
//! index; if the two streams differ in length the common prefix is scored and
//! both lengths are recorded.

use super::scene::{TruthFrame, TruthPerson};
use crate::camera::Camera;
use crate::coco::{self, BODY_JOINTS, NUM_KEYPOINTS};
use crate::formats::{PoseFrame, PosePerson};
use crate::track::assign::Assigner;
use glam::DVec3;
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;
use std::collections::HashMap;
use std::fmt;

const J: usize = BODY_JOINTS.len();

/// The upper body: the nose (the head), shoulders, elbows and wrists.
pub const UPPER_BODY: [usize; 7] = [
    coco::NOSE,
    coco::LEFT_SHOULDER,
    coco::RIGHT_SHOULDER,
    coco::LEFT_ELBOW,
    coco::RIGHT_ELBOW,
    coco::LEFT_WRIST,
    coco::RIGHT_WRIST,
];

#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Frames scored (the common prefix of truth and poses).
    pub frames: usize,
    pub truth_frames: usize,
    pub pose_frames: usize,
    /// Fraction of frames whose pose count equals the in-view truth count.
    pub count_accuracy: f64,
    pub count_mae: f64,
    /// In-view truth person-frames, predicted person-frames, matched pairs.
    pub truth_persons: usize,
    pub predictions: usize,
    pub matched: usize,
    pub recall: f64,
    pub precision: f64,
    /// Root-aligned MPJPE over the 12 body joints, millimetres.
    pub mpjpe_mm: f64,
    /// Root-aligned error of each of the 12 body joints (coco::BODY_JOINTS order), mm.
    pub joint_err_mm: [f64; J],
    /// MPJPE after similarity Procrustes alignment, millimetres.
    pub pa_mpjpe_mm: f64,
    pub root_err_m: f64,
    /// Mean root error as a percentage of the truth root depth.
    pub root_err_pct: f64,
    pub id_switches: u32,
    /// Person-frames of a second track: unmatched predictions that would
    /// match (cost within the gate) a person another prediction matched.
    pub duplicates: usize,
    /// Mean joint acceleration error, m/s^2.
    pub accel_err: f64,
    pub height_err_m: f64,
    /// The pose errors of each kind of motion in the scene (truth
    /// persons' `motion`), by name.
    pub per_motion: Vec<MotionScore>,
    /// MPJPE over [`UPPER_BODY`] aligned at the shoulder centre, mm.
    pub upper_mpjpe_mm: f64,
    /// Absolute error of the shoulder centre, m, and as a percentage of
    /// its truth depth.
    pub shoulder_err_m: f64,
    pub shoulder_err_pct: f64,
}

/// The pose errors of the persons doing one kind of motion.
#[derive(Clone, Debug, Serialize)]
pub struct MotionScore {
    pub motion: String,
    pub truth_persons: usize,
    pub matched: usize,
    pub recall: f64,
    pub mpjpe_mm: f64,
    pub pa_mpjpe_mm: f64,
    pub root_err_m: f64,
    pub root_err_pct: f64,
    pub height_err_m: f64,
    pub joint_err_mm: [f64; J],
    pub upper_mpjpe_mm: f64,
    pub shoulder_err_m: f64,
    pub shoulder_err_pct: f64,
}

/// Error sums over matched pairs, and the persons they are of.
#[derive(Default)]
struct Sums {
    truth: usize,
    matched: usize,
    mpjpe: f64,
    pa: f64,
    root: f64,
    root_pct: f64,
    height: f64,
    joints: [f64; J],
    upper: f64,
    shoulder: f64,
    shoulder_pct: f64,
}

impl Sums {
    fn add(&mut self, t: &TruthPerson, p: &PosePerson) {
        // Matched pairs have well-formed joints (the cost was finite).
        let tj = joints(&t.keypoints3d).unwrap();
        let pj = joints(&p.keypoints3d).unwrap();
        let (rt, rp) = (mid_hip(&t.keypoints3d), mid_hip(&p.keypoints3d));
        let (ta, pa) = (tj.map(|v| v - rt), pj.map(|v| v - rp));
        self.matched += 1;
        self.mpjpe += mean_dist(&ta, &pa) * 1000.0;
        for j in 0..J {
            self.joints[j] += ta[j].distance(pa[j]) * 1000.0;
        }
        self.pa += procrustes_error(&pj, &tj) * 1000.0;
        let root_err = v3(&p.root).distance(v3(&t.root));
        self.root += root_err;
        self.root_pct += root_err / t.root[2] * 100.0;
        self.height += (p.height_m - t.height_m).abs();
        let (st, sp) = (mid_shoulder(&t.keypoints3d), mid_shoulder(&p.keypoints3d));
        let upper = UPPER_BODY.iter().map(|&k| {
            let (a, b) = (v3(&t.keypoints3d[k]) - st, v3(&p.keypoints3d[k]) - sp);
            a.distance(b)
        });
        self.upper += upper.sum::<f64>() / UPPER_BODY.len() as f64 * 1000.0;
        self.shoulder += sp.distance(st);
        self.shoulder_pct += sp.distance(st) / st.z * 100.0;
    }

    fn score(&self, motion: &str) -> MotionScore {
        let m = self.matched;
        MotionScore {
            motion: motion.to_string(),
            truth_persons: self.truth,
            matched: m,
            recall: mean(m as f64, self.truth),
            mpjpe_mm: mean(self.mpjpe, m),
            pa_mpjpe_mm: mean(self.pa, m),
            root_err_m: mean(self.root, m),
            root_err_pct: mean(self.root_pct, m),
            height_err_m: mean(self.height, m),
            joint_err_mm: self.joints.map(|v| mean(v, m)),
            upper_mpjpe_mm: mean(self.upper, m),
            shoulder_err_m: mean(self.shoulder, m),
            shoulder_err_pct: mean(self.shoulder_pct, m),
        }
    }
}

fn v3(a: &[f64; 3]) -> DVec3 {
    DVec3::from_array(*a)
}

/// The 12 body joints of a COCO-17 set, or None if malformed / not finite.
fn joints(kp: &[[f64; 3]]) -> Option<[DVec3; J]> {
    let ok = kp.len() == NUM_KEYPOINTS && kp.iter().flatten().all(|v| v.is_finite());
    ok.then(|| BODY_JOINTS.map(|k| v3(&kp[k])))
}

/// The middle of keypoints `a` and `b` of a COCO-17 set (whose joints are
/// known to be well formed).
fn mid(kp: &[[f64; 3]], a: usize, b: usize) -> DVec3 {
    (v3(&kp[a]) + v3(&kp[b])) * 0.5
}

fn mid_hip(kp: &[[f64; 3]]) -> DVec3 {
    mid(kp, coco::LEFT_HIP, coco::RIGHT_HIP)
}

fn mid_shoulder(kp: &[[f64; 3]]) -> DVec3 {
    mid(kp, coco::LEFT_SHOULDER, coco::RIGHT_SHOULDER)
}

fn mean_dist(a: &[DVec3; J], b: &[DVec3; J]) -> f64 {
    a.iter().zip(b).map(|(p, q)| p.distance(*q)).sum::<f64>() / J as f64
}

/// Matching cost of a truth person and a prediction: mean pixel distance of
/// the projected body joints the camera could see (all if fewer than three)
/// divided by the gate (half the truth 2D height); pairs costing more than
/// 1 are not allowed.
fn cost(cam: &Camera, t: &TruthPerson, p: &PosePerson) -> f64 {
    let (Some(tj), Some(pj)) = (joints(&t.keypoints3d), joints(&p.keypoints3d)) else {
        return f64::INFINITY;
    };
    let front = |v: &[DVec3; J]| v.iter().all(|p| p.z > 1e-6);
    let (mut top, mut bottom) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in t.keypoints3d.iter().map(v3).filter(|p| p.z > 1e-6) {
        (top, bottom) = (top.min(cam.project(p).y), bottom.max(cam.project(p).y));
    }
    let h2d = bottom - top;
    if !(front(&tj) && front(&pj) && h2d > 0.0) {
        return f64::INFINITY;
    }
    let seen = |j: &usize| !t.hidden.contains(&BODY_JOINTS[*j]);
    let all = (0..J).filter(seen).count() < 3;
    let (mut px, mut n) = (0.0, 0);
    for j in (0..J).filter(|j| all || seen(j)) {
        px += cam.project(tj[j]).distance(cam.project(pj[j]));
        n += 1;
    }
    px / n as f64 / (0.5 * h2d)
}

/// Mean joint error after the similarity transform (scale, rotation,
/// translation; Umeyama, reflections excluded) best mapping `pred` onto `truth`.
pub fn procrustes_error(pred: &[DVec3; J], truth: &[DVec3; J]) -> f64 {
    let n = J as f64;
    let mp = pred.iter().sum::<DVec3>() / n;
    let mt = truth.iter().sum::<DVec3>() / n;
    let vec = |v: DVec3| Vector3::new(v.x, v.y, v.z);
    let mut cov = Matrix3::zeros();
    let mut var = 0.0;
    for (p, t) in pred.iter().zip(truth) {
        cov += vec(*t - mt) * vec(*p - mp).transpose();
        var += (*p - mp).length_squared();
    }
    if var < 1e-18 {
        return truth.iter().map(|t| t.distance(mt)).sum::<f64>() / n;
    }
    let svd = cov.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return f64::NAN;
    };
    let sv = svd.singular_values;
    let mut s = Vector3::new(1.0, 1.0, 1.0);
    if (u * vt).determinant() < 0.0 {
        let k = sv.imin(); // flip the direction of the smallest singular value
        s[k] = -1.0;
    }
    let r = u * Matrix3::from_diagonal(&s) * vt;
    let scale = sv.dot(&s) / var;
    let err = pred.iter().zip(truth).map(|(p, t)| {
        let a = r * vec(*p - mp) * scale;
        (DVec3::new(a.x, a.y, a.z) + mt).distance(*t)
    });
    err.sum::<f64>() / n
}

/// The mean of `n` values summing to `sum`; NaN (0 / 0) for none.
fn mean(sum: f64, n: usize) -> f64 {
    sum / n as f64
}

/// Scores `poses` against `truth` (frames aligned by index).
pub fn evaluate(camera: &Camera, truth: &[TruthFrame], poses: &[PoseFrame]) -> Report {
    let n = truth.len().min(poses.len());
    let mut assigner = Assigner::new(8);
    let mut matches: Vec<Vec<(usize, usize)>> = Vec::with_capacity(n);
    let (mut count_ok, mut count_abs) = (0usize, 0usize);
    let (mut n_truth, mut n_pred, mut duplicates) = (0usize, 0usize, 0usize);
    let mut all = Sums::default();
    let mut by_motion: std::collections::BTreeMap<&str, Sums> = Default::default();
    for (tf, pf) in truth.iter().zip(poses).take(n) {
        let live: Vec<usize> = (0..tf.persons.len())
            .filter(|&j| tf.persons[j].in_view)
            .collect();
        let preds = &pf.persons;
        count_ok += usize::from(preds.len() == live.len());
        count_abs += preds.len().abs_diff(live.len());
        n_truth += live.len();
        n_pred += preds.len();
        for &ti in &live {
            by_motion.entry(&tf.persons[ti].motion).or_default().truth += 1;
        }
        if live.len().max(preds.len()) > assigner.capacity() {
            assigner = Assigner::new(live.len().max(preds.len()));
        }
        let costs: Vec<f64> = (live.iter())
            .flat_map(|&ti| preds.iter().map(move |p| (ti, p)))
            .map(|(ti, p)| cost(camera, &tf.persons[ti], p))
            .collect();
        let rows = assigner.solve(&costs, live.len(), preds.len(), 1.0);
        let m: Vec<(usize, usize)> = (rows.iter().enumerate())
            .filter_map(|(r, c)| c.map(|c| (live[r], c)))
            .collect();
        let row_of = |ti: usize| live.iter().position(|&t| t == ti).expect("live");
        duplicates += (0..preds.len())
            .filter(|&pi| m.iter().all(|&(_, q)| q != pi))
            .filter(|&pi| (m.iter()).any(|&(ti, _)| costs[row_of(ti) * preds.len() + pi] <= 1.0))
            .count();
        for &(ti, pi) in &m {
            let (t, p) = (&tf.persons[ti], &preds[pi]);
            all.add(t, p);
            by_motion
                .get_mut(t.motion.as_str())
                .expect("counted")
                .add(t, p);
        }
        matches.push(m);
    }
    let matched: usize = matches.iter().map(Vec::len).sum();
    let gt = |i: usize, ti: usize| truth[i].persons[ti].gt_id;
    let pid = |i: usize, pi: usize| poses[i].persons[pi].id;

    let mut id_switches = 0;
    let mut last: HashMap<u32, u32> = HashMap::new();
    for (i, m) in matches.iter().enumerate() {
        for &(ti, pi) in m {
            let (g, p) = (gt(i, ti), pid(i, pi));
            id_switches += u32::from(last.insert(g, p).is_some_and(|prev| prev != p));
        }
    }

    let (mut accel_sum, mut accel_n) = (0.0, 0usize);
    for i in 1..n.saturating_sub(1) {
        let dt = (truth[i + 1].t - truth[i - 1].t) / 2.0;
        if dt.is_nan() || dt <= 0.0 {
            continue;
        }
        for &(ti, pi) in &matches[i] {
            let (g, id) = (gt(i, ti), pid(i, pi));
            let find = |k: usize| {
                matches[k]
                    .iter()
                    .find(|&&(t, p)| gt(k, t) == g && pid(k, p) == id)
            };
            let (Some(&(t0, p0)), Some(&(t2, p2))) = (find(i - 1), find(i + 1)) else {
                continue;
            };
            let tj = |k: usize, t: usize| joints(&truth[k].persons[t].keypoints3d).unwrap();
            let pj = |k: usize, p: usize| joints(&poses[k].persons[p].keypoints3d).unwrap();
            let (ta, tb, tc) = (tj(i - 1, t0), tj(i, ti), tj(i + 1, t2));
            let (pa, pb, pc) = (pj(i - 1, p0), pj(i, pi), pj(i + 1, p2));
            let second =
                |a: [DVec3; J], b: [DVec3; J], c: [DVec3; J], j: usize| a[j] - 2.0 * b[j] + c[j];
            let err = (0..J).map(|j| (second(pa, pb, pc, j) - second(ta, tb, tc, j)).length());
            accel_sum += err.sum::<f64>() / J as f64 / (dt * dt);
            accel_n += 1;
        }
    }

    all.truth = n_truth;
    let overall = all.score("");
    Report {
        frames: n,
        truth_frames: truth.len(),
        pose_frames: poses.len(),
        count_accuracy: mean(count_ok as f64, n),
        count_mae: mean(count_abs as f64, n),
        truth_persons: n_truth,
        predictions: n_pred,
        matched,
        recall: mean(matched as f64, n_truth),
        precision: mean(matched as f64, n_pred),
        mpjpe_mm: overall.mpjpe_mm,
        joint_err_mm: overall.joint_err_mm,
        pa_mpjpe_mm: overall.pa_mpjpe_mm,
        root_err_m: overall.root_err_m,
        root_err_pct: overall.root_err_pct,
        id_switches,
        duplicates,
        accel_err: mean(accel_sum, accel_n),
        height_err_m: overall.height_err_m,
        per_motion: (by_motion.iter()).map(|(k, v)| v.score(k)).collect(),
        upper_mpjpe_mm: overall.upper_mpjpe_mm,
        shoulder_err_m: overall.shoulder_err_m,
        shoulder_err_pct: overall.shoulder_err_pct,
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = |x: f64, digits: usize| match x.is_finite() {
            true => format!("{x:.digits$}"),
            false => "n/a".to_string(),
        };
        let (m, w) = (self.matched, 16);
        let (tf, pf) = (self.truth_frames, self.pose_frames);
        writeln!(f, "{:w$}{} (truth {tf}, poses {pf})", "frames", self.frames)?;
        writeln!(f, "{:w$}{}", "count accuracy", v(self.count_accuracy, 4))?;
        writeln!(f, "{:w$}{}", "count MAE", v(self.count_mae, 4))?;
        let (r, tp) = (v(self.recall, 4), self.truth_persons);
        writeln!(f, "{:w$}{r} ({m} of {tp} in-view persons)", "recall")?;
        let (p, np) = (v(self.precision, 4), self.predictions);
        writeln!(f, "{:w$}{p} ({m} of {np} predictions)", "precision")?;
        writeln!(f, "{:w$}{} mm (root-aligned)", "MPJPE", v(self.mpjpe_mm, 1))?;
        let per_joint: Vec<String> = (coco::BODY_JOINTS.iter().zip(self.joint_err_mm))
            .map(|(&k, e)| format!("{} {}", coco::NAMES[k], v(e, 0)))
            .collect();
        writeln!(f, "{:w$}{}", "per joint mm", per_joint.join(", "))?;
        writeln!(f, "{:w$}{} mm", "PA-MPJPE", v(self.pa_mpjpe_mm, 1))?;
        let (u, sh) = (v(self.upper_mpjpe_mm, 1), v(self.shoulder_err_m, 3));
        let shp = v(self.shoulder_err_pct, 2);
        writeln!(
            f,
            "{:w$}{u} mm (head and arms at the shoulder centre), shoulder centre {sh} m ({shp} % of depth)",
            "upper body"
        )?;
        let (e, pct) = (v(self.root_err_m, 3), v(self.root_err_pct, 2));
        writeln!(f, "{:w$}{e} m ({pct} % of depth)", "root error")?;
        writeln!(f, "{:w$}{}", "ID switches", self.id_switches)?;
        writeln!(
            f,
            "{:w$}{} (person-frames of a second track on someone tracked)",
            "duplicates", self.duplicates
        )?;
        writeln!(f, "{:w$}{} m/s^2", "accel error", v(self.accel_err, 2))?;
        writeln!(f, "{:w$}{} m", "height error", v(self.height_err_m, 3))?;
        if self.per_motion.len() > 1 {
            for s in &self.per_motion {
                let (mp, root) = (v(s.mpjpe_mm, 1), v(s.root_err_pct, 2));
                let (n, r) = (s.truth_persons, v(s.recall, 3));
                let name = format!("  {}", s.motion);
                writeln!(
                    f,
                    "{name:w$}MPJPE {mp} mm, root {root} % of depth, recall {r} of {n}"
                )?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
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

    /// Scores predictions made from the truth (id = gt_id) after `edit`
    /// (which returns false to drop the person).
    fn score(truth: &[TruthFrame], edit: impl Fn(usize, &mut PosePerson) -> bool) -> Report {
        let frame = |(i, tf): (usize, &TruthFrame)| {
            let persons: Vec<PosePerson> = (tf.persons.iter())
                .filter_map(|t| {
                    let (id, score, height_m, root) = (t.gt_id, 0.9, t.height_m, t.root);
                    let keypoints3d = t.keypoints3d.as_slice().try_into().unwrap();
                    let mut p = PosePerson {
                        id,
                        score,
                        height_m,
                        height_sd_m: 0.0,
                        root,
                        keypoints3d,
                        keypoints_conf: [0.9; 17],
                        t_first_seen: 0.0,
                    };
                    edit(i, &mut p).then_some(p)
                })
                .collect();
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
    fn a_second_track_on_a_tracked_person_is_a_duplicate() {
        let mut t = truth();
        // Person 1 tracked twice in frames 3..6: the copy 5 cm off.
        let poses: Vec<PoseFrame> = (t.iter().enumerate())
            .map(|(i, tf)| {
                let mut persons: Vec<PosePerson> = (tf.persons.iter())
                    .map(|p| PosePerson {
                        id: p.gt_id,
                        score: 0.9,
                        height_m: p.height_m,
                        height_sd_m: 0.0,
                        root: p.root,
                        keypoints3d: p.keypoints3d.as_slice().try_into().unwrap(),
                        keypoints_conf: [0.9; 17],
                        t_first_seen: 0.0,
                    })
                    .collect();
                if (3..6).contains(&i) {
                    let mut copy = persons[0].clone();
                    copy.id = 9;
                    copy.keypoints3d.iter_mut().for_each(|k| k[0] += 0.05);
                    persons.push(copy);
                }
                PoseFrame {
                    frame: tf.frame,
                    t: tf.t,
                    count: persons.len(),
                    persons,
                }
            })
            .collect();
        let cam = Camera::pinhole(640, 480, 600.0, 600.0, 320.0, 240.0);
        let r = evaluate(&cam, &t, &poses);
        assert_eq!((r.duplicates, r.id_switches, r.matched), (3, 0, 20), "{r}");
        assert!(r.to_string().contains("duplicates      3"), "{r}");
        // A person who is not tracked makes a near prediction no duplicate.
        t.iter_mut().for_each(|f| f.persons[0].in_view = false);
        let r = evaluate(&cam, &t, &poses);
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
}
