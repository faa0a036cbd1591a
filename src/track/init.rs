//! Starting a new person: height from the floor plane (paper 4.1), the
//! initial root placement from torso length and focal length (4.2, eq. 2-3),
//! facing from shoulder order, and the robust height refinement over a
//! track's first frames; for someone whose legs the image's lower edge cuts
//! off, the height from the hips and eyes instead.

use crate::body::anthropometry::{ADULT_STATURE_SD_M, HEIGHT_RATIO_SD_M, HIP_HEIGHT_SD_M};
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

/// One frame's stature measurement and the spread the body tables leave in
/// it at that geometry (however well the keypoints are seen), m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StatureSample {
    pub stature: f64,
    pub tables_sd: f64,
}

impl StatureSample {
    /// A stature from the eye height (the eyes' share of stature spreads
    /// by `HEIGHT_RATIO_SD_M`).
    pub fn from_eyes(stature: f64) -> Self {
        StatureSample {
            stature,
            tables_sd: HEIGHT_RATIO_SD_M,
        }
    }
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
) -> Option<StatureSample> {
    // The lower ankle in the image is the one on the ground.
    let ankle = [coco::LEFT_ANKLE, coco::RIGHT_ANKLE]
        .into_iter()
        .zip(touch)
        .filter(|&(k, may)| may && obs.conf[k] > 0.0)
        .map(|(k, _)| k)
        .max_by(|&a, &b| obs.uv[a].y.total_cmp(&obs.uv[b].y))?;
    let eyes = obs.mean_seen(&[coco::LEFT_EYE, coco::RIGHT_EYE])?;
    let foot = floor.intersect(cam.ray(obs.uv[ankle]), ankle_height)?;
    let eye_height = eye_height_over(cam, floor, eyes, foot)?;
    Some(StatureSample::from_eyes(BodyDims::stature_from_eye_height(
        eye_height,
    )))
}

/// The height above the floor at which the eyes' ray (`eyes`, ideal
/// pixels) passes the vertical line through camera-frame point `base`: the
/// point of that line closest to the ray. None when the ray runs along
/// the vertical, or the eyes would lie behind the camera or less than 0.3 m
/// above `base`.
fn eye_height_over(cam: &Camera, floor: &Floor, eyes: DVec2, base: DVec3) -> Option<f64> {
    let (t, s) = closest_on_vertical(cam.ray(eyes), floor.up, base)?;
    (t > 0.0 && s > 0.3).then(|| floor.height_of(base + floor.up * s))
}

/// The points closest to each other of the ray `t * d` and the line
/// `base + s * up`: (t, s), linear in `base`; None when they run parallel.
fn closest_on_vertical(d: DVec3, up: DVec3, base: DVec3) -> Option<(f64, f64)> {
    let (a, b, c) = (d.dot(d), d.dot(up), up.dot(up));
    let (dd, e) = (d.dot(base), up.dot(base));
    let den = a * c - b * b;
    // Minimise |t d - base - s up|^2 over t, s.
    (den.abs() >= 1e-9).then(|| ((c * dd - b * e) / den, (b * dd - a * e) / den))
}

/// Whether the image's lower edge cuts off `obs`'s legs: no ankle is seen,
/// and a torso's length below the lowest seen hip or knee lies below the
/// image (someone close to the camera, not someone whose legs a nearer
/// person or a desk hides).
pub fn legs_below_image(cam: &Camera, obs: &Observation) -> bool {
    if obs.conf[coco::LEFT_ANKLE] > 0.0 || obs.conf[coco::RIGHT_ANKLE] > 0.0 {
        return false;
    }
    let Some(torso) = obs.torso_2d() else {
        return false;
    };
    let legs = [
        coco::LEFT_HIP,
        coco::RIGHT_HIP,
        coco::LEFT_KNEE,
        coco::RIGHT_KNEE,
    ];
    let lowest = (legs.into_iter().filter(|&k| obs.conf[k] > 0.0))
        .map(|k| obs.uv[k])
        .max_by(|a, b| a.y.total_cmp(&b.y));
    lowest.is_some_and(|p| cam.distort(p + DVec2::Y * torso).y >= cam.height as f64)
}

