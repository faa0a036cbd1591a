//! A person moving as motion capture does, placed in a scene: the clips'
//! keypoints (`mocap::Motion`: y up, its floor at y = 0) stood on the
//! scene's floor. One clip is placed at a floor point, turned so the person
//! first faces a chosen heading, from a start time for the clip's length;
//! a chain plays clip after clip as one person (each next clip starts
//! where and facing as the last one is, blended over a short overlap), and
//! steers each next clip back towards the person's spot, so a runner or a
//! dancer stays in view for a whole scene. The scripted people of `scene`
//! walk by our own gait; performers bring real motion (dance, runs, jumps,
//! punches) into the same scenes.
//!
//! Points are placed in the body base frame of `scene` (x right, y down,
//! z forward along the floor, origin on the floor below the camera) and
//! then taken to the camera frame.

use super::mocap::Motion;
use super::scene::{floor_point, heading, wrap};
use crate::body::skeleton::Skeleton;
use crate::camera::Floor;
use crate::coco;
use glam::{DMat3, DVec2, DVec3};

type Sites = [DVec3; 17];

/// A clip point (x, y up, z) in the body frame (x, y down, -z): a half
/// turn about x, so the person is not mirrored.
fn to_body(p: DVec3) -> DVec3 {
    DVec3::new(p.x, -p.y, -p.z)
}

/// Yaw of a horizontal direction in the body frame (y down): the angle
/// `R_y(yaw)` turns (0, 0, -1) by to reach it, as `scene::heading`.
fn yaw_of(v: DVec3) -> f64 {
    f64::atan2(-v.x, -v.z)
}

use coco::mid_hip;

/// Where the body faces, from the hips' and shoulders' left-right lines,
/// in a frame whose up is `up`: left x up is forward.
fn forward(f: &Sites, up: DVec3) -> DVec3 {
    let left =
        f[coco::LEFT_HIP] - f[coco::RIGHT_HIP] + f[coco::LEFT_SHOULDER] - f[coco::RIGHT_SHOULDER];
    left.cross(up)
}

/// One clip placed: base point `at + R_y(turn) * to_body(p - origin)`.
struct Segment {
    motion: Motion,
    turn: DMat3,
    origin: DVec3,
    at: DVec3,
    start: f64,
    /// How far it was turned from the last segment's facing where they
    /// join (radians, unwrapped): the blend turns through exactly this.
    join_turn: f64,
}

impl Segment {
    /// `motion` from `start`, its first mid-hip over floor point `at`,
    /// first facing `yaw`.
    fn new(motion: Motion, at: DVec2, yaw: f64, start: f64) -> Segment {
        let f = &motion.frames[0];
        let facing = to_body(forward(f, DVec3::Y));
        Segment {
            turn: DMat3::from_rotation_y(yaw - yaw_of(facing)),
            origin: mid_hip(f).with_y(0.0),
            at: DVec3::new(at.x, 0.0, at.y),
            start,
            join_turn: 0.0,
            motion,
        }
    }

    fn len(&self) -> usize {
        self.motion.frames.len()
    }

    fn end(&self) -> f64 {
        self.start + self.len() as f64 / self.motion.fps
    }

    /// The frame index shown at `t` (a scene frame's time is a clip
    /// frame's), if inside the clip.
    fn index(&self, t: f64) -> Option<usize> {
        let k = ((t - self.start) * self.motion.fps + 1e-6).floor();
        (k >= 0.0 && (k as usize) < self.len()).then_some(k as usize)
    }

    /// Frame `k` in the base frame.
    fn base(&self, k: usize) -> Sites {
        let f = &self.motion.frames[k];
        f.map(|p| self.at + self.turn * to_body(p - self.origin))
    }

    /// Floor travel over the clip and its angle from the first facing:
    /// zero for a clip that stays in place (under half a metre).
    fn travel_offset(&self) -> f64 {
        let (a, b) = (self.base(0), self.base(self.len() - 1));
        let go = (mid_hip(&b) - mid_hip(&a)).with_y(0.0);
        if go.length() < 0.5 {
            return 0.0;
        }
        wrap(yaw_of(go) - yaw_of(forward(&a, -DVec3::Y)))
    }
}

