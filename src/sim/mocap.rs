//! Real motion for the benchmark: a BVH clip (the CMU rigs of
//! `../shared/mocap/`, read by `bvh`) as COCO-17 keypoints, in metres,
//! resampled to the scene's frame rate, the person scaled to a given
//! stature (by the legs, to the anthropometric tables' average adult) and
//! standing on the floor (y = 0, y up, the file's axes).
//!
//! Body keypoints are joints of the rig (the shoulder is where the upper arm
//! starts, and so on). The face is not in the rigs but for the eyes: the
//! nose and the ears are placed from the eyes and the head's axes (up from
//! the neck, left from the right eye to the left), at distances in eye
//! spans, from the proportions of an adult head. Rigs without eye joints
//! (the raw CMU skeleton) are refused for now, naming what is missing.

use super::bvh::Bvh;
use crate::body::anthropometry::BodyDims;
use glam::{DQuat, DVec2, DVec3};

/// The joints of a rig that are COCO's, shoulders to ankles in COCO order
/// (left, right), then the head, the neck and the eyes (left, right).
struct Rig {
    name: &'static str,
    body: [&'static str; 12],
    head: &'static str,
    neck: &'static str,
    eyes: [&'static str; 2],
}

const RIGS: [Rig; 2] = [
    Rig {
        name: "cgspeed Daz",
        body: [
            "lShldr", "rShldr", "lForeArm", "rForeArm", "lHand", "rHand", "lThigh", "rThigh",
            "lShin", "rShin", "lFoot", "rFoot",
        ],
        head: "head",
        neck: "neck",
        eyes: ["leftEye", "rightEye"],
    },
    Rig {
        name: "Reallusion CC_Base",
        body: [
            "CC_Base_L_Upperarm",
            "CC_Base_R_Upperarm",
            "CC_Base_L_Forearm",
            "CC_Base_R_Forearm",
            "CC_Base_L_Hand",
            "CC_Base_R_Hand",
            "CC_Base_L_Thigh",
            "CC_Base_R_Thigh",
            "CC_Base_L_Calf",
            "CC_Base_R_Calf",
            "CC_Base_L_Foot",
            "CC_Base_R_Foot",
        ],
        head: "CC_Base_Head",
        neck: "CC_Base_NeckTwist01",
        eyes: ["CC_Base_L_Eye", "CC_Base_R_Eye"],
    },
];

/// The face in eye spans (the eyes' distance, about 6.3 cm): the nose tip
/// in front of and below the eyes, the ears to the side, behind and below.
const NOSE_AHEAD: f64 = 0.4;
const NOSE_BELOW: f64 = 0.5;
const EAR_SIDE: f64 = 1.15;
const EAR_BEHIND: f64 = 1.3;
const EAR_BELOW: f64 = 0.3;

/// A clip's keypoints, ready to place in a scene.
#[derive(Debug, Clone)]
pub struct Motion {
    pub rig: &'static str,
    pub fps: f64,
    pub stature: f64,
    /// COCO-17 per frame, metres, y up, the lowest ankle of the clip at
    /// ankle height.
    pub frames: Vec<[DVec3; 17]>,
}

#[derive(Debug, thiserror::Error)]
pub enum MotionError {
    #[error("{0}")]
    Bvh(#[from] super::bvh::BvhError),
    #[error("not a rig this benchmark reads ({known}): no joint {missing:?}")]
    Rig { known: String, missing: String },
    #[error(
        "{frames} frames of {fps} fps, less than one frame at {want} fps after skipping {skip_s} s"
    )]
    Short {
        frames: usize,
        fps: f64,
        want: f64,
        skip_s: f64,
    },
}

/// The COCO-17 keypoints of one frame's joint positions `p`, in the file's
/// units, for the rig's joint indices `ix` (body, head, neck, eyes).
fn coco(p: &[DVec3], ix: &[usize; 16]) -> [DVec3; 17] {
    let at = |k: usize| p[ix[k]];
    let (head, neck, le, re) = (at(12), at(13), at(14), at(15));
    let span = le.distance(re).max(1e-9);
    let left = (le - re) / span;
    let rise = head - neck;
    let up = (rise - rise.dot(left) * left).normalize_or(DVec3::Y);
    let ahead = left.cross(up);
    let mid = (le + re) / 2.0;
    let ear = |side: f64| {
        mid + left * (side * EAR_SIDE * span)
            - ahead * (EAR_BEHIND * span)
            - up * (EAR_BELOW * span)
    };
    let mut out = [DVec3::ZERO; 17];
    out[0] = mid + ahead * (NOSE_AHEAD * span) - up * (NOSE_BELOW * span);
    (out[1], out[2], out[3], out[4]) = (le, re, ear(1.0), ear(-1.0));
    for k in 0..12 {
        out[5 + k] = at(k);
    }
    out
}

/// The `&'static` name of a rig this module reads, from its text.
pub fn rig_name(name: &str) -> Option<&'static str> {
    RIGS.iter().map(|r| r.name).find(|n| *n == name)
}

