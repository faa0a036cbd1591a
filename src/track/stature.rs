//! A track's stature: one frame's sample from the floor plane (the
//! standing ankle and the eyes, paper 4.1) or, for someone whose legs the
//! image's lower edge cuts off, from the hips and eyes; each sample's
//! spread from the body tables; and the robust estimator over a track's
//! first frames that gives `height_m` and `height_sd_m`.

use crate::body::anthropometry::{ADULT_STATURE_SD_M, HEIGHT_RATIO_SD_M, HIP_HEIGHT_SD_M};
use crate::body::BodyDims;
use crate::camera::{Camera, Floor};
use crate::coco::{self, NUM_KEYPOINTS};
use crate::fit::Observation;
use glam::{DVec2, DVec3};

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
/// The eyes stand at `share` of stature (`eye_share` of the last fit; None:
/// standing straight), never more than standing straight. None when no
/// such foot or the eyes are not seen, or the geometry is degenerate.
pub fn height_sample(
    cam: &Camera,
    floor: &Floor,
    obs: &Observation,
    ankle_height: f64,
    touch: [bool; 2],
    share: Option<f64>,
) -> Option<StatureSample> {
    let ankle = standing_ankle(obs, touch)?;
    let eyes = obs.mean_seen(&[coco::LEFT_EYE, coco::RIGHT_EYE])?;
    let foot = floor.intersect(cam.ray(obs.uv[ankle]), ankle_height)?;
    let eye_height = eye_height_over(cam, floor, eyes, foot)?;
    let straight = BodyDims::stature_from_eye_height(eye_height);
    let upright = BodyDims::eye_height(1.0);
    let held = share.map_or(1.0, |s| (upright / s).max(1.0));
    Some(StatureSample::from_eyes(straight * held))
}

/// The standing ankle of `obs`: of the seen ankles whose foot may `touch`
/// the floor (left, right), the lower in the image, the one on the
/// ground. None when no such foot is seen.
pub fn standing_ankle(obs: &Observation, touch: [bool; 2]) -> Option<usize> {
    [coco::LEFT_ANKLE, coco::RIGHT_ANKLE]
        .into_iter()
        .zip(touch)
        .filter(|&(k, may)| may && obs.conf[k] > 0.0)
        .map(|(k, _)| k)
        .max_by(|&a, &b| obs.uv[a].y.total_cmp(&obs.uv[b].y))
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
    let v = coco::mid_eye(sites) - coco::mid_hip(sites);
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
    (floor.height_of(coco::mid_eye(sites)) - floor.lower_ankle_height(sites) + ankle_height)
        / stature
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

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::body::skeleton::dof;
    use crate::body::{Skeleton, NUM_DOFS};
    use crate::fit::Posture;

    /// A person of stature `h` 4 m before a pinhole (f = 600) mounted 1.5 m
    /// high pitched 10 degrees ([`scene_at`]).
    pub(in crate::track) fn scene(
        h: f64,
    ) -> (Camera, Floor, Skeleton, Observation, [f64; NUM_DOFS]) {
        scene_at(h, 600.0, (1.5, 10.0), 4.0)
    }

    /// A person of stature `h` standing `ahead` metres ahead on the floor of
    /// a 640x480 pinhole of focal length `f` mounted at `mount` (height m,
    /// pitch degrees); every keypoint seen, in the image or not.
    pub(in crate::track) fn scene_at(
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
            let est = height_sample(&cam, &floor, &obs, skel.dims.ankle_height, [true; 2], None)
                .unwrap()
                .stature;
            assert!((est - h).abs() < 0.01, "{h}: {est}");
        }
    }

    /// Someone on bent knees (thighs 0.4 rad forward, knees bent 0.8) holds
    /// the eyes lower than standing straight: taken for straight they are
    /// measured short; at the share of stature their pose holds the eyes at
    /// (`eye_share`, what the tracker passes from the last fit), their
    /// stature. A share above standing straight's measures no one shorter.
    #[test]
    fn someone_on_bent_knees_is_measured_at_the_eyes_share_of_their_pose() {
        let h = 1.75;
        let (cam, floor, skel, _, mut q) = scene(h);
        for (hip, knee) in [(dof::L_HIP, dof::L_KNEE), (dof::R_HIP, dof::R_KNEE)] {
            (q[hip], q[knee]) = (-0.4, 0.8);
        }
        // Down onto the floor again, ankles at ankle height.
        let drop = floor.lower_ankle_height(&skel.sites(&q)) - skel.dims.ankle_height;
        for (a, v) in (floor.up * -drop).to_array().into_iter().enumerate() {
            q[dof::TX + a] += v;
        }
        let sites = skel.sites(&q);
        assert!((floor.lower_ankle_height(&sites) - skel.dims.ankle_height).abs() < 1e-9);
        let share = eye_share(&floor, &sites, skel.dims.ankle_height, h);
        assert!(share > 0.86 && share < 0.92, "{share}");
        let obs = Observation::perfect(&skel, &cam, &q, 0.9);
        let ankle = skel.dims.ankle_height;
        let at = |share| height_sample(&cam, &floor, &obs, ankle, [true; 2], share).unwrap();
        let straight = at(None).stature;
        assert!(straight < h - 0.05, "{straight}");
        assert!(
            (at(Some(share)).stature - h).abs() < 0.01,
            "{:?}",
            at(Some(share))
        );
        assert_eq!(at(Some(0.99)).stature, straight);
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
            let ahead = eyes_ahead(&floor, &skel.sites(&q));
            assert!((ahead.length() - 0.08).abs() < 0.01, "{ahead}");
            let ankles = [coco::LEFT_ANKLE, coco::RIGHT_ANKLE].map(|k| obs.conf[k]);
            assert_eq!(ankles, [0.0; 2], "{h}: the feet are out of view");
            assert_eq!(
                height_sample(&cam, &floor, &obs, skel.dims.ankle_height, [true; 2], None),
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
        let ahead = eyes_ahead(&floor, &skel.sites(&q));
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
        let sites = skel.sites(q);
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
