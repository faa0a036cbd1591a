//! Scripted moves the CMU clips lack, as joint angles on our own
//! [`Skeleton`]: sitting down on a chair and standing up (working at a desk
//! while seated: typing, reaching forward, leaning back), a front kick on a
//! planted stance foot, a squat with the heels down, a stepping turn on
//! the spot, and (for the office) the desk work seated or at a counter
//! standing throughout. Owns the moves' angle curves, their timings and
//! amplitudes drawn per benchmark part, the feet-planted placement that
//! keeps a foot on the floor where it stands, and the cast of the `moves`
//! scenes.
//!
//! Signs follow `body::skeleton` (hip flex - = thigh forward, knee + =
//! flexed, pelvis pitch + = trunk forward). A limb's angle from the
//! vertical in the body's sagittal plane is the sum of the angles above
//! it: the thigh's is `pitch + hip`, the shank's `pitch + hip + knee`; the
//! moves are written in those segment angles (thigh level when seated,
//! shank vertical; shank leaning 0.5 rad forward in a squat with the heels
//! down) and turned into joint angles, so the chair, the feet and the floor
//! stay consistent. The chair is invisible; the seated pelvis is where the
//! legs put it with the ankles on the floor.

use super::clips::Part;
use super::scene::{normal, place, Figure};
use crate::body::skeleton::{dof, Skeleton, NUM_DOFS};
use crate::body::BodyDims;
use crate::camera::Floor;
use crate::coco::{self, NUM_KEYPOINTS as K};
use glam::{DVec2, DVec3};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::f64::consts::{PI, TAU};
use std::ops::Range;

/// What a person of the `moves` scenes does, over and over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Move {
    /// Stands, sits down on a chair, works at a desk, stands up.
    Sit,
    /// Front kicks from a guard, alternating legs, the other foot planted.
    Kick,
    /// Squats down with the heels on the floor, holds, stands up.
    Crouch,
    /// Turns on the spot in steps, a full turn or more, then stands.
    Turn,
    /// Sits at a desk throughout, working (the desk's upper body).
    Desk,
    /// Stands at a counter throughout, working at it (the desk's upper
    /// body on straight legs).
    Counter,
}

impl Move {
    /// The truth persons' `motion` class.
    pub fn name(self) -> &'static str {
        match self {
            Move::Sit => "sit",
            Move::Kick => "kick",
            Move::Crouch => "crouch",
            Move::Turn => "turn",
            Move::Desk => "desk",
            Move::Counter => "counter",
        }
    }
}

/// One person of a `moves` scene: `mv` at floor point `spot` (scene
/// coordinates, metres), facing `yaw_deg` (0 faces the camera), from
/// `start` seconds on.
#[derive(Clone, Copy, Debug)]
pub struct Cue {
    pub mv: Move,
    pub spot: (f64, f64),
    pub yaw_deg: f64,
    pub start: f64,
}

impl Cue {
    /// The cue on `part`'s stage: the tuning one, or it mirrored left to
    /// right (the held-out one).
    pub(super) fn on(self, part: Part) -> Cue {
        match part {
            Part::Tune => self,
            Part::Held => Cue {
                spot: (-self.spot.0, self.spot.1),
                yaw_deg: -self.yaw_deg,
                ..self
            },
        }
    }
}

/// The `moves` stage (tuning part; the held-out stage is it mirrored):
/// four people at 2.5 to 7 m, the kicker side-on (a kick towards the
/// camera is all depth), the turner stepping in after 1.5 s.
pub(super) const MOVES: [Cue; 4] = [
    Cue {
        mv: Move::Sit,
        spot: (-0.8, 3.0),
        yaw_deg: 15.0,
        start: 0.0,
    },
    Cue {
        mv: Move::Kick,
        spot: (1.1, 4.4),
        yaw_deg: -70.0,
        start: 0.0,
    },
    Cue {
        mv: Move::Crouch,
        spot: (-1.9, 5.8),
        yaw_deg: -10.0,
        start: 0.0,
    },
    Cue {
        mv: Move::Turn,
        spot: (0.6, 6.8),
        yaw_deg: 0.0,
        start: 1.5,
    },
];

