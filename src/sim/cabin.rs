//! The car cabin of the `cabin` scenes: the camera at the rear-view mirror
//! (its mounting above the cabin floor and its wide-angle lens), the four
//! seats, the occupants' seated upper-body motion (a driver's hands on the
//! wheel, mirror checks, reaches; passengers looking around, reaching,
//! turning, on the phone; one getting in late), and the occluders that hide
//! keypoints from the camera: the dashboard (the front occupants' knees and
//! feet), the laps and seat cushions (the hip joints), the front seat backs
//! and headrests (the rear passengers, partly).
//!
//! Car coordinates `(a, h, b)`, metres: `a` lateral (positive to the
//! camera's right), `h` above the cabin floor, `b` along the floor away
//! from the camera (towards the car's rear), origin below the camera. The
//! camera looks back into the cabin, so the car's left is the camera's
//! right: the tuning car drives on the right (its driver at `a > 0`), the
//! held-out one on the left (the stage mirrored).
//!
//! Design: the occluders are `occluders::Block`s in car coordinates. The
//! nearer-person box of `scene::detect` is not applied in the cabin (an
//! occupant's padded box covers a third of the image there): what stands
//! between occupants is the front seats, and their headrest boxes are wide
//! enough to stand for the front occupants' heads before them.

use super::clips::Part;
use super::moves::{smooth, window};
use super::occluders::{Block, Occluders};
use super::scene::{floor_point, normal, Figure};
use crate::body::anthropometry::HEAD_SIZE_CV;
use crate::body::skeleton::{dof, Skeleton, NUM_DOFS};
use crate::body::BodyDims;
use crate::camera::Floor;
use crate::coco::NUM_KEYPOINTS as K;
use glam::DVec3;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::f64::consts::TAU;

/// One seat: its H-point (the occupant's hip joints' centre) in car
/// coordinates and the back's recline from the vertical, rad.
#[derive(Clone, Copy, Debug)]
pub(super) struct Seat {
    pub a: f64,
    pub h: f64,
    pub b: f64,
    pub recline: f64,
    pub front: bool,
}

/// A car: the camera's mounting, its seats (driver, front passenger, the
/// rear seat behind the driver, the one behind the passenger), who gets in
/// late and when.
#[derive(Clone, Copy, Debug)]
pub(super) struct Car {
    pub camera_height: f64,
    pub pitch_deg: f64,
    pub seats: [Seat; 4],
    pub late_seat: usize,
    late_from: (f64, f64),
}

/// The part's car. Held out: another car (seats, mounting), driven on the
/// other side, the front passenger getting in later.
pub(super) fn car(part: Part) -> Car {
    let (side, front, rear, camera_height, pitch_deg, late_seat, late_from) = match part {
        Part::Tune => (
            1.0,
            (0.62, 0.30, 0.30),
            (1.42, 0.34, 0.35),
            1.2,
            24.0,
            3,
            (2.5, 4.5),
        ),
        Part::Held => (
            -1.0,
            (0.58, 0.28, 0.25),
            (1.36, 0.33, 0.30),
            1.24,
            19.0,
            1,
            (3.5, 6.0),
        ),
    };
    let seat = |a: f64, (b, h, recline): (f64, f64, f64), front: bool| Seat {
        a: side * a,
        h,
        b,
        recline,
        front,
    };
    Car {
        camera_height,
        pitch_deg,
        seats: [
            seat(0.37, front, true),
            seat(-0.37, front, true),
            seat(0.27, rear, false),
            seat(-0.27, rear, false),
        ],
        late_seat,
        late_from,
    }
}

/// The cabin floor in the camera frame: from the mirror's mounting.
pub(super) fn mounting(part: Part) -> Floor {
    let c = car(part);
    Floor::from_mounting(c.camera_height, c.pitch_deg, 0.0)
}