/// A stance ankle moves slower than this, m/s (a walker's swinging one
/// at 2-4).
const STILL_MPS: f64 = 0.25;
/// A floor's tilt is measured from this many stance frames or more, spread
/// at least this far along the way the person went (standard deviation,
/// m): a clip in place has no tilt to tell.
const TILT_MIN_FRAMES: usize = 10;
const TILT_MIN_SPREAD_M: f64 = 0.3;
/// Stance ankles farther than this from their line (root mean square, m)
/// lie on no flat floor (the CMU walks on uneven terrain step onto and off
/// things): such a clip is left as it is.
const TILT_MAX_RMS_M: f64 = 0.02;

/// The stance ankles of `frames` at `fps`: the lower ankle in each frame
/// it stays still (STILL_MPS), with the frame's index.
pub(super) fn stance_ankles(
    frames: &[[DVec3; 17]],
    fps: f64,
) -> impl Iterator<Item = (usize, DVec3)> + '_ {
    frames.windows(2).enumerate().filter_map(move |(i, w)| {
        let k = if w[1][15].y < w[1][16].y { 15 } else { 16 };
        (w[1][k].distance(w[0][k]) * fps < STILL_MPS).then_some((i + 1, w[1][k]))
    })
}

/// The tilt of a clip's floor under its stance ankles (the lower ankle
/// while it stays still), as the rotation about their centre that levels
/// it: the height's gradient is fitted along the way they spread (the
/// perpendicular one, which a straight walk cannot tell, is left 0). The
/// CMU walks' stance feet climb 2-6 cm over a 3-4 m walk (the capture's
/// floor not level with its axes, or the retargeting's drift): on a flat
/// scene floor such a walker ends floating. A rotation keeps the bones'
/// lengths and tilts the body with its floor, as gravity did. None where
/// there is no tilt to tell or no flat floor.
fn floor_tilt(frames: &[[DVec3; 17]], fps: f64) -> Option<(DVec3, DQuat)> {
    let stance: Vec<DVec3> = stance_ankles(frames, fps).map(|(_, p)| p).collect();
    if stance.len() < TILT_MIN_FRAMES {
        return None;
    }
    let n = stance.len() as f64;
    let flat = |p: &DVec3| DVec2::new(p.x, p.z);
    let centre = stance.iter().map(flat).sum::<DVec2>() / n;
    let mean_y = stance.iter().map(|p| p.y).sum::<f64>() / n;
    // The principal direction of the points' spread on the floor.
    let (mut xx, mut xz, mut zz) = (0.0, 0.0, 0.0);
    for d in stance.iter().map(|p| flat(p) - centre) {
        (xx, xz, zz) = (xx + d.x * d.x, xz + d.x * d.y, zz + d.y * d.y);
    }
    let angle = 0.5 * f64::atan2(2.0 * xz, xx - zz);
    let along = DVec2::new(angle.cos(), angle.sin());
    let s: Vec<f64> = stance.iter().map(|p| along.dot(flat(p) - centre)).collect();
    let ss = s.iter().map(|s| s * s).sum::<f64>();
    if (ss / n).sqrt() < TILT_MIN_SPREAD_M {
        return None;
    }
    let grade = s
        .iter()
        .zip(&stance)
        .map(|(s, p)| s * (p.y - mean_y))
        .sum::<f64>()
        / ss;
    let rms = (s.iter().zip(&stance))
        .map(|(s, p)| (p.y - mean_y - grade * s).powi(2))
        .sum::<f64>()
        / n;
    let level = DVec3::new(along.x, 0.0, along.y);
    let turn = DQuat::from_rotation_arc((level + DVec3::Y * grade).normalize(), level);
    let centre = DVec3::new(centre.x, mean_y, centre.y);
    (rms.sqrt() <= TILT_MAX_RMS_M).then_some((centre, turn))
}

