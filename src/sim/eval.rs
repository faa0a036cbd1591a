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
    /// Person-frames of a second track: unmatched predictions within the
    /// gate of a person another prediction matched, and nearer to one than
    /// to any person left unmatched.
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

/// The matching cost above which a prediction is not that person.
const GATE: f64 = 1.0;

fn mean_dist(a: &[DVec3; J], b: &[DVec3; J]) -> f64 {
    a.iter().zip(b).map(|(p, q)| p.distance(*q)).sum::<f64>() / J as f64
}

/// Matching cost of a truth person and a prediction: mean pixel distance of
/// the projected body joints the camera could see (all if fewer than three)
/// divided by half the truth 2D height; pairs costing more than GATE are
/// not allowed.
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

/// The unmatched predictions of one frame that are second tracks: within
/// the gate of a matched person and nearer to one than to any person left
/// unmatched (a poor track of someone missed is no duplicate). `costs` is
/// persons x predictions, `rows` each person's matched prediction.
fn duplicates_in(costs: &[f64], rows: &[Option<usize>], n_pred: usize) -> usize {
    let nearest = |pi: usize, matched: bool| {
        (rows.iter().enumerate())
            .filter(|(_, c)| c.is_some() == matched)
            .map(|(r, _)| costs[r * n_pred + pi])
            .fold(f64::INFINITY, f64::min)
    };
    (0..n_pred)
        .filter(|&pi| !rows.contains(&Some(pi)))
        .filter(|&pi| {
            let twin = nearest(pi, true);
            twin <= GATE && twin < nearest(pi, false)
        })
        .count()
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
        let rows = assigner.solve(&costs, live.len(), preds.len(), GATE);
        let m: Vec<(usize, usize)> = (rows.iter().enumerate())
            .filter_map(|(r, c)| c.map(|c| (live[r], c)))
            .collect();
        duplicates += duplicates_in(&costs, rows, preds.len());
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
#[path = "eval_tests.rs"]
mod tests;