/// One frame's stature of a person standing upright whose feet are not
/// seen, from the hips and eyes alone: both on one vertical line, the
/// mid-hip at the tables' hip height and the eyes at their eye height of
/// the same stature, the eyes `eyes_ahead` (camera frame, horizontal) off
/// the hips' vertical (a face is 8 cm before it; at 1 m from the camera,
/// taken for the hips' vertical it would move the eyes by 8 % of their
/// height below or above the camera). Along the hips' ray both heights
/// are affine, so two trial distances give the one where they agree. Its
/// tables' spread is the hips' and the eyes' at this geometry: with the
/// camera at eye height the eyes' ray alone gives the stature (the hips
/// only the distance); with it at hip height the hips give it (a
/// hip-height residual of 25 mm is 41 mm of stature). None when the hips
/// or eyes are not seen or the geometry is degenerate.
pub fn upper_height_sample(
    cam: &Camera,
    floor: &Floor,
    obs: &Observation,
    eyes_ahead: DVec3,
) -> Option<StatureSample> {
    let eyes = cam.ray(obs.mean_seen(&[coco::LEFT_EYE, coco::RIGHT_EYE])?);
    let hips = cam.ray(obs.mean_seen(&[coco::LEFT_HIP, coco::RIGHT_HIP])?);
    // The mid-hip `r` along its ray: the eyes' ray's closest approach to
    // the face's vertical (t along the eyes' ray, s above the hips), the
    // hips' height and the eyes'.
    let at = |r: f64| {
        let base = hips * r + eyes_ahead;
        let (t, s) = closest_on_vertical(eyes, floor.up, base)?;
        let hip = floor.height_of(base);
        Some((t, s, hip, hip + s))
    };
    // How far the eyes stand above the eye height of the stature whose
    // hips stand at the hips' height.
    let miss = |(_, _, hip, eye): (f64, f64, f64, f64)| {
        eye - BodyDims::eye_height(BodyDims::stature_from_hip_height(hip))
    };
    let (r0, r1) = (1.0, 2.0);
    let (m0, m1) = (miss(at(r0)?), miss(at(r1)?));
    let slope = (m1 - m0) / (r1 - r0);
    if slope.abs() < 1e-6 {
        return None;
    }
    let r = r0 - m0 / slope;
    let (t, s, hip, eye) = at(r)?;
    // Heights relative to the camera's: the eyes' equation against the
    // hips' gives the stature, each residual scaled by the other's lever.
    let (e, p) = (eye - floor.camera_height, hip - floor.camera_height);
    let den = BodyDims::eye_height(1.0) * p - BodyDims::hip_height_slope() * e;
    if !(r > 0.0 && t > 0.0 && s > 0.3 && den.abs() > 1e-6) {
        return None;
    }
    Some(StatureSample {
        stature: BodyDims::stature_from_eye_height(eye),
        tables_sd: (e * HIP_HEIGHT_SD_M).hypot(p * HEIGHT_RATIO_SD_M) / den.abs(),
    })
}

/// The horizontal offset (camera frame) of the pose `sites`' mid-eye from
/// its mid-hip: where the face stands off the hips' vertical.
pub fn eyes_ahead(floor: &Floor, sites: &[DVec3; NUM_KEYPOINTS]) -> DVec3 {
    let v = (sites[coco::LEFT_EYE] + sites[coco::RIGHT_EYE]) / 2.0 - coco::mid_hip(sites);
    v - floor.up * v.dot(floor.up)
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
    /// The sum of the samples' tables' variances.
    tables_var: f64,
    scratch: Vec<f64>,
    capacity: usize,
    frames: u32,
    frozen: bool,
}

impl HeightEstimator {
    pub fn new(capacity: usize) -> Self {
        HeightEstimator {
            samples: Vec::with_capacity(capacity),
            tables_var: 0.0,
            scratch: Vec::with_capacity(capacity),
            capacity,
            frames: 0,
            frozen: false,
        }
    }

    pub fn reset(&mut self) {
        self.samples.clear();
        self.tables_var = 0.0;
        self.frames = 0;
        self.frozen = false;
    }

    pub fn is_frozen(&self) -> bool {
        self.frozen
    }