/// Hip to knee to ankle, both sides' mean.
fn leg_length(f: &[DVec3; 17]) -> f64 {
    let side = |h: usize| f[h].distance(f[h + 2]) + f[h + 2].distance(f[h + 4]);
    (side(11) + side(12)) / 2.0
}

impl Motion {
    /// The same motion by a person of `stature`: scaled as `from_bvh`
    /// scales (by the legs to the tables' average adult, the lowest ankle
    /// at ankle height).
    pub fn scaled(&self, stature: f64) -> Motion {
        let (old, new) = (
            BodyDims::from_stature(self.stature),
            BodyDims::from_stature(stature),
        );
        let s = (new.thigh + new.shank) / (old.thigh + old.shank);
        let (lo, hi) = (DVec3::Y * old.ankle_height, DVec3::Y * new.ankle_height);
        Motion {
            stature,
            frames: (self.frames.iter())
                .map(|f| f.map(|p| (p - lo) * s + hi))
                .collect(),
            ..*self
        }
    }

    /// The same motion by a body of proportions `dims`: each frame rebuilt
    /// from the mid-hip outwards along the clip's own directions (the hip
    /// and shoulder lines, the torso, every limb segment) at `dims`'s
    /// lengths, the face scaled about the shoulders' middle to `dims`'s
    /// eye height above them, the clip's floor levelled (`floor_tilt`) and
    /// its lowest ankles (their 5th percentile) at `dims`'s ankle height.
    /// The bundled clips come retargeted onto fixed figures
    /// (the Daz one has 23 cm between its shoulder joints, the CC_Base
    /// dummy 22 cm upper arms); a performer gets a plausible body this way.
    pub fn with_body(&self, dims: &BodyDims) -> Motion {
        let mid = |f: &[DVec3; 17], a: usize, b: usize| (f[a] + f[b]) / 2.0;
        let mut heads: Vec<f64> = (self.frames.iter())
            .map(|f| mid(f, 1, 2).distance(mid(f, 5, 6)))
            .collect();
        heads.sort_by(f64::total_cmp);
        let head = dims.eye_above_shoulder / heads[heads.len() / 2].max(1e-9);
        let rebuild = |f: &[DVec3; 17]| {
            let dir = |a: DVec3, b: DVec3| (b - a).normalize_or(DVec3::NEG_Y);
            let mut o = *f;
            let hip = mid(f, 11, 12);
            let across = dir(f[12], f[11]) * (dims.hip_width / 2.0);
            (o[11], o[12]) = (hip + across, hip - across);
            let chest = hip + dir(hip, mid(f, 5, 6)) * dims.torso;
            let across = dir(f[6], f[5]) * (dims.shoulder_width / 2.0);
            (o[5], o[6]) = (chest + across, chest - across);
            for (k, up, len) in [
                (7, 5, dims.upper_arm),
                (8, 6, dims.upper_arm),
                (9, 7, dims.forearm),
                (10, 8, dims.forearm),
                (13, 11, dims.thigh),
                (14, 12, dims.thigh),
                (15, 13, dims.shank),
                (16, 14, dims.shank),
            ] {
                o[k] = o[up] + dir(f[up], f[k]) * len;
            }
            let shoulders = mid(f, 5, 6);
            for k in 0..5 {
                o[k] = chest + (f[k] - shoulders) * head;
            }
            o
        };
        let mut frames: Vec<[DVec3; 17]> = self.frames.iter().map(rebuild).collect();
        if let Some((centre, turn)) = floor_tilt(&frames, self.fps) {
            for p in frames.iter_mut().flatten() {
                *p = centre + turn * (*p - centre);
            }
        }
        // The clip's floor: where its lowest ankles mostly are (its 5th
        // percentile; the single lowest frame of a cartwheel or a kneel,
        // rebuilt, can lie well under the rest).
        let mut lows: Vec<f64> = frames.iter().map(|f| f[15].y.min(f[16].y)).collect();
        lows.sort_by(f64::total_cmp);
        let low = lows[lows.len() / 20];
        let lift = DVec3::Y * (dims.ankle_height - low);
        frames
            .iter_mut()
            .for_each(|f| f.iter_mut().for_each(|p| *p += lift));
        Motion {
            stature: dims.stature,
            frames,
            ..*self
        }
    }