/// A base-frame pose as its hip, its yaw and its points about the hip
/// turned to yaw 0: what a blend interpolates.
fn decompose(f: &Sites) -> (DVec3, f64, Sites) {
    let hip = mid_hip(f);
    let yaw = yaw_of(forward(f, -DVec3::Y));
    let back = DMat3::from_rotation_y(-yaw);
    (hip, yaw, f.map(|p| back * (p - hip)))
}

/// The sites a blend rebuilds outwards from the hips, and each one's parent:
/// legs, the torso's sides, arms, then the face from the shoulders.
const TREE: [(usize, usize); 15] = [
    (13, 11),
    (14, 12),
    (15, 13),
    (16, 14),
    (5, 11),
    (6, 12),
    (7, 5),
    (8, 6),
    (9, 7),
    (10, 8),
    (0, 5),
    (1, 5),
    (3, 5),
    (2, 6),
    (4, 6),
];

/// Hip-relative points `a` and `b` blended with weight `w` of `b`, each
/// segment of `TREE` at the blend of its two lengths (a plain blend of two
/// poses shortens the limbs that swing differently).
fn blend(a: &Sites, b: &Sites, w: f64) -> Sites {
    let mut out: Sites = std::array::from_fn(|k| a[k].lerp(b[k], w));
    for (k, up) in TREE {
        let len = a[k].distance(a[up]) * (1.0 - w) + b[k].distance(b[up]) * w;
        let dir = (out[k] - a[up].lerp(b[up], w)).normalize_or_zero();
        out[k] = out[up] + dir * len;
    }
    out
}

/// The frame of `next` (in its first half, leaving at least `keep` frames)
/// whose pose, about the hip and turned to face the same way, is nearest
/// `pose` (hip-relative, yaw 0): where a chained clip is entered.
fn entry(next: &Motion, pose: &Sites, keep: usize) -> usize {
    let cost = |f: &Sites| {
        let (_, _, local) = decompose(&f.map(to_body));
        local
            .iter()
            .zip(pose)
            .map(|(p, q)| p.distance_squared(*q))
            .sum::<f64>()
    };
    let last = next
        .frames
        .len()
        .div_ceil(2)
        .min(next.frames.len().saturating_sub(keep));
    (0..last.max(1))
        .min_by(|&i, &j| cost(&next.frames[i]).total_cmp(&cost(&next.frames[j])))
        .unwrap_or(0)
}

/// A performer's steering: each next clip of a chain turns by up to
/// `max_turn` radians so its travel heads back to `spot` once the person
/// is more than `radius` metres from it.
#[derive(Clone, Copy, Debug)]
pub struct Steer {
    pub spot: DVec2,
    pub radius: f64,
    pub max_turn: f64,
}

/// Seconds two chained clips blend over.
pub const OVERLAP_S: f64 = 0.3;

pub struct Performer {
    segs: Vec<Segment>,
    /// Frames each next segment overlaps the last.
    overlap: usize,
}

impl Performer {
    /// `motion` from `start` seconds of scene time, its first mid-hip over
    /// floor point `at`, first facing `yaw` (0 faces the camera, as the
    /// scripted people's).
    pub fn new(motion: Motion, at: DVec2, yaw: f64, start: f64) -> Performer {
        Performer {
            segs: vec![Segment::new(motion, at, yaw, start)],
            overlap: 0,
        }
    }

