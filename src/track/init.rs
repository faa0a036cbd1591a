//! Starting a new person: height from the floor plane (paper 4.1), the
//! initial root placement from torso length and focal length (4.2, eq. 2-3),
//! facing from shoulder order, and the robust height refinement over a
//! track's first frames.

use crate::body::anthropometry::{ADULT_STATURE_SD_M, HEIGHT_RATIO_SD_M};
use crate::body::skeleton::dof;
use crate::body::{BodyDims, Skeleton, NUM_DOFS};
use crate::camera::{Camera, Floor};
use crate::coco::{self, NUM_KEYPOINTS};
use crate::fit::Observation;
use crate::fit::Posture;
use glam::{DVec2, DVec3};

/// Both shoulders seen.
fn shoulders_seen(obs: &Observation) -> bool {
    obs.conf[coco::LEFT_SHOULDER] > 0.0 && obs.conf[coco::RIGHT_SHOULDER] > 0.0
}

/// A 2D size of the person for the kernel width: the torso length, else
/// the shoulder width (upper body only), in ideal pixels.
pub fn person_size_2d(obs: &Observation) -> f64 {
    obs.torso_2d()
        .or_else(|| {
            shoulders_seen(obs)
                .then(|| obs.uv[coco::LEFT_SHOULDER].distance(obs.uv[coco::RIGHT_SHOULDER]))
        })
        .unwrap_or(50.0)
        .max(5.0)
}

/// The face's keypoints: nose, eyes, ears.
const FACE: [usize; 5] = [
    coco::NOSE,
    coco::LEFT_EYE,
    coco::RIGHT_EYE,
    coco::LEFT_EAR,
    coco::RIGHT_EAR,
];

fn is_ear(k: usize) -> bool {
    k == coco::LEFT_EAR || k == coco::RIGHT_EAR
}

/// Every pair of seen face keypoints, each once.
fn face_pairs(obs: &Observation) -> impl Iterator<Item = (usize, usize)> + '_ {
    let seen = |k: usize| obs.conf[k] > 0.0;
    (0..FACE.len())
        .flat_map(|n| (n + 1..FACE.len()).map(move |m| (FACE[n], FACE[m])))
        .filter(move |&(a, b)| seen(a) && seen(b))
}

/// The seen face pairs that size a head: those with an ear (0.09-0.15 m
/// apart on the skeleton's face); eyes and nose are too close together for
/// their pixel noise.
fn head_pairs(obs: &Observation) -> impl Iterator<Item = (usize, usize)> + '_ {
    face_pairs(obs).filter(|&(a, b)| is_ear(a) || is_ear(b))
}

/// The head's depth (m along the optical axis) from the seen face keypoints,
/// and their mean (ideal pixels). Each [`head_pairs`] pair bounds the depth
/// from above, f * D / d with D its distance on the skeleton's face (a
/// turned head only shortens a pair in the image); the tightest bound is
/// taken. For people seen with one shoulder or none (rear passengers
/// behind headrests). None without such a pair.
pub fn head_depth(cam: &Camera, skel: &Skeleton, obs: &Observation) -> Option<(f64, DVec2)> {
    let mut pose = crate::body::Pose::default();
    skel.forward(&[0.0; NUM_DOFS], &mut pose);
    let f = 0.5 * (cam.fx + cam.fy);
    let z = head_pairs(obs)
        .map(|(a, b)| {
            let model = skel.site(&pose, a).distance(skel.site(&pose, b));
            f * model / obs.uv[a].distance(obs.uv[b]).max(1.0)
        })
        .reduce(f64::min)?;
    Some((z, obs.mean_seen(&FACE)?))
}

/// A head that can be sized ([`head_depth`]) and a shoulder: enough to
/// start a person seen over a seat back.
fn head_and_shoulder_seen(obs: &Observation) -> bool {
    let shoulder = obs.conf[coco::LEFT_SHOULDER] > 0.0 || obs.conf[coco::RIGHT_SHOULDER] > 0.0;
    shoulder && head_pairs(obs).next().is_some()
}