/// What hides keypoints in a cabin: the dashboard and footwells, the laps
/// and cushions, the front seats' backs and headrests, on the cabin's
/// `floor` (`mounting`).
pub(super) fn occluders(part: Part, floor: &Floor) -> Occluders {
    let c = car(part);
    let mut blocks = vec![
        // Dashboard and footwells, across the car in front of the knees.
        Block::new((-0.9, 0.9), (-0.2, 0.7), (-0.5, 0.22)),
    ];
    for s in &c.seats {
        // The lap and the cushion in front of the hip joints.
        blocks.push(Block::new(
            (s.a - 0.2, s.a + 0.2),
            (s.h - 0.12, s.h + 0.1),
            (s.b - 0.4, s.b - 0.04),
        ));
        if s.front {
            // The cushion and its frame, over the rear footwell.
            blocks.push(Block::new(
                (s.a - 0.26, s.a + 0.26),
                (-0.2, s.h + 0.03),
                (s.b - 0.45, s.b + 0.3),
            ));
            // The back and the headrest (with the head before it).
            let back = s.b + 0.24;
            blocks.push(Block::new(
                (s.a - 0.26, s.a + 0.26),
                (s.h, s.h + 0.55),
                (back, back + 0.12),
            ));
            blocks.push(Block::new(
                (s.a - 0.13, s.a + 0.13),
                (s.h + 0.55, s.h + 0.84),
                (back + 0.04, back + 0.14),
            ));
        }
    }
    Occluders::new(*floor, blocks)
}

/// What an occupant does between episodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Driver,
    Passenger,
}

/// A gesture of a few seconds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Gesture {
    /// The driver looks at the side mirror.
    Mirror,
    /// The driver turns head and chest to look over the shoulder.
    ShoulderCheck,
    /// The inner hand to the centre console.
    Console,
    /// The inner hand up to the rear-view mirror.
    AdjustMirror,
    /// Both hands up holding a phone, looking down at it.
    Phone,
    /// Looks out of the side window.
    LookOut,
    /// Turns to talk to the person beside.
    Talk,
    /// The inner hand forward (the dashboard, between the front seats).
    Reach,
    /// Leans to the window.
    Lean,
}

const DRIVER: [Gesture; 4] = [
    Gesture::Mirror,
    Gesture::ShoulderCheck,
    Gesture::Console,
    Gesture::AdjustMirror,
];
const PASSENGER: [Gesture; 5] = [
    Gesture::Phone,
    Gesture::LookOut,
    Gesture::Talk,
    Gesture::Reach,
    Gesture::Lean,
];

/// An arm's (flex, abduction towards the midline, elbow) in `q`.
fn arm(q: &mut [f64; NUM_DOFS], left: bool, v: [f64; 3], w: f64) {
    let (s, sign) = match left {
        true => (dof::L_SHOULDER, 1.0),
        false => (dof::R_SHOULDER, -1.0),
    };
    let e = if left { dof::L_ELBOW } else { dof::R_ELBOW };
    q[s] += w * (v[0] - q[s]);
    q[s + 1] += w * (sign * v[1] - q[s + 1]);
    q[e] += w * (v[2] - q[e]);
}

/// One occupant of a seat.
struct Occupant {
    seat: Seat,
    role: Role,
    skel: Skeleton,
    /// Gestures and their windows (centre, width), never overlapping.
    episodes: Vec<(Gesture, f64, f64)>,
    t_in: f64,
    /// Steering: amplitude (rad of the arms' swing) and period, s.
    steer: (f64, f64),
}

impl Occupant {
    /// An occupant of `seat` drawn from `rng`, whose face is `head_scale`
    /// of the average head.
    fn new(
        seat: Seat,
        role: Role,
        t_in: f64,
        part: Part,
        rng: &mut SmallRng,
        head_scale: f64,
    ) -> Occupant {
        let f: [f64; 8] = std::array::from_fn(|_| rng.random_range(0.94..1.06));
        let dims = BodyDims::from_stature(rng.random_range(1.55..1.95)).scaled(&f);
        let dims = BodyDims { head_scale, ..dims };
        let (width, gap) = match part {
            Part::Tune => ((1.4, 2.4), (0.4, 1.6)),
            Part::Held => ((1.0, 1.8), (0.2, 1.0)),
        };
        let pool: &[Gesture] = if role == Role::Driver {
            &DRIVER
        } else {
            &PASSENGER
        };
        let mut episodes = Vec::new();
        let mut t = t_in + 1.5 + rng.random_range(0.0..1.0);
        while t < super::Scenario::CABIN_S {
            let g = pool[rng.random_range(0..pool.len())];
            let w = rng.random_range(width.0..width.1);
            episodes.push((g, t + w / 2.0, w));
            t += w + rng.random_range(gap.0..gap.1);
        }
        Occupant {
            seat,
            role,
            skel: Skeleton::new(dims),
            episodes,
            t_in,
            steer: (rng.random_range(0.1..0.3), rng.random_range(3.0..6.0)),
        }
    }

