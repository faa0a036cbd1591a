//! Synthetic multi-person scenes with ground truth. Owns the simulated people
//! (bodies with individual proportions, gait, gestures, placement on the
//! floor; the performers of real motion come from `cast`) and the
//! simulated 2D detector (pixel noise scaled to the person's
//! size, dropped keypoints, occlusion by nearer people, the face of a head
//! turned away, left/right swaps, ghost detections), all deterministic from
//! the seed.
//!
//! Two random streams: the people (statures, proportions, gait phases) come
//! from the seed alone, so the truth of a scenario does not depend on the
//! noise level; the detector has its own stream.

use super::cast;
use super::clips::Class;
use super::performer::Performer;
pub use super::Scenario;
use super::{angles, Script, FPS};
use crate::body::skeleton::{dof, Pose, Skeleton, NUM_DOFS};
use crate::body::BodyDims;
use crate::camera::{Camera, Floor};
use crate::coco::{self, NUM_KEYPOINTS as K};
use crate::config::Config;
use crate::formats::{DetPerson, DetectionFrame, ImageSize};
use glam::{DMat3, DVec2, DVec3};
use rand::rngs::SmallRng;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// A generated scene: the camera config, the detector output and the truth,
/// frame by frame (`detections[i]` and `truth[i]` describe the same instant).
#[derive(Clone, Debug)]
pub struct Scene {
    /// A complete `[camera]` table (valid input of `Config::from_toml`).
    pub camera_toml: String,
    pub fps: f64,
    pub detections: Vec<DetectionFrame>,
    pub truth: Vec<TruthFrame>,
}

/// One simulated person at one instant; positions in the camera frame, metres.
#[derive(Serialize, Deserialize, Clone, Debug)]
pub struct TruthPerson {
    pub gt_id: u32,
    pub height_m: f64,
    /// Mid-hip point.
    pub root: [f64; 3],
    /// COCO-17 sites.
    pub keypoints3d: Vec<[f64; 3]>,
    /// Root inside the image and at least 8 keypoints inside the image.
    pub in_view: bool,
    /// What the person does: "scripted" (our own gait and gestures) or a
    /// motion class of the real clips ("walk", "run", "dance", ...).
    #[serde(default = "scripted")]
    pub motion: String,
    /// COCO indices of the keypoints the scene's fixed occluders (a car's
    /// seats and dashboard, an office's desks) hide from the camera: the
    /// detector reports none of them. Absent when nothing is hidden.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub hidden: Vec<usize>,
}

fn scripted() -> String {
    "scripted".into()
}

#[cfg(test)]
impl TruthPerson {
    /// The prediction that is exactly this person, under track id `id`.
    pub(crate) fn as_pose(&self, id: u32) -> crate::formats::PosePerson {
        crate::formats::PosePerson {
            id,
            score: 0.9,
            height_m: self.height_m,
            height_sd_m: 0.0,
            root: self.root,
            keypoints3d: self.keypoints3d.as_slice().try_into().unwrap(),
            keypoints_conf: [0.9; 17],
            t_first_seen: 0.0,
        }
    }
}

/// Every person present in the scene at one instant (in view or not).
#[derive(Serialize, Deserialize, Clone, Debug)]
pub struct TruthFrame {
    pub frame: u64,
    pub t: f64,
    pub persons: Vec<TruthPerson>,
}

impl Scene {
    /// The camera the scene was rendered with, built from `camera_toml`.
    pub fn camera(&self) -> Camera {
        camera_of(&self.camera_toml)
    }
}

fn camera_of(toml: &str) -> Camera {
    let cfg = Config::from_toml(toml, "<scenario camera>").expect("scenario camera is valid");
    Camera::from_config(&cfg.camera)
}

pub(super) fn normal(rng: &mut SmallRng) -> f64 {
    rng.sample(StandardNormal)
}

/// The floor point `a` metres to the camera's right and `b` metres forward of
/// the point below the camera; `base` is the body base for this floor.
pub fn floor_point(floor: &Floor, base: DMat3, a: f64, b: f64) -> DVec3 {
    -floor.up * floor.camera_height + base * DVec3::X * a + base * DVec3::Z * b
}