/// What a detection shows that places a new person ([`initial_pose`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Anchor {
    /// The torso: the mid-hip (ideal pixels) and the torso's 2D length.
    Torso { hip: DVec2, length: f64 },
    /// Both shoulders, the hips unseen (a car seat, a desk).
    Shoulders,
    /// A head that can be sized and one shoulder (over a seat back).
    Head,
}

/// The anchor a detection offers, best first; None when it cannot place
/// a person (and so starts no track).
pub fn anchor(obs: &Observation) -> Option<Anchor> {
    if let Some((sh, hip)) = obs.torso_ends() {
        let length = sh.distance(hip);
        if length > 1.0 {
            return Some(Anchor::Torso { hip, length });
        }
    }
    if shoulders_seen(obs) {
        return Some(Anchor::Shoulders);
    }
    head_and_shoulder_seen(obs).then_some(Anchor::Head)
}

/// Number of keypoints seen.
pub fn seen(obs: &Observation) -> usize {
    obs.conf.iter().filter(|&&c| c > 0.0).count()
}

/// Nose and both shoulders seen.
pub fn upper_seen(obs: &Observation) -> bool {
    [coco::NOSE, coco::LEFT_SHOULDER, coco::RIGHT_SHOULDER]
        .iter()
        .all(|&k| obs.conf[k] > 0.0)
}

/// The box of the seen keypoints (min, max), ideal pixels.
pub fn seen_box(obs: &Observation) -> Option<(DVec2, DVec2)> {
    coco::bounds(
        obs.uv
            .iter()
            .zip(obs.conf)
            .filter(|(_, c)| *c > 0.0)
            .map(|(&p, _)| p),
    )
}

/// Whether the seen boxes of two observations overlap by at least half of
/// the smaller one (boxes at least 1 px a side).
pub fn overlapping(a: &Observation, b: &Observation) -> bool {
    let (Some(p), Some(q)) = (seen_box(a), seen_box(b)) else {
        return false;
    };
    coco::boxes_overlap(p, q, 0.5)
}

/// Two faces whose centres are more than this many face sizes apart belong
/// to two people: a detector's repeat of one person puts its face within a
/// fraction of a face size, and one head cannot stand inside another's.
const DISTINCT_FACES: f64 = 1.0;

/// The seen face keypoints' centre and size (their largest distance apart,
/// at least 5 px), if three or more are seen: with two, one head seen as
/// its two eyes and as an eye and an ear would move its centre by half a
/// face.
fn face_of(obs: &Observation) -> Option<(DVec2, f64)> {
    if FACE.iter().filter(|&&k| obs.conf[k] > 0.0).count() < 3 {
        return None;
    }
    let size = (face_pairs(obs))
        .map(|(a, b)| obs.uv[a].distance(obs.uv[b]))
        .fold(0.0, f64::max);
    Some((obs.mean_seen(&FACE)?, size.max(5.0)))
}

/// Whether two observations show faces apart by more than DISTINCT_FACES
/// face sizes: two people, however much their boxes overlap (a rear
/// passenger over the front one's shoulder).
pub fn distinct_faces(a: &Observation, b: &Observation) -> bool {
    let (Some((ca, sa)), Some((cb, sb))) = (face_of(a), face_of(b)) else {
        return false;
    };
    ca.distance(cb) > DISTINCT_FACES * sa.max(sb)
}