    /// The joint angles at `t` (root translation not set).
    fn angles(&self, t: f64) -> [f64; NUM_DOFS] {
        use dof::*;
        let mut q = [0.0; NUM_DOFS];
        let s = &self.seat;
        // +1 when the car's centre is to the occupant's right (a > 0):
        // turning about the body's down axis by +x faces to the right.
        let inward = s.a.signum();
        let inner_left = s.a < 0.0;
        q[PITCH] = -s.recline;
        q[NECK] = 0.8 * s.recline + 0.05 * (0.6 * t).sin();
        q[NECK + 2] = 0.1 * (0.35 * t + s.a).sin();
        let rest = match self.role {
            Role::Driver => [-0.95, 0.2, -0.75],
            Role::Passenger => [-0.35, 0.15, -1.15],
        };
        arm(&mut q, true, rest, 1.0);
        arm(&mut q, false, rest, 1.0);
        if self.role == Role::Driver {
            let d = self.steer.0 * (TAU * t / self.steer.1).sin();
            (q[L_SHOULDER], q[R_SHOULDER]) = (q[L_SHOULDER] + d, q[R_SHOULDER] - d);
        }
        // Getting in: leaning forward, the outer hand reaching for the belt.
        let settle = 1.0 - smooth((t - self.t_in) / 1.5);
        q[PITCH] += 0.35 * settle;
        arm(&mut q, !inner_left, [-1.8, -0.5, -0.8], settle);
        for &(g, c, width) in &self.episodes {
            let w = window(t, c, width);
            if w == 0.0 {
                continue;
            }
            match g {
                Gesture::Mirror => q[NECK + 2] -= w * inward * 1.0,
                Gesture::ShoulderCheck => {
                    q[NECK + 2] -= w * inward * 1.1;
                    q[SPINE + 2] -= w * inward * 0.35;
                }
                Gesture::Console => {
                    arm(&mut q, inner_left, [-0.6, -0.45, -0.5], w);
                    q[SPINE + 1] -= w * inward * 0.12;
                    q[NECK] += w * 0.3;
                    q[NECK + 2] += w * inward * 0.4;
                }
                Gesture::AdjustMirror => {
                    arm(&mut q, inner_left, [-2.1, -0.3, -0.7], w);
                    q[NECK] -= w * 0.25;
                    q[NECK + 2] += w * inward * 0.5;
                }
                Gesture::Phone => {
                    arm(&mut q, true, [-0.65, 0.3, -1.8], w);
                    arm(&mut q, false, [-0.65, 0.3, -1.8], w);
                    q[NECK] += w * 0.4;
                }
                Gesture::LookOut => q[NECK + 2] -= w * inward * 1.0,
                Gesture::Talk => {
                    q[NECK + 2] += w * inward * 0.8;
                    q[SPINE + 2] += w * inward * 0.3;
                }
                Gesture::Reach => {
                    arm(&mut q, inner_left, [-1.45, 0.0, -0.2], w);
                    q[SPINE] += w * 0.35;
                    q[PITCH] += w * 0.2;
                    q[SPINE + 1] -= w * inward * 0.1;
                }
                Gesture::Lean => {
                    q[SPINE + 1] += w * inward * 0.25;
                    q[NECK + 1] += w * inward * 0.2;
                }
            }
        }
        self.legs(&mut q);
        q
    }

    /// Thighs on the seat rising a little to the knees, shanks down to the
    /// floor: the ankles at ankle height where the legs reach.
    fn legs(&self, q: &mut [f64; NUM_DOFS]) {
        let d = &self.skel.dims;
        let thigh = -1.75f64;
        let drop = self.seat.h - d.thigh * thigh.cos() - d.ankle_height;
        let shank = -(drop / d.shank).clamp(-1.0, 1.0).acos();
        for (hip, knee) in [(dof::L_HIP, dof::L_KNEE), (dof::R_HIP, dof::R_KNEE)] {
            q[hip] = thigh - q[dof::PITCH];
            q[knee] = shank - thigh;
        }
    }
}

impl Figure for Occupant {
    fn step(&mut self, t: f64, floor: &Floor) -> Option<[DVec3; K]> {
        if t < self.t_in - 1e-9 {
            return None;
        }
        self.skel.base = Skeleton::base_for_up(floor.up);
        let s = &self.seat;
        let root = floor_point(floor, self.skel.base, s.a, s.b) + floor.up * s.h;
        let mut q = self.angles(t);
        q[dof::TX..=dof::TZ].copy_from_slice(&root.to_array());
        Some(self.skel.sites(&q))
    }