/// Yaw that makes a person face along floor direction `(da, db)`: the body's
/// forward is `R_y(yaw) * (0, 0, -1)` in the base frame.
pub fn heading(dir: DVec2) -> f64 {
    f64::atan2(-dir.x, -dir.y)
}

/// An angle in -pi..pi.
pub fn wrap(x: f64) -> f64 {
    (x + PI).rem_euclid(TAU) - PI
}

/// Camera-frame sites of `q` (root translation set here) standing at floor
/// point `(a, b)`, lowered or raised so the lower ankle is at ankle height.
pub fn place(skel: &Skeleton, floor: &Floor, at: DVec2, q: &[f64; NUM_DOFS]) -> [DVec3; K] {
    let root = floor_point(floor, skel.base, at.x, at.y) + floor.up * skel.dims.hip_height;
    let mut q = *q;
    q[dof::TX..=dof::TZ].copy_from_slice(&root.to_array());
    let sites = skel.sites(&q);
    let lift = floor.up * (skel.dims.ankle_height - floor.lower_ankle_height(&sites));
    sites.map(|p| p + lift)
}

/// Floor position and velocity at `t`; None outside the script's time span.
fn script_at(keys: &[(f64, f64, f64)], t: f64) -> Option<(DVec2, DVec2)> {
    let (first, last) = (keys[0], keys[keys.len() - 1]);
    if t < first.0 - 1e-9 || t > last.0 + 1e-9 {
        return None;
    }
    if keys.len() == 1 {
        return Some((DVec2::new(first.1, first.2), DVec2::ZERO));
    }
    let i = keys
        .windows(2)
        .position(|w| t <= w[1].0)
        .unwrap_or(keys.len() - 2);
    let (k0, k1) = (keys[i], keys[i + 1]);
    let p0 = DVec2::new(k0.1, k0.2);
    let v = (DVec2::new(k1.1, k1.2) - p0) / (k1.0 - k0.0);
    Some((p0 + v * (t - k0.0).max(0.0), v))
}

/// A simulated person and the state of their motion.
struct Actor {
    script: Script,
    skel: Skeleton,
    /// Floor distance of one gait cycle (two steps).
    stride: f64,
    phase: f64,
    amp: f64,
    yaw: f64,
    last: Option<DVec2>,
}

impl Actor {
    fn new(script: Script, floor: &Floor, rng: &mut SmallRng) -> Actor {
        let h = rng.random_range(1.50..1.95);
        let f: [f64; 8] = std::array::from_fn(|_| (1.0 + 0.03 * normal(rng)).clamp(0.92, 1.08));
        let dims = BodyDims::from_stature(h).scaled(&f);
        let mut skel = Skeleton::new(dims);
        skel.base = Skeleton::base_for_up(floor.up);
        Actor {
            script,
            skel,
            // 1.3 m/s at 0.9 gait cycles (1.8 steps) per second for 1.75 m.
            stride: 1.44 * dims.stature / 1.75,
            phase: rng.random_range(0.0..TAU),
            amp: 0.0,
            yaw: 0.0,
            last: None,
        }
    }

    /// Advances to time `t` (called once per frame, in order); the sites, or
    /// None while the person is not part of the scene.
    fn step(&mut self, t: f64, floor: &Floor) -> Option<[DVec3; K]> {
        let (pos, vel) = script_at(self.script.keys, t)?;
        let speed = vel.length();
        let target = match (speed > 0.05, self.script.gestures) {
            (true, _) => Some(heading(vel)),
            (false, true) => Some(0.0),
            (false, false) => None,
        };
        let dt = 1.0 / FPS;
        match self.last {
            None => {
                self.yaw = target.unwrap_or(0.0);
                self.amp = speed.min(1.0);
            }
            Some(prev) => {
                if let Some(y) = target {
                    self.yaw += wrap(y - self.yaw).clamp(-4.0 * dt, 4.0 * dt);
                }
                self.amp += (speed.min(1.0) - self.amp) * (1.0 - (-dt / 0.25).exp());
                self.phase += TAU * pos.distance(prev) / self.stride;
            }
        }
        self.last = Some(pos);
        let gesture = if self.script.gestures { 1.0 } else { 0.0 };
        let q = angles(self.phase, self.amp, gesture, t, self.yaw);
        Some(place(&self.skel, floor, pos, &q))
    }
}