/// One frame's stature estimate from the floor plane: the standing ankle's ray
/// meets the floor (at ankle height), and the eyes' ray is brought to the
/// vertical line through that point (paper 4.1). The standing ankle is the
/// lower in the image of those that may `touch` the floor (left, right).
/// None when no such foot or the eyes are not seen, or the geometry is
/// degenerate.
pub fn height_sample(
    cam: &Camera,
    floor: &Floor,
    obs: &Observation,
    ankle_height: f64,
    touch: [bool; 2],
) -> Option<f64> {
    // The lower ankle in the image is the one on the ground.
    let ankle = [coco::LEFT_ANKLE, coco::RIGHT_ANKLE]
        .into_iter()
        .zip(touch)
        .filter(|&(k, may)| may && obs.conf[k] > 0.0)
        .map(|(k, _)| k)
        .max_by(|&a, &b| obs.uv[a].y.total_cmp(&obs.uv[b].y))?;
    let eyes = obs.mean_seen(&[coco::LEFT_EYE, coco::RIGHT_EYE])?;
    let foot = floor.intersect(cam.ray(obs.uv[ankle]), ankle_height)?;
    let d = cam.ray(eyes);
    // Closest point between the eye ray t*d and the line foot + s*up.
    let up = floor.up;
    let (a, b, c) = (d.dot(d), d.dot(up), up.dot(up));
    let (dd, e) = (d.dot(foot), up.dot(foot));
    let den = a * c - b * b;
    if den.abs() < 1e-9 {
        return None;
    }
    // Minimise |t d - foot - s up|^2 over t, s.
    let s = (b * dd - a * e) / den;
    let t = (c * dd - b * e) / den;
    if t <= 0.0 || s <= 0.3 {
        return None;
    }
    let eye_height = floor.height_of(foot + up * s);
    Some(BodyDims::stature_from_eye_height(eye_height))
}

/// The share of `stature` at which the pose `sites` (camera frame) holds
/// its eyes above the floor under its lower ankle (at `ankle_height`):
/// about 0.936 standing straight, less when crouched, seated,
/// bent or sitting down. A shape's ratio, so a skeleton of the wrong
/// stature tells it as well.
pub fn eye_share(
    floor: &Floor,
    sites: &[DVec3; NUM_KEYPOINTS],
    ankle_height: f64,
    stature: f64,
) -> f64 {
    let eyes = (sites[coco::LEFT_EYE] + sites[coco::RIGHT_EYE]) / 2.0;
    (floor.height_of(eyes) - floor.lower_ankle_height(sites) + ankle_height) / stature
}

/// The camera-frame point at depth `z` on the ray through `uv` (ideal
/// pixels), then `drop` metres down the body's vertical.
fn at_depth(cam: &Camera, skel: &Skeleton, uv: DVec2, z: f64, drop: f64) -> DVec3 {
    let ray = cam.ray(uv);
    ray * (z / ray.z) + skel.base * DVec3::Y * drop
}

/// Initial parameters of a new skeleton (paper 4.2), by its [`anchor`].
/// By the torso the root sits on the ray through the 2D mid-hip at depth
/// z = torso * f / torso_2d (eq. 2-3; the paper's 0.3 H is our skeleton's
/// own torso length, 0.30 H); by the shoulders (hips unseen), a torso
/// below the mid-shoulder at the depth of the shoulder width; by the head
/// (one shoulder), a torso and the eyes' height below the face at the
/// depth of its size ([`head_depth`]); without an anchor (the paper's
/// ablation without localisation), 3 m straight ahead. Facing: a person
/// whose left shoulder appears right of the right shoulder faces the
/// camera.
pub fn initial_pose(
    cam: &Camera,
    skel: &Skeleton,
    obs: &Observation,
    anchor: Option<Anchor>,
    posture: Posture,
) -> [f64; NUM_DOFS] {
    let mut q = posture.pose();
    let f = 0.5 * (cam.fx + cam.fy);
    let shoulders = [coco::LEFT_SHOULDER, coco::RIGHT_SHOULDER];
    let ahead = DVec3::new(0.0, 0.0, 3.0);
    let root = match anchor {
        Some(Anchor::Torso { hip, length }) => {
            at_depth(cam, skel, hip, skel.dims.torso * f / length, 0.0)
        }
        // Upper body only (a car seat, a desk): depth from the shoulder
        // width, the root one torso length below the mid-shoulder.
        Some(Anchor::Shoulders) => {
            let w2d = obs.uv[shoulders[0]].distance(obs.uv[shoulders[1]]);
            let mid = (obs.uv[shoulders[0]] + obs.uv[shoulders[1]]) * 0.5;
            let z = skel.dims.shoulder_width * f / w2d.max(1.0);
            at_depth(cam, skel, mid, z, skel.dims.torso)
        }
        // A head over a seat back: depth from the face's size, the root
        // the eyes' height above the shoulders and a torso below the face.
        Some(Anchor::Head) => match head_depth(cam, skel, obs) {
            Some((z, face)) => {
                let drop = skel.dims.eye_above_shoulder + skel.dims.torso;
                at_depth(cam, skel, face, z, drop)
            }
            None => ahead,
        },
        None => ahead,
    };
    q[dof::TX] = root.x;
    q[dof::TY] = root.y;
    q[dof::TZ] = root.z;
    let (l, r) = (coco::LEFT_SHOULDER, coco::RIGHT_SHOULDER);
    if obs.conf[l] > 0.0 && obs.conf[r] > 0.0 && obs.uv[l].x < obs.uv[r].x {
        q[dof::YAW] = std::f64::consts::PI;
    }
    q
}