    /// Clips from `next` played one after another from `start` until
    /// `end`, the first at the spot facing `yaw`, steered by `steer`. Each
    /// next clip starts where the last is `OVERLAP_S` before its end, facing
    /// as it does there (turned by the steering), and the two blend.
    pub fn chain(
        mut next: impl FnMut() -> Motion,
        yaw: f64,
        steer: Steer,
        start: f64,
        end: f64,
    ) -> Performer {
        let first = Segment::new(next(), steer.spot, yaw, start);
        let overlap = (OVERLAP_S * first.motion.fps).round() as usize;
        let mut segs = vec![first];
        loop {
            let last = &segs[segs.len() - 1];
            if last.end() >= end {
                break;
            }
            let mut motion = next();
            assert_eq!(motion.fps, last.motion.fps, "a chain keeps one rate");
            // The next clip's entry frame is shown with the last's k-th.
            let k = last.len().saturating_sub(overlap).max(1);
            let (hip, facing, pose) = decompose(&last.base(k));
            // Every piece outlasts two overlaps: at most two play at once.
            motion
                .frames
                .drain(..entry(&motion, &pose, 2 * overlap + 2));
            let here = DVec2::new(hip.x, hip.z);
            let at = last.start + k as f64 / last.motion.fps;
            let mut seg = Segment::new(motion, here, facing, at);
            let away = steer.spot - here;
            if away.length() > steer.radius {
                let want = heading(away) - seg.travel_offset();
                let turn = wrap(want - facing).clamp(-steer.max_turn, steer.max_turn);
                seg = Segment::new(seg.motion, here, facing + turn, at);
                seg.join_turn = turn;
            }
            segs.push(seg);
        }
        Performer { segs, overlap }
    }

    /// Seconds from the first clip's start to the last one's end.
    pub fn duration(&self) -> f64 {
        self.segs[self.segs.len() - 1].end() - self.segs[0].start
    }