    fn stature(&self) -> f64 {
        self.skel.dims.stature
    }

    fn motion(&self) -> &'static str {
        match self.role {
            Role::Driver => "driver",
            Role::Passenger => "passenger",
        }
    }
}

/// Mixed into a scene's seed for the stream its occupants' head sizes are
/// drawn from ([`head_scale`]).
const HEADS_SALT: u64 = 0x6865_6164_735f_5f31;

/// One occupant's face size over the skeleton's average head: normal with
/// the spread of adult heads ([`HEAD_SIZE_CV`]), clamped to 2.5 times it.
/// Only the cabin's heads vary: a face there is 50-100 px wide, so 3.7 % of
/// it is 2-4 px; in the other scenes (2.5-9 m) it is a pixel or less.
fn head_scale(rng: &mut SmallRng) -> f64 {
    let cv = HEAD_SIZE_CV;
    (1.0 + cv * normal(rng)).clamp(1.0 - 2.5 * cv, 1.0 + 2.5 * cv)
}

/// The four occupants of a `cabin` scene of `part`, from their own random
/// stream of `seed`: the driver, the front passenger, two in the rear, one
/// of them getting in late.
pub(super) fn cast(part: Part, seed: u64) -> Vec<Box<dyn Figure>> {
    let salt = 0x6361_6269_6e5f_5f31 ^ (u64::from(part == Part::Held) << 40);
    let mut rng = SmallRng::seed_from_u64(seed ^ salt);
    let c = car(part);
    let late = rng.random_range(c.late_from.0..c.late_from.1);
    // Head sizes from a stream of their own, so that the rest of the cast
    // is drawn as before head sizes varied.
    let mut heads = SmallRng::seed_from_u64(seed ^ salt ^ HEADS_SALT);
    let people = c.seats.iter().enumerate().map(|(i, &seat)| {
        let role = if i == 0 {
            Role::Driver
        } else {
            Role::Passenger
        };
        let t_in = if i == c.late_seat { late } else { 0.0 };
        let o: Box<dyn Figure> = Box::new(Occupant::new(
            seat,
            role,
            t_in,
            part,
            &mut rng,
            head_scale(&mut heads),
        ));
        o
    });
    people.collect()
}

#[cfg(test)]
mod tests {
    use super::super::{generate, Scenario};
    use super::*;
    use crate::body::skeleton::LIMITS;
    use crate::coco;

    #[test]
    fn occupants_sit_in_their_seats_inside_the_limits_feet_on_the_floor() {
        for part in [Part::Tune, Part::Held] {
            let floor = mounting(part);
            let c = car(part);
            for (i, mut o) in cast(part, 3).into_iter().enumerate() {
                let seat = c.seats[i];
                let mut seen = 0;
                for f in 0..360 {
                    let t = f as f64 / 30.0;
                    let Some(s) = o.step(t, &floor) else { continue };
                    seen += 1;
                    let h = floor.height_of(coco::mid_hip(&s));
                    assert!((h - seat.h).abs() < 1e-9, "the pelvis on the seat");
                    let ankles = [15, 16].map(|k| floor.height_of(s[k]));
                    assert!(
                        ankles.iter().all(|a| (0.03..0.12).contains(a)),
                        "{ankles:?}"
                    );
                    let head = floor.height_of(s[coco::NOSE]);
                    assert!(
                        head > seat.h + 0.5 && head < c.camera_height + 0.1,
                        "{head}"
                    );
                }
                let late = i == c.late_seat;
                assert_eq!(seen < 360, late, "seat {i}: {seen} frames");
                // Gets in after 2.5 to 6 s.
                assert!(!late || (180..=285).contains(&seen), "late by {seen}");
            }
        }
    }

    #[test]
    fn occupant_angles_stay_inside_the_limits() {
        for part in [Part::Tune, Part::Held] {
            let mut rng = SmallRng::seed_from_u64(9);
            let c = car(part);
            for (i, &seat) in c.seats.iter().enumerate() {
                let role = if i == 0 {
                    Role::Driver
                } else {
                    Role::Passenger
                };
                let o = Occupant::new(seat, role, 2.0 * i as f64, part, &mut rng, 1.0);
                assert!(!o.episodes.is_empty());
                for f in 0..360 {
                    let q = o.angles(f as f64 / 30.0);
                    for d in dof::YAW..NUM_DOFS {
                        let (lo, hi) = LIMITS[d];
                        assert!(q[d] >= lo - 1e-9 && q[d] <= hi + 1e-9, "dof {d} {}", q[d]);
                    }
                }
            }
        }
    }