/// Least spread assumed for one frame's stature sample, m (a few pixels of
/// keypoint noise at the eyes and the ankle), so that a few samples that
/// happen to agree do not claim millimetres.
const SAMPLE_SD_MIN_M: f64 = 0.02;

/// The robust height of a track's first frames: the median of up to
/// `capacity` per-frame samples, then frozen. Fixed capacity, no allocation
/// after construction.
#[derive(Debug, Clone)]
pub struct HeightEstimator {
    samples: Vec<f64>,
    scratch: Vec<f64>,
    capacity: usize,
    frames: u32,
    frozen: bool,
}

impl HeightEstimator {
    pub fn new(capacity: usize) -> Self {
        HeightEstimator {
            samples: Vec::with_capacity(capacity),
            scratch: Vec::with_capacity(capacity),
            capacity,
            frames: 0,
            frozen: false,
        }
    }

    pub fn reset(&mut self) {
        self.samples.clear();
        self.frames = 0;
        self.frozen = false;
    }

    pub fn is_frozen(&self) -> bool {
        self.frozen
    }

    /// Adds one frame (with or without a sample); freezes after `capacity` frames.
    pub fn add(&mut self, sample: Option<f64>) {
        if self.frozen {
            return;
        }
        if let Some(s) = sample.filter(|s| s.is_finite()) {
            self.samples.push(s);
        }
        self.frames += 1;
        if self.frames as usize >= self.capacity {
            self.frozen = true;
        }
    }

    /// The stature, m: the median of the samples clamped to `[lo, hi]`
    /// (None without samples), and its standard uncertainty: the median's
    /// standard error (1.2533 sigma / sqrt(n), sigma from the samples'
    /// median absolute deviation, at least SAMPLE_SD_MIN_M) combined with
    /// the eye height's own spread at a given stature; the adult
    /// population's spread without samples, or when the median lies
    /// outside `[lo, hi]` (the stature is then the clamp, not a measurement).
    pub fn measure(&mut self, lo: f64, hi: f64) -> (Option<f64>, f64) {
        let Some(m) = median(&mut self.scratch, self.samples.iter().copied()) else {
            return (None, ADULT_STATURE_SD_M);
        };
        if !(lo..=hi).contains(&m) {
            return (Some(m.clamp(lo, hi)), ADULT_STATURE_SD_M);
        }
        let deviations = self.samples.iter().map(|s| (s - m).abs());
        let mad = median(&mut self.scratch, deviations).expect("samples");
        let sigma = (1.4826 * mad).max(SAMPLE_SD_MIN_M);
        let se = 1.2533 * sigma / (self.samples.len() as f64).sqrt();
        (Some(m), se.hypot(HEIGHT_RATIO_SD_M))
    }
}