    /// The keypoints (camera frame) at scene time `t`, or None outside
    /// the performer's time.
    pub fn sites(&self, floor: &Floor, t: f64) -> Option<Sites> {
        let shown: Vec<(usize, usize)> = (self.segs.iter().enumerate())
            .filter_map(|(i, s)| Some((i, s.index(t)?)))
            .collect();
        let here = match shown[..] {
            [] => return None,
            [(i, k)] => self.segs[i].base(k),
            [(i, ka), (j, kb), ..] => {
                // Blending into the next clip: weight of the next.
                let w = (kb + 1) as f64 / (self.overlap + 1) as f64;
                let (ha, ya, la) = decompose(&self.segs[i].base(ka));
                let (hb, yb, lb) = decompose(&self.segs[j].base(kb));
                // The two facings' difference, kept continuous from the
                // join's turn (a plain wrap flips past a half turn).
                let join = self.segs[j].join_turn;
                let turn = DMat3::from_rotation_y(ya + w * (join + wrap(yb - ya - join)));
                let hip = ha.lerp(hb, w);
                let mut out = blend(&la, &lb, w).map(|p| hip + turn * p);
                // Feet as high as the two clips' are, blended: kept
                // lengths would otherwise push a straightening leg's foot
                // into the floor (y is down).
                let low = |f: &Sites| f[coco::LEFT_ANKLE].y.max(f[coco::RIGHT_ANKLE].y);
                let (a, b) = (self.segs[i].base(ka), self.segs[j].base(kb));
                let drop = low(&a) * (1.0 - w) + low(&b) * w - low(&out);
                out.iter_mut().for_each(|p| p.y += drop);
                out
            }
        };
        let base = Skeleton::base_for_up(floor.up);
        let ground = floor_point(floor, base, 0.0, 0.0);
        Some(here.map(|p| ground + base * p))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::BodyDims;
    use crate::camera::Camera;
    use crate::sim::scene::heading;

    fn walker(yaw: f64) -> (Performer, Camera, Floor) {
        let m = crate::sim::mocap::tests::cmu_walk(1.7);
        let mut cam = Camera::pinhole(640, 480, 600.0, 600.0, 320.0, 240.0);
        let floor = Floor::from_mounting(1.5, 10.0, 0.0);
        cam.floor = Some(floor);
        (
            Performer::new(m, DVec2::new(0.0, 5.0), yaw, 1.0),
            cam,
            floor,
        )
    }

    #[test]
    fn a_performer_stands_on_the_floor_facing_the_heading_unmirrored() {
        // Facing the camera: the left shoulder on the image's right.
        let (p, cam, floor) = walker(heading(DVec2::new(0.0, -1.0)));
        assert!(p.sites(&floor, 0.99).is_none(), "not before its start");
        assert!(
            p.sites(&floor, 1.0 + p.duration()).is_none(),
            "nor after its end"
        );
        let s = p.sites(&floor, 1.0).unwrap();
        let (l, r) = (
            cam.project(s[coco::LEFT_SHOULDER]),
            cam.project(s[coco::RIGHT_SHOULDER]),
        );
        assert!(l.x > r.x + 20.0, "{l} {r}");
        assert!(
            s[coco::NOSE].z < s[coco::LEFT_EAR].z,
            "the face towards the camera"
        );
        // Where it was put, 5 m ahead, and upright on the floor.
        let hip = coco::mid_hip(&s);
        assert!((hip.z - 5.0).abs() < 0.5, "{hip}");
        let ankle = BodyDims::from_stature(1.7).ankle_height;
        let lowest = (0..80)
            .filter_map(|k| p.sites(&floor, 1.0 + k as f64 / 30.0))
            .map(|s| floor.lower_ankle_height(&s))
            .fold(9.0, f64::min);
        assert!((lowest - ankle).abs() < 1e-9, "{lowest}");
        assert!(floor.height_of(s[coco::NOSE]) > 1.4);
        // Facing away: mirrored on the image, as a real person turning.
        let (p, cam, floor) = walker(heading(DVec2::new(0.0, 1.0)));
        let s = p.sites(&floor, 1.0).unwrap();
        let (l, r) = (
            cam.project(s[coco::LEFT_SHOULDER]),
            cam.project(s[coco::RIGHT_SHOULDER]),
        );
        assert!(l.x < r.x - 20.0, "{l} {r}");
        // The walker walks the way he faces: away, so deeper.
        let end = p.sites(&floor, 1.0 + 80.0 / 30.0).unwrap();
        assert!(coco::mid_hip(&end).z > coco::mid_hip(&s).z + 2.0);
    }

    #[test]
    fn a_chain_stays_near_its_spot_without_jumps_or_stretching() {
        let (_, cam, floor) = walker(0.0);
        let walk = crate::sim::mocap::tests::cmu_walk(1.7);
        let steer = Steer {
            spot: DVec2::new(0.5, 6.0),
            radius: 0.8,
            max_turn: 2.5,
        };
        let mut clips = 0;
        let next = || {
            clips += 1;
            walk.clone()
        };
        let p = Performer::chain(next, 1.5, steer, 0.5, 12.0);
        assert!(clips >= 4, "{clips} clips of 2.8 s for 11.5 s");
        assert!(p.sites(&floor, 0.49).is_none() && p.sites(&floor, 0.5).is_some());
        assert!(p.duration() >= 11.5);
        let frames: Vec<Sites> = (15..360)
            .map(|k| p.sites(&floor, k as f64 / 30.0).unwrap())
            .collect();
        let bone = |f: &Sites, a: usize, b: usize| f[a].distance(f[b]);
        let thigh = bone(&frames[0], coco::LEFT_HIP, coco::LEFT_KNEE);
        let mut far: f64 = 0.0;
        for w in frames.windows(2) {
            // No joint moves more than 15 cm a frame (4.5 m/s), turns and
            // blends included: no jump at a join.
            let step = (0..17)
                .map(|k| w[0][k].distance(w[1][k]))
                .fold(0.0, f64::max);
            assert!(step < 0.15, "{step}");
            let t = bone(&w[1], coco::LEFT_HIP, coco::LEFT_KNEE);
            assert!((t / thigh - 1.0).abs() < 0.03, "thigh {t} of {thigh}");
            let base = Skeleton::base_for_up(floor.up);
            let spot = floor_point(&floor, base, steer.spot.x, steer.spot.y);
            let hip = coco::mid_hip(&w[1]);
            far = far.max((hip - spot - floor.up * floor.up.dot(hip - spot)).length());
            assert!(cam.project(hip).x.is_finite());
        }
        // Walking 1.3 m/s for 11 s, yet within a few metres of the spot.
        assert!(far < 3.5, "strayed {far} m");
    }
}