/// The cast of a `moves` scene of `part`: the stage (mirrored when held
/// out), bodies and timings from their own random stream of `seed`.
pub(super) fn cast(part: Part, floor: &Floor, seed: u64) -> Vec<Box<dyn Figure>> {
    let salt = 0x6d6f_7665_735f_5f31 ^ (u64::from(part == Part::Held) << 40);
    let mut rng = SmallRng::seed_from_u64(seed ^ salt);
    let people = MOVES.iter().map(|c| c.on(part)).map(|c| {
        let f: Box<dyn Figure> = Box::new(Mover::new(c, part, floor, &mut rng));
        f
    });
    people.collect()
}

/// Smoothstep of `x` clamped to 0..=1.
pub(super) fn smooth(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// A raised-cosine window of width `w` centred on `c`: 1 at `c`, 0 from
/// `w / 2` away.
pub(super) fn window(x: f64, c: f64, w: f64) -> f64 {
    let d = (x - c) / (0.5 * w);
    if d.abs() >= 1.0 {
        0.0
    } else {
        0.5 * (1.0 + (PI * d).cos())
    }
}

/// `0 -> 1 -> 0` over `u` in 0..=1, zero outside.
fn bump(u: f64) -> f64 {
    if (0.0..=1.0).contains(&u) {
        (PI * u).sin()
    } else {
        0.0
    }
}

/// One person's timings and amplitudes, drawn per part: the held-out part
/// draws from other ranges (faster or slower, deeper or higher).
#[derive(Clone, Copy, Debug)]
struct Style {
    /// Standing time between moves, s.
    rest: f64,
    /// Length of one movement (down or up, a kick, a step), s.
    dur: f64,
    /// Time seated or crouched, s.
    hold: f64,
    /// The move's size: seated or squat thigh angle, kick height (hip
    /// flexion), or the turn of one step (rad).
    amp: f64,
    /// Offset into the cycle, s, so people do not move in step.
    phase: f64,
    /// +1 or -1: the turning direction, which leg kicks first.
    dir: f64,
}

impl Style {
    fn draw(mv: Move, part: Part, rng: &mut SmallRng) -> Style {
        let mut pick = |tune: Range<f64>, held: Range<f64>| match part {
            Part::Tune => rng.random_range(tune),
            Part::Held => rng.random_range(held),
        };
        let (rest, dur, hold, amp) = match mv {
            Move::Sit => (
                pick(0.8..1.6, 0.5..1.0),
                pick(1.2..1.7, 1.7..2.2),
                pick(3.0..4.5, 2.0..3.0),
                pick(1.45..1.53, 1.53..1.6),
            ),
            Move::Kick => (
                pick(0.8..1.2, 0.5..0.8),
                pick(0.7..0.9, 0.55..0.7),
                0.0,
                pick(1.2..1.45, 1.45..1.7),
            ),
            Move::Crouch => (
                pick(0.8..1.4, 0.5..0.9),
                pick(1.0..1.4, 0.7..1.0),
                pick(1.0..1.8, 0.5..1.0),
                pick(1.5..1.62, 1.62..1.72),
            ),
            Move::Turn => (
                pick(1.0..1.5, 0.6..1.0),
                pick(0.5..0.6, 0.4..0.5),
                0.0,
                pick(40f64..50.0, 55.0..65.0).to_radians(),
            ),
            Move::Desk => (
                0.0,
                0.0,
                pick(5.0..7.0, 4.0..5.5),
                pick(1.45..1.53, 1.53..1.6),
            ),
            Move::Counter => (0.0, 0.0, pick(4.5..6.0, 3.5..4.5), 0.0),
        };
        let cycle = Style {
            rest,
            dur,
            hold,
            amp,
            phase: 0.0,
            dir: 1.0,
        }
        .cycle(mv);
        Style {
            phase: rng.random_range(0.0..cycle),
            dir: if rng.random::<bool>() { 1.0 } else { -1.0 },
            rest,
            dur,
            hold,
            amp,
        }
    }

    /// Steps of one turn: a full turn and one step more.
    fn steps(&self) -> f64 {
        (TAU / self.amp).ceil() + 1.0
    }

    /// Length of one cycle of `mv`, s.
    fn cycle(&self, mv: Move) -> f64 {
        match mv {
            Move::Sit | Move::Crouch => self.rest + 2.0 * self.dur + self.hold,
            Move::Kick => self.rest + self.dur,
            Move::Turn => self.rest + self.steps() * self.dur,
            Move::Desk | Move::Counter => self.hold,
        }
    }
}

/// Joint angles of a person standing at ease (arms hanging, knees soft).
fn standing(t: f64) -> [f64; NUM_DOFS] {
    use dof::*;
    let mut q = [0.0; NUM_DOFS];
    q[NECK] = 0.05;
    q[NECK + 2] = 0.1 * (0.4 * t).sin();
    q[L_SHOULDER + 1] = -0.12;
    q[R_SHOULDER + 1] = 0.12;
    q[L_ELBOW] = -0.25;
    q[R_ELBOW] = -0.25;
    q[L_KNEE] = 0.05;
    q[R_KNEE] = 0.05;
    q
}

/// Both legs at segment angles (from the vertical, + = backwards) of the
/// thigh and shank, under pelvis pitch `q[PITCH]`.
fn legs(q: &mut [f64; NUM_DOFS], thigh: f64, shank: f64) {
    for (hip, knee) in [(dof::L_HIP, dof::L_KNEE), (dof::R_HIP, dof::R_KNEE)] {
        q[hip] = thigh - q[dof::PITCH];
        q[knee] = shank - thigh;
    }
}

/// Both arms as (flex, inward abduction, elbow); abduction is mirrored so
/// a positive value brings either arm towards the body's midline.
fn arms(q: &mut [f64; NUM_DOFS], l: [f64; 3], r: [f64; 3]) {
    use dof::*;
    (q[L_SHOULDER], q[L_SHOULDER + 1], q[L_ELBOW]) = (l[0], l[1], l[2]);
    (q[R_SHOULDER], q[R_SHOULDER + 1], q[R_ELBOW]) = (r[0], -r[1], r[2]);
}

/// The upper body at a desk, `s` seconds into sitting there for `hold`:
/// typing, one reach forward with the right hand, one lean back against
/// the chair (their windows never overlap).
fn desk(q: &mut [f64; NUM_DOFS], s: f64, hold: f64) {
    use dof::*;
    let reach = window(s, 0.3 * hold, 0.35 * hold);
    let lean = window(s, 0.72 * hold, 0.4 * hold);
    let typing = 1.0 - reach - lean;
    let tap = |off: f64| 0.06 * (TAU * 2.7 * s + off).sin();
    let type_l = [-0.55, 0.12, -1.45 + tap(0.0)];
    let type_r = [-0.55, 0.12, -1.45 + tap(1.3)];
    let (reach_r, rest) = ([-1.4, 0.05, -0.25], [-0.3, 0.05, -0.9]);
    let mix = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| -> [f64; 3] {
        std::array::from_fn(|i| typing * a[i] + reach * b[i] + lean * c[i])
    };
    arms(q, mix(type_l, type_l, rest), mix(type_r, reach_r, rest));
    q[PITCH] += 0.15 * reach - 0.25 * lean;
    q[SPINE] += 0.1 * typing + 0.35 * reach - 0.1 * lean;
    q[SPINE + 2] += -0.15 * reach;
    q[NECK] = 0.35 * typing + 0.1 * reach;
    q[NECK + 2] = 0.15 * (0.5 * s).sin() * typing;
}

/// The angles of `mv` at `t` seconds into the person's part and which
/// feet (left, right) are planted on the floor. Not clamped: the curves
/// stay inside the joint limits by construction (tested).
fn angles(mv: Move, st: &Style, t: f64, yaw: f64) -> ([f64; NUM_DOFS], [bool; 2]) {
    use dof::*;
    let mut q = standing(t);
    let cycle = st.cycle(mv);
    let tc = t + st.phase;
    let (n, tau) = ((tc / cycle).floor(), tc.rem_euclid(cycle));
    let mut planted = [true, true];
    q[YAW] = yaw;
    match mv {
        Move::Sit | Move::Crouch => {
            // 0 standing .. 1 down, and the transition's own progress.
            let down = (tau - st.rest) / st.dur;
            let up = (tau - st.rest - st.dur - st.hold) / st.dur;
            let (s, u) = match (down < 1.0, up < 0.0) {
                (true, _) => (smooth(down), down),
                (false, true) => (1.0, -1.0),
                (false, false) => (1.0 - smooth(up), up),
            };
            let l = bump(u);
            if mv == Move::Sit {
                q[PITCH] = 0.45 * l - 0.05 * s;
                q[SPINE] = 0.3 * l;
                let seated = (tau - st.rest - st.dur).clamp(0.0, st.hold);
                let mut d = q;
                desk(&mut d, seated, st.hold);
                // Blend the desk in as the seat takes the weight.
                for k in [PITCH, SPINE, SPINE + 2, NECK, NECK + 2] {
                    q[k] += s * (d[k] - q[k]);
                }
                for k in [L_SHOULDER, L_SHOULDER + 1, L_ELBOW] {
                    q[k] += s * (d[k] - q[k]) - 0.5 * l * f64::from(k == L_SHOULDER);
                }
                for k in [R_SHOULDER, R_SHOULDER + 1, R_ELBOW] {
                    q[k] += s * (d[k] - q[k]) - 0.5 * l * f64::from(k == R_SHOULDER);
                }
                legs(&mut q, -st.amp * s, 0.35 * l + 0.08 * s);
            } else {
                q[PITCH] = 0.45 * s;
                q[SPINE] = 0.3 * s;
                q[NECK] = 0.05 - 0.35 * s;
                arms(
                    &mut q,
                    [-1.1 * s, 0.1 * s, -0.25 - 0.2 * s],
                    [-1.1 * s, 0.1 * s, -0.25 - 0.2 * s],
                );
                legs(&mut q, -st.amp * s, 0.5 * s);
            }
        }
        Move::Kick => {
            q[PITCH] = 0.05;
            let guard = [-0.6, 0.2, -2.1];
            arms(&mut q, guard, guard);
            legs(&mut q, -0.07, 0.15);
            let u = (tau - st.rest) / st.dur;
            if (0.0..1.0).contains(&u) {
                // The kicking leg: chamber, extend, re-chamber, down (hip, knee).
                let (h0, k0) = (q[L_HIP], q[L_KNEE]);
                let keys = [
                    (0.0, h0, k0),
                    (0.3, -1.2, 2.0),
                    (0.5, -st.amp, 0.1),
                    (0.72, -1.1, 1.8),
                    (1.0, h0, k0),
                ];
                let i = keys.iter().rposition(|k| k.0 <= u).unwrap_or(0).min(3);
                let w = smooth((u - keys[i].0) / (keys[i + 1].0 - keys[i].0));
                let hip = keys[i].1 + w * (keys[i + 1].1 - keys[i].1);
                let knee = keys[i].2 + w * (keys[i + 1].2 - keys[i].2);
                let left = (n as i64 + i64::from(st.dir > 0.0)) % 2 == 0;
                let (h, k, side) = match left {
                    true => (L_HIP, L_KNEE, L_SHOULDER),
                    false => (R_HIP, R_KNEE, R_SHOULDER),
                };
                let e = window(u, 0.5, 0.5);
                q[PITCH] -= 0.2 * e;
                q[SPINE] -= 0.1 * e;
                (q[h], q[k]) = (hip, knee);
                // The stance leg's hip keeps the thigh where it was.
                let other = if left { R_HIP } else { L_HIP };
                q[other] += 0.2 * e;
                q[side] += 0.5 * e;
                planted = [!left, left];
            }
        }
        Move::Turn => {
            q[PITCH] = 0.03;
            let x = (tau - st.rest) / st.dur;
            let k = x.floor();
            let mut turned = (n * st.steps() + k.max(0.0)) * st.amp;
            if k >= 0.0 {
                // Step k: the swing foot up and over in 70 % of it, turning.
                let v = (x - k) / 0.7;
                turned += st.amp * smooth(v);
                if v < 1.0 {
                    let left = (k as i64 + i64::from(st.dir > 0.0)) % 2 == 0;
                    let (h, kn) = if left {
                        (L_HIP, L_KNEE)
                    } else {
                        (R_HIP, R_KNEE)
                    };
                    q[h] = -0.35 * bump(v);
                    q[kn] = 0.05 + 0.65 * bump(v);
                    planted = [!left, left];
                }
            }
            // The head and the chest lead the turn.
            let turning = smooth(x) * smooth(st.steps() - x);
            q[NECK + 2] += 0.35 * st.dir * turning;
            q[SPINE + 2] = 0.12 * st.dir * turning;
            q[YAW] = yaw + st.dir * turned;
        }
        Move::Desk | Move::Counter => {
            q[PITCH] = -0.05 * f64::from(mv == Move::Desk);
            desk(&mut q, tau, st.hold);
            match mv {
                Move::Desk => legs(&mut q, -st.amp, 0.08),
                // The legs stay upright under the trunk's lean.
                _ => legs(&mut q, 0.0, 0.05),
            }
        }
    }
    (q, planted)
}

/// Sites of `q` for a person at floor point `spot` whose `planted` feet
/// stay where they were put down (`feet`, updated): the body shifted so
/// the planted ankles keep their places; with none planted before, the
/// root stands over `spot` and the lower ankle at ankle height.
pub(super) fn plant(
    skel: &Skeleton,
    floor: &Floor,
    spot: DVec2,
    q: &[f64; NUM_DOFS],
    planted: [bool; 2],
    feet: &mut [Option<DVec3>; 2],
) -> [DVec3; K] {
    let ankles = [coco::LEFT_ANKLE, coco::RIGHT_ANKLE];
    let mut sites = place(skel, floor, spot, q);
    let (mut shift, mut n) = (DVec3::ZERO, 0.0);
    for i in 0..2 {
        if let (true, Some(at)) = (planted[i], feet[i]) {
            shift += at - sites[ankles[i]];
            n += 1.0;
        }
    }
    if n > 0.0 {
        sites = sites.map(|p| p + shift / n);
    }
    for i in 0..2 {
        feet[i] = planted[i].then(|| feet[i].unwrap_or(sites[ankles[i]]));
    }
    sites
}

/// A person doing one [`Move`].
pub(super) struct Mover {
    cue: Cue,
    skel: Skeleton,
    style: Style,
    feet: [Option<DVec3>; 2],
    /// The truth persons' `motion` class.
    class: &'static str,
}

impl Mover {
    /// `cue`'s person, body and style drawn from `rng` for `part`, the
    /// truth's class `cue.mv`'s name.
    pub(super) fn new(cue: Cue, part: Part, floor: &Floor, rng: &mut SmallRng) -> Mover {
        let f: [f64; 8] = std::array::from_fn(|_| (1.0 + 0.03 * normal(rng)).clamp(0.92, 1.08));
        let dims = BodyDims::from_stature(rng.random_range(1.55..1.95)).scaled(&f);
        let mut skel = Skeleton::new(dims);
        skel.base = Skeleton::base_for_up(floor.up);
        Mover {
            style: Style::draw(cue.mv, part, rng),
            cue,
            skel,
            feet: [None, None],
            class: cue.mv.name(),
        }
    }

    /// The same person under another truth class.
    pub(super) fn classed(self, class: &'static str) -> Mover {
        Mover { class, ..self }
    }

    /// The angles and planted feet at scene time `t` (after the start).
    fn pose(&self, t: f64) -> ([f64; NUM_DOFS], [bool; 2]) {
        let yaw = self.cue.yaw_deg.to_radians();
        angles(self.cue.mv, &self.style, t - self.cue.start, yaw)
    }
}

impl Figure for Mover {
    fn step(&mut self, t: f64, floor: &Floor) -> Option<[DVec3; K]> {
        if t < self.cue.start - 1e-9 {
            return None;
        }
        let (q, planted) = self.pose(t);
        let spot = DVec2::new(self.cue.spot.0, self.cue.spot.1);
        Some(plant(&self.skel, floor, spot, &q, planted, &mut self.feet))
    }

    fn stature(&self) -> f64 {
        self.skel.dims.stature
    }

    fn motion(&self) -> &'static str {
        self.class
    }
}

#[cfg(test)]
#[path = "moves_tests.rs"]
mod tests;