    #[test]
    fn an_occupants_head_size_changes_their_face_alone() {
        let seat = car(Part::Tune).seats[0];
        let make = |k| {
            Occupant::new(
                seat,
                Role::Driver,
                0.0,
                Part::Tune,
                &mut SmallRng::seed_from_u64(3),
                k,
            )
        };
        let (a, b) = (make(1.0), make(1.08));
        assert_eq!(a.episodes, b.episodes);
        assert_eq!(a.angles(4.0), b.angles(4.0));
        let (sa, sb) = (a.skel.sites(&a.angles(4.0)), b.skel.sites(&b.angles(4.0)));
        let ears =
            |s: &[DVec3; coco::NUM_KEYPOINTS]| s[coco::LEFT_EAR].distance(s[coco::RIGHT_EAR]);
        assert!((ears(&sb) / ears(&sa) - 1.08).abs() < 1e-9);
        for k in coco::LEFT_SHOULDER..coco::NUM_KEYPOINTS {
            assert!(sa[k].distance(sb[k]) < 1e-12, "{k}");
        }
        // The draws: the adults' spread, clamped to 2.5 times it.
        let mut rng = SmallRng::seed_from_u64(5);
        let draws: Vec<f64> = (0..4000).map(|_| head_scale(&mut rng)).collect();
        let sd = (draws.iter().map(|k| (k - 1.0).powi(2)).sum::<f64>() / 4000.0).sqrt();
        assert!((sd - HEAD_SIZE_CV).abs() < 0.003, "{sd}");
        let bound = 2.5 * HEAD_SIZE_CV + 1e-12;
        assert!(draws.iter().all(|k| (k - 1.0).abs() <= bound));
    }

    #[test]
    fn hidden_keypoints_are_missing_from_the_detections() {
        for sc in [Scenario::Cabin(Part::Tune), Scenario::Cabin(Part::Held)] {
            let scene = generate(sc, 4, 0.0);
            let cam = scene.camera();
            assert!(cam.floor.is_none(), "a car's config has no floor");
            let (mut rear_partly, mut rear_frames, mut hips, mut n) = (0, 0, 0, 0);
            for (d, t) in scene.detections.iter().zip(&scene.truth) {
                for p in &t.persons {
                    n += 1;
                    for k in 13..17 {
                        assert!(p.hidden.contains(&k), "{sc}: knees and ankles hidden");
                    }
                    hips += usize::from(p.hidden.contains(&11) && p.hidden.contains(&12));
                    if p.root[2] > 1.3 {
                        rear_frames += 1;
                        rear_partly += usize::from(p.hidden.iter().any(|&k| k <= 10));
                    }
                    // Noise-free: the person's detection shows exactly the
                    // unhidden keypoints inside the image, hidden ones at 0.
                    let raw = |k: usize| cam.project_raw(DVec3::from_array(p.keypoints3d[k]));
                    let mine = d.persons.iter().find(|det| {
                        (0..K).any(|k| det.keypoints[k][2] > 0.0 && det.keypoints[k][0] == raw(k).x)
                    });
                    let Some(det) = mine else { continue };
                    for k in 0..K {
                        let shown = det.keypoints[k][2] > 0.0;
                        let inside = p.keypoints3d[k][2] > 0.1 && cam.in_image(raw(k));
                        assert_eq!(shown, inside && !p.hidden.contains(&k), "{sc} kp {k}");
                    }
                }
            }
            assert!(hips * 10 > n * 9, "{sc}: hips hidden {hips} of {n}");
            assert!(
                rear_partly * 2 > rear_frames,
                "{sc}: rear {rear_partly} of {rear_frames}"
            );
            // Everyone in the car is in view, one of them from a late start.
            let counts: Vec<usize> = scene.truth.iter().map(|t| t.persons.len()).collect();
            assert_eq!((counts[0], counts[359]), (3, 4), "{sc}");
            let motions: std::collections::BTreeSet<&str> =
                (scene.truth.iter().flat_map(|t| t.persons.iter()))
                    .map(|p| p.motion.as_str())
                    .collect();
            assert_eq!(motions, ["driver", "passenger"].into());
        }
    }
}