/// The median (upper middle element) of `values`, sorted in `scratch`
/// (no allocation within its capacity); None without values.
fn median(scratch: &mut Vec<f64>, values: impl Iterator<Item = f64>) -> Option<f64> {
    scratch.clear();
    scratch.extend(values);
    let mid = scratch.len() / 2;
    (!scratch.is_empty()).then(|| *scratch.select_nth_unstable_by(mid, f64::total_cmp).1)
}

fn point_in_image(cam: &Camera, p: DVec3) -> bool {
    p.z > 0.05 && cam.in_image(cam.distort(cam.project(p)))
}

/// Whether at least `min` of the skeleton's projected sites fall in the image.
pub fn sites_in_image(cam: &Camera, sites: &[DVec3; NUM_KEYPOINTS], min: usize) -> bool {
    sites.iter().filter(|p| point_in_image(cam, **p)).count() >= min
}

/// Whether a person counts as in view: the body centre (mid-hip) is in the
/// image and so are at least 8 of its 17 points; or, for a person seen from
/// the chest up (a car seat, a desk), the head and both shoulders are.
/// People at the image border are still tracked, but only counted once
/// this holds.
pub fn in_view(cam: &Camera, sites: &[DVec3; NUM_KEYPOINTS]) -> bool {
    let root = coco::mid_hip(sites);
    let upper = [coco::NOSE, coco::LEFT_SHOULDER, coco::RIGHT_SHOULDER];
    (point_in_image(cam, root) && sites_in_image(cam, sites, 8))
        || upper.iter().all(|&k| point_in_image(cam, sites[k]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(h: f64) -> (Camera, Floor, Skeleton, Observation, [f64; NUM_DOFS]) {
        let mut cam = Camera::pinhole(640, 480, 600.0, 600.0, 320.0, 240.0);
        let floor = Floor::from_mounting(1.5, 10.0, 0.0);
        cam.floor = Some(floor);
        let mut skel = Skeleton::new(BodyDims::from_stature(h));
        skel.base = Skeleton::base_for_up(floor.up);
        // Stand 4 m ahead on the floor.
        let ahead = skel.base * DVec3::Z;
        let ground = -floor.up * floor.camera_height + ahead * 4.0;
        let root = ground + floor.up * skel.dims.hip_height;
        let mut q = [0.0; NUM_DOFS];
        q[dof::TX] = root.x;
        q[dof::TY] = root.y;
        q[dof::TZ] = root.z;
        let obs = Observation::perfect(&skel, &cam, &q, 0.9);
        (cam, floor, skel, obs, q)
    }

    #[test]
    fn height_from_the_floor_recovers_stature() {
        for h in [1.5, 1.7, 1.95] {
            let (cam, floor, skel, obs, _) = scene(h);
            let est = height_sample(&cam, &floor, &obs, skel.dims.ankle_height, [true; 2]).unwrap();
            assert!((est - h).abs() < 0.01, "{h}: {est}");
        }
    }

    /// `eye_share` of `skel` posed at `q`, read against its own stature.
    fn share_at(floor: &Floor, skel: &Skeleton, q: &[f64; NUM_DOFS]) -> f64 {
        let mut pose = crate::body::Pose::default();
        skel.forward(q, &mut pose);
        let sites = std::array::from_fn(|k| skel.site(&pose, k));
        eye_share(floor, &sites, skel.dims.ankle_height, skel.dims.stature)
    }

    #[test]
    fn the_eyes_share_of_stature_tells_standing_from_seated() {
        let (_, floor, skel, _, q) = scene(1.7);
        let standing = share_at(&floor, &skel, &q);
        assert!((standing - 0.936).abs() < 0.01, "{standing}");
        // The seated neutral (hips and knees flexed) at the same root.
        let mut seated = Posture::Seated.pose();
        seated[dof::TX..=dof::TZ].copy_from_slice(&q[dof::TX..=dof::TZ]);
        let sitting = share_at(&floor, &skel, &seated);
        assert!(sitting < 0.8, "{sitting}");
        // A shape's ratio: a taller body standing the same way gives it.
        let (_, floor, tall, _, q) = scene(1.9);
        let s = share_at(&floor, &tall, &q);
        assert!((s - standing).abs() < 0.005, "{s} vs {standing}");
    }

    #[test]
    fn initial_root_depth_follows_torso_length() {
        let (cam, _, skel, obs, q) = scene(1.8);
        assert!(matches!(anchor(&obs), Some(Anchor::Torso { .. })));
        let q0 = initial_pose(&cam, &skel, &obs, anchor(&obs), Posture::Standing);
        // Upright torso seen at 10 degrees pitch: foreshortening is small.
        assert!(
            (q0[dof::TZ] - q[dof::TZ]).abs() / q[dof::TZ] < 0.03,
            "{} vs {}",
            q0[dof::TZ],
            q[dof::TZ]
        );
        assert_eq!(q0[dof::YAW], 0.0, "faces the camera");
        let q1 = initial_pose(&cam, &skel, &obs, None, Posture::Standing);
        assert_eq!((q1[dof::TX], q1[dof::TY], q1[dof::TZ]), (0.0, 0.0, 3.0));
        let mut back = obs;
        back.uv.swap(coco::LEFT_SHOULDER, coco::RIGHT_SHOULDER);
        assert!(
            initial_pose(&cam, &skel, &back, anchor(&back), Posture::Standing)[dof::YAW] > 3.0,
            "seen from behind"
        );
    }

    #[test]
    fn upper_body_only_is_placed_from_the_shoulder_width() {
        let (cam, _, skel, mut obs, q) = scene(1.75);
        for k in coco::LEFT_HIP..=coco::RIGHT_ANKLE {
            obs.conf[k] = 0.0;
        }
        assert!(obs.torso_2d().is_none() && anchor(&obs) == Some(Anchor::Shoulders));
        let q0 = initial_pose(&cam, &skel, &obs, anchor(&obs), Posture::Standing);
        let err = (q0[dof::TZ] - q[dof::TZ]).abs() / q[dof::TZ];
        assert!(err < 0.05, "depth {} vs {}", q0[dof::TZ], q[dof::TZ]);
        let root_err = DVec3::new(q0[0] - q[0], q0[1] - q[1], q0[2] - q[2]).length();
        assert!(root_err < 0.25, "root off by {root_err} m");
    }

    #[test]
    fn a_head_over_a_seat_back_is_placed_from_the_face_size() {
        let (cam, _, skel, obs, q) = scene(1.75);
        // Face and the left shoulder seen, as over a headrest.
        let mut over = obs;
        for k in coco::RIGHT_SHOULDER..NUM_KEYPOINTS {
            over.conf[k] = 0.0;
        }
        assert_eq!(anchor(&over), Some(Anchor::Head));
        let q0 = initial_pose(&cam, &skel, &over, anchor(&over), Posture::Standing);
        let err = (q0[dof::TZ] - q[dof::TZ]).abs() / q[dof::TZ];
        assert!(err < 0.05, "depth {} vs {}", q0[dof::TZ], q[dof::TZ]);
        let root_err = DVec3::new(q0[0] - q[0], q0[1] - q[1], q0[2] - q[2]).length();
        assert!(root_err < 0.25, "root off by {root_err} m");
        // A head turned away (a passenger looking out of the window)
        // shortens the ear pair; the other pairs keep the bound near.
        for yaw in [0.6f64, 1.0, 1.57] {
            let mut qt = q;
            qt[dof::YAW] = yaw;
            let turned = Observation::perfect(&skel, &cam, &qt, 0.9);
            let (z, _) = head_depth(&cam, &skel, &turned).unwrap();
            let mut pose = crate::body::Pose::default();
            skel.forward(&qt, &mut pose);
            let face = FACE.iter().map(|&k| skel.site(&pose, k).z).sum::<f64>() / 5.0;
            assert!(
                z > face * 0.95 && z < face * 1.2,
                "yaw {yaw}: {z} vs {face}"
            );
        }
        // Eyes and nose alone are too close together to size a head.
        let mut eyes = over;
        eyes.conf[coco::LEFT_EAR] = 0.0;
        eyes.conf[coco::RIGHT_EAR] = 0.0;
        assert!(head_depth(&cam, &skel, &eyes).is_none() && anchor(&eyes).is_none());
        // Hips alone place nobody either.
        let mut hips = obs;
        for k in 0..NUM_KEYPOINTS {
            if k != coco::LEFT_HIP && k != coco::RIGHT_HIP {
                hips.conf[k] = 0.0;
            }
        }
        assert!(anchor(&hips).is_none());
    }

    #[test]
    fn faces_apart_are_two_people_a_repeated_face_is_one() {
        let (_, _, _, obs, _) = scene(1.75);
        let (_, size) = face_of(&obs).unwrap();
        let shifted = |dx: f64| {
            let mut o = obs;
            o.uv.iter_mut().for_each(|p| p.x += dx);
            o
        };
        assert!(!distinct_faces(&obs, &shifted(0.3 * size)), "a repeat");
        assert!(distinct_faces(&obs, &shifted(1.2 * size)), "two heads");
        let mut faceless = shifted(3.0 * size);
        for k in FACE {
            faceless.conf[k] = 0.0;
        }
        assert!(!distinct_faces(&obs, &faceless), "no face, no claim");
        // Two face points are too few to place a face's centre.
        let mut two = shifted(3.0 * size);
        for k in [coco::NOSE, coco::LEFT_EAR, coco::RIGHT_EAR] {
            two.conf[k] = 0.0;
        }
        assert!(!distinct_faces(&obs, &two), "two points");
    }

    #[test]
    fn height_estimator_is_a_robust_frozen_median() {
        let mut e = HeightEstimator::new(5);
        assert_eq!(e.measure(1.4, 2.1).0, None);
        for s in [Some(1.80), Some(1.82), None, Some(3.5), Some(1.78)] {
            e.add(s);
        }
        assert!(e.is_frozen());
        e.add(Some(1.2));
        assert_eq!(e.measure(1.4, 2.1).0, Some(1.82));
        let mut f = HeightEstimator::new(3);
        f.add(Some(0.9));
        assert_eq!(f.measure(1.4, 2.1).0, Some(1.4), "clamped");
    }

    #[test]
    fn height_uncertainty_shrinks_with_agreeing_samples_to_the_tables_spread() {
        let mut e = HeightEstimator::new(100);
        assert_eq!(
            e.measure(1.4, 2.1).1,
            ADULT_STATURE_SD_M,
            "nothing measured"
        );
        e.add(Some(1.80));
        let one = e.measure(1.4, 2.1).1;
        let floor = (1.2533 * SAMPLE_SD_MIN_M).hypot(HEIGHT_RATIO_SD_M);
        assert!((one - floor).abs() < 1e-12, "one sample: {one}");
        // Samples +-0.05 m around 1.80: sigma 0.074 (MAD 0.05), n = 40.
        for i in 0..39 {
            e.add(Some(if i % 2 == 0 { 1.75 } else { 1.85 }));
        }
        let many = e.measure(1.4, 2.1).1;
        let expect = (1.2533 * 1.4826 * 0.05 / 40f64.sqrt()).hypot(HEIGHT_RATIO_SD_M);
        assert!((many - expect).abs() < 1e-9, "{many} vs {expect}");
        // However many frames agree, the eye height's spread stays.
        let mut g = HeightEstimator::new(1000);
        for _ in 0..1000 {
            g.add(Some(1.7));
        }
        assert!(
            (g.measure(1.4, 2.1).1 - (1.2533 * 0.02 / 1000f64.sqrt()).hypot(0.015)).abs() < 1e-12
        );
        // A median outside the clamp is no measurement of the clamped value.
        assert_eq!(g.measure(1.75, 2.1).1, ADULT_STATURE_SD_M);
    }
}