/// A person of the scripted moves (`moves`) or of the cabin (`cabin`),
/// who owns their motion and placement.
pub trait Figure {
    /// The sites at `t` (called once per frame, in order), or None while
    /// the person is not part of the scene.
    fn step(&mut self, t: f64, floor: &Floor) -> Option<[DVec3; K]>;
    fn stature(&self) -> f64;
    /// The truth persons' motion class.
    fn motion(&self) -> &'static str;
}

/// Someone in a scene: scripted, performing real motion, or a figure of
/// the moves and cabin scenes.
enum Person {
    Scripted(Box<Actor>),
    Performing {
        performer: Performer,
        stature: f64,
        class: Class,
    },
    Figure(Box<dyn Figure>),
}

impl Person {
    fn stature(&self) -> f64 {
        match self {
            Person::Scripted(a) => a.skel.dims.stature,
            Person::Performing { stature, .. } => *stature,
            Person::Figure(f) => f.stature(),
        }
    }

    fn motion(&self) -> &'static str {
        match self {
            Person::Scripted(a) => a.script.motion,
            Person::Performing { class, .. } => class.name(),
            Person::Figure(f) => f.motion(),
        }
    }

    fn step(&mut self, t: f64, floor: &Floor) -> Option<[DVec3; K]> {
        match self {
            Person::Scripted(a) => a.step(t, floor),
            Person::Performing { performer, .. } => performer.sites(floor, t),
            Person::Figure(f) => f.step(t, floor),
        }
    }
}

/// Raw pixel of a point in front of the camera within the lens model's valid
/// field (normalised radius < 2.5, where the scenario lenses are monotonic).
fn lens(cam: &Camera, p: DVec3) -> Option<DVec2> {
    let n = DVec2::new(p.x, p.y) / p.z;
    (p.z > 0.1 && n.length() < 2.5).then(|| cam.project_raw(p))
}

/// The raw pixel of `p` if the simulated detector can see it: in the
/// lens's valid field and inside the image.
pub(super) fn visible(cam: &Camera, p: DVec3) -> Option<DVec2> {
    lens(cam, p).filter(|&r| cam.in_image(r))
}

/// What the camera sees of one person.
struct Seen {
    raw: [Option<DVec2>; K],
    n_in: usize,
    in_view: bool,
    depth: f64,
    /// Vertical extent of the projected keypoints, raw pixels.
    h2d: f64,
    /// Padded box of the keypoints inside the image.
    bbox: (DVec2, DVec2),
    /// The head faces away from the camera ([`face_away`]): nose and eyes
    /// are hidden behind it.
    face_away: bool,
}

/// The cosine between a head's forward (ears' midpoint to nose) and the
/// view ray through the ears' midpoint: -1 facing the camera, 1 facing
/// away.
pub(super) fn away_cosine(sites: &[DVec3; K]) -> f64 {
    let ears = 0.5 * (sites[coco::LEFT_EAR] + sites[coco::RIGHT_EAR]);
    let ahead = sites[coco::NOSE] - ears;
    ahead.dot(ears.normalize_or_zero()) / ahead.length()
}

/// Whether a head faces away from the camera: its nose lies beyond the
/// ears' midpoint along the view ray by more than 0.3 of their distance
/// (about 17 degrees past a profile). A real detector scores the face of
/// a head seen from behind low, or guesses it; it does not see it.
fn face_away(sites: &[DVec3; K]) -> bool {
    away_cosine(sites) > 0.3
}