    /// Adds one frame (with or without a sample); freezes after `capacity` frames.
    pub fn add(&mut self, sample: Option<StatureSample>) {
        if self.frozen {
            return;
        }
        if let Some(s) = sample.filter(|s| s.stature.is_finite()) {
            self.samples.push(s.stature);
            self.tables_var += s.tables_sd * s.tables_sd;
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
    /// the samples' tables' spread (root mean square: the eye height's own
    /// spread at a given stature, or the hips' and eyes'); the adult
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
        let tables = (self.tables_var / self.samples.len() as f64).sqrt();
        (Some(m), se.hypot(tables))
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
        scene_at(h, 600.0, (1.5, 10.0), 4.0)
    }

    /// A person of stature `h` standing `ahead` metres ahead on the floor of
    /// a 640x480 pinhole of focal length `f` mounted at `mount` (height m,
    /// pitch degrees); every keypoint seen, in the image or not.
    fn scene_at(
        h: f64,
        f: f64,
        mount: (f64, f64),
        ahead: f64,
    ) -> (Camera, Floor, Skeleton, Observation, [f64; NUM_DOFS]) {
        let mut cam = Camera::pinhole(640, 480, f, f, 320.0, 240.0);
        let floor = Floor::from_mounting(mount.0, mount.1, 0.0);
        cam.floor = Some(floor);
        let mut skel = Skeleton::new(BodyDims::from_stature(h));
        skel.base = Skeleton::base_for_up(floor.up);
        let ground = -floor.up * floor.camera_height + skel.base * DVec3::Z * ahead;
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
            let est = height_sample(&cam, &floor, &obs, skel.dims.ankle_height, [true; 2])
                .unwrap()
                .stature;
            assert!((est - h).abs() < 0.01, "{h}: {est}");
        }
    }

    /// The keypoints outside the image not seen, as a detector reports them.
    fn in_image_only(cam: &Camera, obs: &mut Observation) {
        for k in 0..NUM_KEYPOINTS {
            if !cam.in_image(cam.distort(obs.uv[k])) {
                obs.conf[k] = 0.0;
            }
        }
    }

    /// Close before a kiosk's camera (1.75 m high, 15 degrees, f = 380) the
    /// image's lower edge cuts off the feet: the hips and eyes give the
    /// stature within a centimetre, with the camera near eye height a small
    /// tables' spread; with it at hip height, the hips' residual's 41 mm.
    /// Feet hidden in mid-image (a person 4 m away) are no such case.
    #[test]
    fn the_hips_and_eyes_measure_someone_whose_feet_the_image_cuts_off() {
        for h in [1.5, 1.7, 1.95] {
            let (cam, floor, skel, mut obs, q) = scene_at(h, 380.0, (1.75, 15.0), 1.1);
            in_image_only(&cam, &mut obs);
            let ahead = eyes_ahead(&floor, &sites_of(&skel, &q));
            assert!((ahead.length() - 0.08).abs() < 0.01, "{ahead}");
            let ankles = [coco::LEFT_ANKLE, coco::RIGHT_ANKLE].map(|k| obs.conf[k]);
            assert_eq!(ankles, [0.0; 2], "{h}: the feet are out of view");
            assert_eq!(
                height_sample(&cam, &floor, &obs, skel.dims.ankle_height, [true; 2]),
                None
            );
            assert!(legs_below_image(&cam, &obs), "{h}");
            let s = upper_height_sample(&cam, &floor, &obs, ahead).unwrap();
            assert!((s.stature - h).abs() < 0.005, "{h}: {s:?}");
            // The eyes 0.04-0.35 m from the camera's height.
            assert!(s.tables_sd > 0.015 && s.tables_sd < 0.026, "{h}: {s:?}");
            // Taken for the hips' vertical, the face's 8 cm put someone
            // whose eyes are below the camera short, one above it tall.
            let plumb = upper_height_sample(&cam, &floor, &obs, DVec3::ZERO).unwrap();
            let below = BodyDims::eye_height(h) < floor.camera_height;
            assert_eq!(plumb.stature < h - 0.005, below, "{h}: {plumb:?}");
        }
        // The camera at the hips' height: the hips' residual decides.
        let h = 1.7;
        let hips = BodyDims::from_stature(h).hip_height;
        let (cam, floor, skel, mut obs, q) = scene_at(h, 380.0, (hips, 0.0), 2.0);
        in_image_only(&cam, &mut obs);
        let ahead = eyes_ahead(&floor, &sites_of(&skel, &q));
        let s = upper_height_sample(&cam, &floor, &obs, ahead).unwrap();
        let lever = HIP_HEIGHT_SD_M / BodyDims::hip_height_slope();
        assert!((s.stature - h).abs() < 0.01, "{s:?}");
        assert!((s.tables_sd - lever).abs() < 1e-3, "{s:?} vs {lever}");
        // Feet hidden in the middle of the image.
        let (cam, _, _, mut obs, _) = scene_at(h, 380.0, (1.75, 15.0), 4.0);
        for k in [coco::LEFT_ANKLE, coco::RIGHT_ANKLE] {
            obs.conf[k] = 0.0;
        }
        assert!(!legs_below_image(&cam, &obs));
        // Seen feet: the floor's own sample, not this one.
        let (cam, _, _, obs, _) = scene_at(h, 380.0, (1.75, 15.0), 4.0);
        assert!(!legs_below_image(&cam, &obs));
    }