    /// Seconds `from..to` of the motion (at least one frame).
    pub fn span(&self, from: f64, to: f64) -> Motion {
        let n = self.frames.len();
        let at = |t: f64| ((t * self.fps).round().max(0.0) as usize).min(n);
        let a = at(from).min(n - 1);
        let b = if to.is_finite() { at(to) } else { n }.max(a + 1);
        Motion {
            frames: self.frames[a..b].to_vec(),
            ..*self
        }
    }

    /// The clip `bvh` at `fps`, from `skip_s` seconds in (the CMU Daz
    /// files start with a rest pose and a ramp: 0.05 s), scaled to
    /// `stature` metres.
    pub fn from_bvh(bvh: &Bvh, fps: f64, skip_s: f64, stature: f64) -> Result<Motion, MotionError> {
        let rig = RIGS
            .iter()
            .map(|r| {
                let names = r.body.iter().chain([&r.head, &r.neck]).chain(r.eyes.iter());
                let ix: Result<Vec<usize>, String> = names
                    .map(|n| bvh.find(n).ok_or_else(|| n.to_string()))
                    .collect();
                (r, ix)
            })
            .min_by_key(|(_, ix)| ix.is_err());
        let (rig, ix) = match rig {
            Some((r, Ok(ix))) => (r, ix),
            Some((_, Err(missing))) => {
                return Err(MotionError::Rig {
                    known: RIGS.iter().map(|r| r.name).collect::<Vec<_>>().join(", "),
                    missing,
                })
            }
            None => unreachable!("RIGS is not empty"),
        };
        let ix: [usize; 16] = ix.try_into().expect("16 joints");
        let src_fps = 1.0 / bvh.frame_time;
        let last = (bvh.frames() - 1) as f64 / src_fps;
        let n = ((last - skip_s) * fps).floor() as i64 + 1;
        if n < 1 || skip_s > last {
            return Err(MotionError::Short {
                frames: bvh.frames(),
                fps: src_fps,
                want: fps,
                skip_s,
            });
        }
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let mut raw = Vec::with_capacity(n as usize);
        for k in 0..n {
            // Linear between the two source frames around t.
            let s = (skip_s + k as f64 / fps) * src_fps;
            let i = (s.floor() as usize).min(bvh.frames() - 1);
            let w = (s - i as f64).clamp(0.0, 1.0);
            bvh.positions(i, &mut a);
            bvh.positions((i + 1).min(bvh.frames() - 1), &mut b);
            let p: Vec<DVec3> = a.iter().zip(&b).map(|(x, y)| x.lerp(*y, w)).collect();
            raw.push(coco(&p, &ix));
        }
        // Scaled by the legs (hip to knee to ankle: rigid bones, so any
        // pose, a jump's flight too, gives the same), to an average adult's
        // of `stature`; the lowest ankle of the clip at its height.
        let dims = BodyDims::from_stature(stature);
        let mut legs: Vec<f64> = raw.iter().map(leg_length).collect();
        legs.sort_by(f64::total_cmp);
        let scale = (dims.thigh + dims.shank) / legs[legs.len() / 2].max(1e-9);
        let floor = raw
            .iter()
            .map(|f| f[15].y.min(f[16].y))
            .fold(f64::MAX, f64::min);
        let lift = DVec3::Y * dims.ankle_height;
        let frames = raw
            .iter()
            .map(|f| f.map(|p| (p - DVec3::Y * floor) * scale + lift))
            .collect();
        Ok(Motion {
            rig: rig.name,
            fps,
            stature,
            frames,
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The CMU walk of the fixture (tests/data/mocap/02_01.bvh).
    pub(crate) fn cmu_bvh() -> Bvh {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/mocap/02_01.bvh");
        Bvh::parse(&std::fs::read_to_string(path).unwrap()).unwrap()
    }

    /// The fixture's walk at 30 fps by a person of `stature`.
    pub(crate) fn cmu_walk(stature: f64) -> Motion {
        Motion::from_bvh(&cmu_bvh(), 30.0, 0.05, stature).unwrap()
    }

    fn walk() -> Motion {
        cmu_walk(1.8)
    }

    #[test]
    fn with_body_keeps_the_directions_at_the_bodys_lengths() {
        let m = walk();
        let dims =
            BodyDims::from_stature(1.7).scaled(&[1.05, 0.95, 1.0, 1.02, 0.98, 1.1, 0.9, 1.0]);
        let b = m.with_body(&dims);
        assert_eq!((b.frames.len(), b.stature), (m.frames.len(), dims.stature));
        let mid = |f: &[DVec3; 17], a: usize, c: usize| (f[a] + f[c]) / 2.0;
        let dir = |a: DVec3, c: DVec3| (c - a).normalize();
        // Every segment keeps its direction relative to the torso's (the
        // whole clip may turn once, levelling its floor).
        let torso = |f: &[DVec3; 17]| dir(mid(f, 11, 12), mid(f, 5, 6));
        for (f, o) in m.frames.iter().zip(&b.frames) {
            let near = |x: f64, want: f64| (x - want).abs() < 1e-9;
            assert!(near(o[5].distance(o[6]), dims.shoulder_width));
            assert!(near(o[11].distance(o[12]), dims.hip_width));
            assert!(near(mid(o, 5, 6).distance(mid(o, 11, 12)), dims.torso));
            for (k, up, len) in [
                (9, 7, dims.forearm),
                (7, 5, dims.upper_arm),
                (15, 13, dims.shank),
            ] {
                assert!(near(o[k].distance(o[up]), len), "{k}");
                let (was, now) = (dir(f[up], f[k]), dir(o[up], o[k]));
                assert!(
                    (now.dot(torso(o)) - was.dot(torso(f))).abs() < 1e-9,
                    "{k} turned"
                );
                assert!(now.angle_between(was) < 0.05, "{k} turned");
            }
        }
        let low = (b.frames.iter())
            .map(|f| f[15].y.min(f[16].y))
            .fold(9.0, f64::min);
        assert!(
            low <= dims.ankle_height && low > dims.ankle_height - 0.01,
            "{low}"
        );
    }

    /// The lower ankle's heights in the frames it stays still, by thirds of
    /// the clip.
    fn stance_heights(m: &Motion) -> [f64; 3] {
        let mut sum = [(0.0, 0.0); 3];
        for (i, p) in stance_ankles(&m.frames, m.fps) {
            let third = &mut sum[3 * (i - 1) / (m.frames.len() - 1)];
            *third = (third.0 + p.y, third.1 + 1.0);
        }
        sum.map(|(y, n)| y / n)
    }

    #[test]
    fn with_body_levels_a_tilted_floor_and_leaves_uneven_ground() {
        let dims = BodyDims::from_stature(1.8);
        // The fixture's stance feet climb 4 cm over its walk; rebuilt, they
        // stay within 1 cm of the first third's.
        let [a, _, c] = stance_heights(&walk());
        assert!(c - a > 0.03, "{a} {c}");
        let b = walk().with_body(&dims);
        let [a, m, c] = stance_heights(&b);
        assert!((m - a).abs() < 0.01 && (c - a).abs() < 0.01, "{a} {m} {c}");
        assert!(floor_tilt(&b.frames, b.fps)
            .is_some_and(|(_, t)| t.angle_between(DQuat::IDENTITY) < 1e-3));
        // A 15 cm step up halfway is no flat floor: left as it is.
        let mut step = b.clone();
        let half = step.frames.len() / 2;
        step.frames[half..]
            .iter_mut()
            .flatten()
            .for_each(|p| p.y += 0.15);
        assert!(floor_tilt(&step.frames, step.fps).is_none());
        // Nor does a clip in place tell a tilt.
        let still = Motion {
            frames: vec![b.frames[0]; 40],
            ..b.clone()
        };
        assert!(floor_tilt(&still.frames, still.fps).is_none());
    }

    #[test]
    fn scaled_is_from_bvh_at_the_other_stature_and_span_cuts_seconds() {
        let (a, b) = (cmu_walk(1.6), walk().scaled(1.6));
        assert_eq!(b.stature, 1.6);
        for (p, q) in a.frames.iter().zip(&b.frames) {
            assert!(p.iter().zip(q).all(|(x, y)| x.distance(*y) < 1e-9));
        }
        let m = walk();
        assert_eq!(m.span(1.0, 2.0).frames[..], m.frames[30..60]);
        assert_eq!(m.span(2.0, f64::INFINITY).frames.len(), 85 - 60);
        assert_eq!(m.span(9.0, 10.0).frames.len(), 1, "never empty");
    }

    #[test]
    fn a_cmu_walk_becomes_an_upright_walker_facing_where_he_goes() {
        let m = walk();
        assert_eq!(m.rig, "cgspeed Daz");
        // 344 frames at 120 fps from 0.05 s: 2.81 s at 30 fps.
        assert_eq!(m.frames.len(), 85);
        let dims = BodyDims::from_stature(1.8);
        let (first, last) = (m.frames[0], m.frames[84]);
        let hip = |f: &[DVec3; 17]| (f[11] + f[12]) / 2.0;
        let go = (hip(&last) - hip(&first)).with_y(0.0).normalize();
        for f in &m.frames {
            let eyes = (f[1] + f[2]) / 2.0;
            // On the floor, scaled to 1.8 m: eyes near 0.936 x 1.8 = 1.68.
            assert!(eyes.y > 1.55 && eyes.y < 1.78, "{eyes}");
            assert!(f[15].y.min(f[16].y) >= dims.ankle_height - 1e-9);
            // The nose leads, the ears trail, the left side is on the left.
            let centre = (f[3] + f[4]) / 2.0;
            assert!((f[0] - centre).dot(go) > 0.05, "the nose ahead of the ears");
            let left = DVec3::Y.cross(go);
            assert!((f[5] - f[6]).dot(left) > 0.2, "shoulders");
            assert!((f[11] - f[12]).dot(left) > 0.1, "hips");
            assert!((f[3] - f[4]).dot(left) > 0.1, "ears");
            // The legs are an average 1.8 m adult's.
            let leg = f[11].distance(f[13]) + f[13].distance(f[15]);
            assert!((leg - dims.thigh - dims.shank).abs() < 0.03, "{leg}");
        }
        // The lowest ankle is at ankle height.
        let low = m
            .frames
            .iter()
            .map(|f| f[15].y.min(f[16].y))
            .fold(9.0, f64::min);
        assert!((low - dims.ankle_height).abs() < 1e-9);
    }

    #[test]
    fn unknown_rigs_and_short_clips_are_named() {
        let arm =
            "HIERARCHY\nROOT hip\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n}\n\
                   MOTION\nFrames: 1\nFrame Time: 0.01\n0 0 0\n";
        let b = Bvh::parse(arm).unwrap();
        let e = Motion::from_bvh(&b, 30.0, 0.0, 1.7)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no joint") && e.contains("cgspeed Daz"), "{e}");
        let e = Motion::from_bvh(&cmu_bvh(), 30.0, 10.0, 1.7)
            .unwrap_err()
            .to_string();
        assert!(e.contains("344 frames") && e.contains("10 s"), "{e}");
    }
}