impl Seen {
    fn new(cam: &Camera, sites: &[DVec3; K], root: DVec3) -> Seen {
        let (mut top, mut bottom) = (f64::INFINITY, f64::NEG_INFINITY);
        for r in sites.iter().filter_map(|&p| lens(cam, p)) {
            (top, bottom) = (top.min(r.y), bottom.max(r.y));
        }
        let mut seen = Seen {
            raw: sites.map(|p| visible(cam, p)),
            n_in: 0,
            in_view: false,
            depth: root.z,
            h2d: (bottom - top).max(0.0),
            bbox: (DVec2::ZERO, DVec2::ZERO),
            face_away: face_away(sites),
        };
        seen.count();
        seen.in_view = visible(cam, root).is_some() && seen.n_in >= 8;
        seen
    }

    /// Keypoints in the image and their box.
    fn count(&mut self) {
        self.n_in = self.raw.iter().flatten().count();
        let (mut lo, mut hi) = (DVec2::INFINITY, DVec2::NEG_INFINITY);
        for p in self.raw.iter().flatten() {
            (lo, hi) = (lo.min(*p), hi.max(*p));
        }
        let pad = DVec2::splat(0.04 * self.h2d);
        self.bbox = (lo - pad, hi + pad);
    }

    /// The keypoints `hidden` (COCO indices) are not seen at all. The
    /// person stays in view (to be counted) as one behind a nearer person
    /// does; with fewer than five keypoints left they go undetected.
    fn hide(&mut self, hidden: &[usize]) {
        for &k in hidden {
            self.raw[k] = None;
        }
        self.count();
    }
}

/// The detector's output for one real person; `nearer` are the boxes of the
/// people in front of them.
fn detect(
    rng: &mut SmallRng,
    cam: &Camera,
    me: &Seen,
    nearer: &[(DVec2, DVec2)],
    noise: f64,
) -> DetPerson {
    let sigma = noise * 0.012 * me.h2d;
    let hi = DVec2::new(cam.width as f64, cam.height as f64) - 1e-6;
    let mut kp = vec![[0.0; 3]; K];
    for (k, out) in kp.iter_mut().enumerate() {
        let Some(raw) = me.raw[k] else { continue };
        let (drop, hide, conf): (f64, f64, f64) = rng.random();
        let jitter = DVec2::new(normal(rng), normal(rng));
        let behind_head = me.face_away && k <= coco::RIGHT_EYE;
        let occluded = behind_head
            || nearer
                .iter()
                .any(|(a, b)| raw.cmpge(*a).all() && raw.cmple(*b).all());
        if drop < 0.04 * noise || (occluded && hide < 0.7) {
            continue;
        }
        let (c, s) = if occluded {
            (0.1 + 0.2 * conf, 3.0 * sigma)
        } else {
            (0.55 + 0.43 * conf, sigma)
        };
        let mut p = raw + jitter * s;
        if !cam.in_image(p) {
            p = p.clamp(DVec2::ZERO, hi);
        }
        *out = [p.x, p.y, c];
    }
    if rng.random::<f64>() < 0.02 * noise {
        kp = coco::MIRROR.iter().map(|&m| kp[m]).collect();
    }
    let frac = kp.iter().filter(|k| k[2] > 0.0).count() as f64 / K as f64;
    let partial = if me.in_view { 1.0 } else { 0.5 };
    let score = rng.random_range(0.6..0.95) * frac * partial;
    DetPerson {
        score,
        keypoints: kp.try_into().expect("17 keypoints"),
    }
}

/// Rest-pose keypoints of an average person, feet at the origin, unit height.
fn ghost_template() -> [DVec2; K] {
    let skel = Skeleton::new(BodyDims::from_stature(1.7));
    let mut pose = Pose::default();
    skel.forward(&[0.0; NUM_DOFS], &mut pose);
    let foot = skel.site(&pose, coco::LEFT_ANKLE).y + skel.dims.ankle_height;
    std::array::from_fn(|k| {
        let p = skel.site(&pose, k);
        DVec2::new(p.x, p.y - foot) / 1.7
    })
}

