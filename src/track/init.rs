//! Starting a new person: the initial root placement from torso length and
//! focal length (paper 4.2, eq. 2-3), from the face or the shoulders when
//! that is all there is, facing from shoulder order, and whether a person
//! counts as in view. Their stature is `stature`'s.

use crate::body::skeleton::dof;
use crate::body::{Skeleton, NUM_DOFS};
use crate::camera::Camera;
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
    seen_from(obs, 0.0)
}

/// Keypoints seen with confidence `conf` or more.
pub fn seen_from(obs: &Observation, conf: f64) -> usize {
    obs.conf.iter().filter(|&&c| c > 0.0 && c >= conf).count()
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
    use crate::track::stature::tests::scene;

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
}