    /// `eye_share` of `skel` posed at `q`, read against its own stature.
    fn share_at(floor: &Floor, skel: &Skeleton, q: &[f64; NUM_DOFS]) -> f64 {
        let sites = sites_of(skel, q);
        eye_share(floor, &sites, skel.dims.ankle_height, skel.dims.stature)
    }

    /// The keypoint sites of `skel` posed at `q`.
    fn sites_of(skel: &Skeleton, q: &[f64; NUM_DOFS]) -> [DVec3; NUM_KEYPOINTS] {
        let mut pose = crate::body::Pose::default();
        skel.forward(q, &mut pose);
        std::array::from_fn(|k| skel.site(&pose, k))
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
            e.add(s.map(StatureSample::from_eyes));
        }
        assert!(e.is_frozen());
        e.add(Some(StatureSample::from_eyes(1.2)));
        assert_eq!(e.measure(1.4, 2.1).0, Some(1.82));
        let mut f = HeightEstimator::new(3);
        f.add(Some(StatureSample::from_eyes(0.9)));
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
        e.add(Some(StatureSample::from_eyes(1.80)));
        let one = e.measure(1.4, 2.1).1;
        let floor = (1.2533 * SAMPLE_SD_MIN_M).hypot(HEIGHT_RATIO_SD_M);
        assert!((one - floor).abs() < 1e-12, "one sample: {one}");
        // Samples +-0.05 m around 1.80: sigma 0.074 (MAD 0.05), n = 40.
        for i in 0..39 {
            e.add(Some(StatureSample::from_eyes(if i % 2 == 0 {
                1.75
            } else {
                1.85
            })));
        }
        let many = e.measure(1.4, 2.1).1;
        let expect = (1.2533 * 1.4826 * 0.05 / 40f64.sqrt()).hypot(HEIGHT_RATIO_SD_M);
        assert!((many - expect).abs() < 1e-9, "{many} vs {expect}");
        // However many frames agree, the eye height's spread stays.
        let mut g = HeightEstimator::new(1000);
        for _ in 0..1000 {
            g.add(Some(StatureSample::from_eyes(1.7)));
        }
        assert!(
            (g.measure(1.4, 2.1).1 - (1.2533 * 0.02 / 1000f64.sqrt()).hypot(0.015)).abs() < 1e-12
        );
        // A median outside the clamp is no measurement of the clamped value.
        assert_eq!(g.measure(1.75, 2.1).1, ADULT_STATURE_SD_M);
        // The tables' spread is the samples' root mean square: two from the
        // eyes and feet, two from the hips and eyes at 0.04 m.
        let mut m = HeightEstimator::new(10);
        for i in 0..4 {
            m.add(Some(StatureSample {
                stature: 1.8,
                tables_sd: if i < 2 { HEIGHT_RATIO_SD_M } else { 0.04 },
            }));
        }
        let tables = ((2.0 * HEIGHT_RATIO_SD_M.powi(2) + 2.0 * 0.04f64.powi(2)) / 4.0).sqrt();
        let expect = (1.2533 * SAMPLE_SD_MIN_M / 2.0).hypot(tables);
        assert!((m.measure(1.4, 2.1).1 - expect).abs() < 1e-12);
    }
}