/// A false positive: a jittered person-like shape somewhere in the image.
fn ghost(rng: &mut SmallRng, cam: &Camera, template: &[DVec2; K]) -> DetPerson {
    let (w, h) = (cam.width as f64, cam.height as f64);
    let foot = DVec2::new(rng.random_range(0.0..w), rng.random_range(0.35 * h..h));
    let scale = rng.random_range(40.0..260.0);
    let keypoints = template
        .iter()
        .map(|t| {
            let p = foot + *t * scale + DVec2::new(normal(rng), normal(rng)) * 0.06 * scale;
            let c = rng.random_range(0.05..0.6);
            let keep = rng.random::<f64>() < 0.75;
            if keep && cam.in_image(p) {
                [p.x, p.y, c]
            } else {
                [0.0; 3]
            }
        })
        .collect::<Vec<_>>()
        .try_into()
        .expect("17 keypoints");
    DetPerson {
        score: rng.random_range(0.05..0.35),
        keypoints,
    }
}

/// Renders `scenario` with detector noise `noise` (1 = default level, 0 =
/// perfect keypoints, 2 = twice the noise); deterministic in `seed`.
pub fn generate(scenario: Scenario, seed: u64, noise: f64) -> Scene {
    let noise = if noise.is_finite() {
        noise.max(0.0)
    } else {
        0.0
    };
    let camera_toml = scenario.camera_toml();
    let cam = camera_of(&camera_toml);
    // A cabin's camera config has no floor; its people sit in the car's.
    let floor = (scenario.stage_floor().or(cam.floor)).expect("scenario stages have a floor");
    let occluders = scenario.occluders(&floor);
    let mut body_rng = SmallRng::seed_from_u64(seed);
    let mut rng = SmallRng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
    let mut people: Vec<Person> = (scenario.scripts().iter())
        .map(|s| Person::Scripted(Box::new(Actor::new(*s, &floor, &mut body_rng))))
        .collect();
    if let Some(part) = scenario.part() {
        let acts = scenario.acts();
        let cast = cast::cast(
            &acts,
            part,
            scenario.duration(),
            &floor,
            seed,
            &mut body_rng,
        );
        people.extend(cast.into_iter().map(|c| Person::Performing {
            performer: c.performer,
            stature: c.stature,
            class: c.class,
        }));
    }
    people.extend(
        scenario
            .figures(&floor, seed)
            .into_iter()
            .map(Person::Figure),
    );
    let template = ghost_template();
    let image = ImageSize {
        width: cam.width,
        height: cam.height,
    };
    let n = (scenario.duration() * FPS).round() as u64;
    let (mut detections, mut truth) = (Vec::new(), Vec::new());
    for frame in 0..n {
        let t = frame as f64 / FPS;
        let (mut persons, mut seen) = (Vec::new(), Vec::new());
        for (i, person) in people.iter_mut().enumerate() {
            let Some(sites) = person.step(t, &floor) else {
                continue;
            };
            let root = coco::mid_hip(&sites);
            let mut s = Seen::new(&cam, &sites, root);
            let hidden = occluders.as_ref().map_or(Vec::new(), |o| o.hidden(&sites));
            if !hidden.is_empty() {
                s.hide(&hidden);
            }
            persons.push(TruthPerson {
                gt_id: i as u32 + 1,
                height_m: person.stature(),
                root: root.to_array(),
                keypoints3d: sites.iter().map(|p| p.to_array()).collect(),
                in_view: s.in_view,
                motion: person.motion().into(),
                hidden,
            });
            seen.push(s);
        }
        let mut order: Vec<usize> = (0..seen.len()).filter(|&i| seen[i].n_in >= 5).collect();
        order.sort_by(|&i, &j| seen[i].depth.total_cmp(&seen[j].depth));
        let mut dets = Vec::with_capacity(order.len() + 1);
        for (r, &i) in order.iter().enumerate() {
            // In a cabin the seats stand between people (cabin.rs).
            let before = if occluders.is_some() {
                &[][..]
            } else {
                &order[..r]
            };
            let nearer: Vec<_> = before.iter().map(|&j| seen[j].bbox).collect();
            dets.push(detect(&mut rng, &cam, &seen[i], &nearer, noise));
        }
        if rng.random::<f64>() < 0.08 * noise {
            dets.push(ghost(&mut rng, &cam, &template));
        }
        dets.shuffle(&mut rng);
        detections.push(DetectionFrame {
            frame,
            t,
            image,
            persons: dets,
        });
        truth.push(TruthFrame { frame, t, persons });
    }
    Scene {
        camera_toml,
        fps: FPS,
        detections,
        truth,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walk_cam() -> (Camera, Floor) {
        let cam = camera_of(&Scenario::Walk.camera_toml());
        let floor = cam.floor.unwrap();
        (cam, floor)
    }

    #[test]
    fn floor_points_and_feet_lie_on_the_floor() {
        let (cam, floor) = walk_cam();
        let base = Skeleton::base_for_up(floor.up);
        let (g, right, far) = (
            floor_point(&floor, base, 0.0, 4.0),
            floor_point(&floor, base, 1.0, 4.0),
            floor_point(&floor, base, 0.0, 8.0),
        );
        for p in [g, right, far] {
            assert!(floor.height_of(p).abs() < 1e-12 && p.z > 0.0);
        }
        assert!((g.distance(right) - 1.0).abs() < 1e-12 && (g.distance(far) - 4.0).abs() < 1e-12);
        let (pg, pr, pf) = (cam.project(g), cam.project(right), cam.project(far));
        assert!((pg.x - 320.0).abs() < 1e-9 && pr.x > pg.x + 100.0 && pf.y < pg.y);
        let mut skel = Skeleton::new(BodyDims::from_stature(1.8));
        skel.base = base;
        let q = angles(0.7, 1.0, 0.0, 0.0, 0.3);
        let s = place(&skel, &floor, DVec2::new(0.5, 4.0), &q);
        let feet = [coco::LEFT_ANKLE, coco::RIGHT_ANKLE].map(|k| floor.height_of(s[k]));
        assert!(
            (feet[0].min(feet[1]) - skel.dims.ankle_height).abs() < 1e-12,
            "{feet:?}"
        );
        let root = coco::mid_hip(&s);
        let h = floor.height_of(root);
        assert!(
            h < skel.dims.hip_height + 1e-9 && h > skel.dims.hip_height - 0.08,
            "{h}"
        );
    }

    #[test]
    fn walkers_face_where_they_go() {
        let (cam, floor) = walk_cam();
        let mut skel = Skeleton::new(BodyDims::from_stature(1.75));
        skel.base = Skeleton::base_for_up(floor.up);
        let at = DVec2::new(0.0, 5.0);
        let sites =
            |dir: DVec2| place(&skel, &floor, at, &angles(0.3, 1.0, 0.0, 0.0, heading(dir)));
        // Towards the camera: facing it, so the left shoulder is on the image right.
        let s = sites(DVec2::new(0.0, -1.0));
        let (l, r) = (s[coco::LEFT_SHOULDER], s[coco::RIGHT_SHOULDER]);
        assert!(cam.project(l).x > cam.project(r).x + 20.0);
        assert!(
            s[coco::NOSE].z < (l.z + r.z) / 2.0,
            "the face is towards the camera"
        );
        // Away: mirrored. To the camera's right: the nose leads, the left side is far.
        let s = sites(DVec2::new(0.0, 1.0));
        assert!(cam.project(s[coco::LEFT_SHOULDER]).x < cam.project(s[coco::RIGHT_SHOULDER]).x);
        let s = sites(DVec2::new(1.0, 0.0));
        let (l, r) = (s[coco::LEFT_SHOULDER], s[coco::RIGHT_SHOULDER]);
        assert!(s[coco::NOSE].x > (l.x + r.x) / 2.0 + 0.05 && l.z > r.z + 0.2);
    }
}
