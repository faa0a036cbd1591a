//! Choreography of the scenarios: one [`Script`] of floor keyframes per
//! scripted person, and the gait and gesture joint angles they move with;
//! one [`Act`] per performer of real motion.
//!
//! Floor coordinates `(a, b)` are metres: `a` lateral (positive to the
//! camera's right), `b` forward along the floor from the point below the
//! camera. Scripts of `Walk`, `Distorted` and `Crowd` keep people apart in
//! the image (no two people ever swap left/right order while both are in
//! view), so every ID switch a tracker makes there is its own fault.

use super::clips::Class;
use crate::body::skeleton::{clamp_to_limits, dof, NUM_DOFS};
use std::f64::consts::{PI, TAU};

/// One person's part: straight walks between floor keyframes `(t, a, b)`
/// (a repeated position = standing). The person exists from the first
/// keyframe's time to the last's.
#[derive(Clone, Copy, Debug)]
pub struct Script {
    pub keys: &'static [(f64, f64, f64)],
    /// Waves and gestures with the arms while standing (facing the camera).
    pub gestures: bool,
    /// The truth's motion class: "scripted", or "approach" for someone who
    /// comes up to a camera until their legs leave the image.
    pub motion: &'static str,
}

const fn script(keys: &'static [(f64, f64, f64)], gestures: bool) -> Script {
    Script {
        keys,
        gestures,
        motion: "scripted",
    }
}

/// A script of someone who steps up close to the camera ("approach").
const fn approach(keys: &'static [(f64, f64, f64)]) -> Script {
    Script {
        motion: "approach",
        ..script(keys, true)
    }
}

/// Pinhole 640x480, f = 600 (56 deg horizontal field): fully visible from
/// about 2.8 m; in view laterally while |a| < 0.53 b.
pub(super) const WALK: [Script; 5] = [
    // Stands waving on the right, then walks out to the right.
    script(&[(0.0, 1.6, 5.0), (10.0, 1.6, 5.0), (12.8, 5.2, 5.0)], true),
    // Walks in from 11 m on the left towards the camera, leaves to the left.
    script(
        &[(0.0, -1.0, 11.0), (6.0, -1.0, 3.2), (7.5, -3.2, 3.2)],
        false,
    ),
    // Crosses the whole view left to right at 6.5 m, behind everyone's time.
    script(&[(7.0, -4.2, 6.5), (14.5, 4.8, 6.5)], false),
    // Enters from the left close by, turns and walks away to 10 m.
    script(
        &[
            (11.0, -2.4, 3.0),
            (12.4, -0.6, 3.0),
            (17.8, -0.6, 10.0),
            (20.0, -0.6, 10.0),
        ],
        false,
    ),
    // Walks in from 13.5 m on the right, stops at 5.2 m and gestures.
    script(
        &[(11.6, 1.2, 13.5), (18.0, 1.2, 5.2), (20.0, 1.2, 5.2)],
        true,
    ),
];

/// Wide angle, f = 270 with barrel distortion: the image edge is at ideal
/// |a| ~ 1.5 b, so the same story is staged closer and wider.
pub(super) const DISTORTED: [Script; 5] = [
    script(&[(0.0, 2.4, 3.0), (10.0, 2.4, 3.0), (12.8, 6.0, 3.0)], true),
    script(
        &[(0.0, -1.2, 9.0), (5.0, -1.2, 2.4), (7.5, -4.6, 2.4)],
        false,
    ),
    script(&[(7.5, -5.9, 3.6), (16.5, 5.9, 3.6)], false),
    script(
        &[
            (13.0, -3.6, 2.2),
            (15.1, -0.9, 2.2),
            (18.8, -0.9, 7.0),
            (20.0, -0.9, 7.0),
        ],
        false,
    ),
    script(
        &[(13.5, 2.0, 10.0), (18.5, 2.0, 3.5), (20.0, 2.0, 3.5)],
        true,
    ),
];

/// Both meet in the middle of the image at t = 5 s.
pub(super) const CROSSING: [Script; 2] = [
    script(&[(0.0, -4.5, 4.0), (10.0, 4.5, 4.0)], false),
    script(&[(0.0, 6.0, 7.0), (10.0, -6.0, 7.0)], false),
];

/// `Crowd(n)` plays the first `n`: everyone is in view for the whole 10 s, on
/// a lane of fixed bearing `a / b` (+-0.085, +-0.255, +-0.42; 100 px apart
/// in the image, filled from the centre outwards), walking back and forth
/// along it or standing and gesturing, 3.4 to 9 m away. Walk camera.
pub(super) const CROWD: [Script; 6] = [
    // Bearing -0.085: walks away and back between 4 and 8 m.
    script(
        &[
            (0.0, -0.34, 4.0),
            (3.1, -0.68, 8.0),
            (6.2, -0.34, 4.0),
            (9.3, -0.68, 8.0),
            (10.0, -0.68, 8.0),
        ],
        false,
    ),
    // Bearing +0.085: gestures at 7 m, steps forward to 5.5 m, gestures.
    script(
        &[
            (0.0, 0.6, 7.0),
            (4.0, 0.6, 7.0),
            (5.2, 0.47, 5.5),
            (10.0, 0.47, 5.5),
        ],
        true,
    ),
    // Bearing -0.255: walks towards the camera and back between 6.6 and 3.4 m.
    script(
        &[
            (0.0, -1.68, 6.6),
            (2.5, -0.87, 3.4),
            (5.0, -1.68, 6.6),
            (7.5, -0.87, 3.4),
            (10.0, -1.68, 6.6),
        ],
        false,
    ),
    // Bearing +0.255: walks away and back between 5 and 9 m.
    script(
        &[
            (0.0, 1.28, 5.0),
            (3.1, 2.3, 9.0),
            (6.2, 1.28, 5.0),
            (9.3, 2.3, 9.0),
            (10.0, 2.3, 9.0),
        ],
        false,
    ),
    // Bearing -0.42: gestures at 7.5 m, steps forward to 5.5 m, gestures.
    script(
        &[
            (0.0, -3.15, 7.5),
            (5.0, -3.15, 7.5),
            (6.6, -2.31, 5.5),
            (10.0, -2.31, 5.5),
        ],
        true,
    ),
    // Bearing +0.42: walks back and forth between 3.6 and 6.4 m.
    script(
        &[
            (0.0, 1.51, 3.6),
            (2.2, 2.69, 6.4),
            (4.4, 1.51, 3.6),
            (6.6, 2.69, 6.4),
            (8.8, 1.51, 3.6),
            (10.0, 1.51, 3.6),
        ],
        false,
    ),
];

/// Up to a kiosk's camera (1.75 m high, pitched 15 degrees, f = 380: the
/// floor is in view from 1.6 m on): one walks up from 6 m and stands at
/// 1.1 m, their knees and feet out of the image, then leaves; one steps in
/// from the side at 1.2 m and stays, never showing their feet;
/// one crosses behind both at 4 m. The two at the camera gesture while
/// they stand.
pub(super) const APPROACH: [Script; 3] = [
    approach(&[
        (0.0, -0.3, 6.0),
        (4.0, -0.3, 1.1),
        (9.0, -0.3, 1.1),
        (11.0, -2.6, 2.2),
        (12.0, -2.6, 2.2),
    ]),
    approach(&[(1.5, 2.0, 1.2), (4.0, 0.45, 1.2), (12.0, 0.45, 1.2)]),
    script(&[(5.5, -4.0, 4.0), (11.5, 4.0, 4.0)], false),
];

/// The held-out approach, another camera (1.5 m, 8 degrees, f = 340 with
/// mild barrel distortion) and the story mirrored and re-timed: the one
/// stepping in from the side comes first, closer (1 m), and walks away
/// to 5 m; the one walking up stops at 0.95 m.
pub(super) const APPROACH_HELD: [Script; 3] = [
    approach(&[
        (0.5, -2.4, 1.0),
        (3.0, -0.5, 1.0),
        (8.5, -0.5, 1.0),
        (12.0, -0.5, 5.0),
    ]),
    approach(&[
        (0.0, 0.5, 7.0),
        (5.0, 0.25, 0.95),
        (10.0, 0.25, 0.95),
        (12.0, 2.6, 2.4),
    ]),
    script(&[(3.0, 5.0, 5.0), (9.0, -5.0, 5.0)], false),
];

/// One performer of a scene of real motion: clips of `class` chained as
/// one person (`performer::Performer::chain`) from `start` to the scene's
/// end, first at floor point `spot`, facing `yaw_deg` (0 faces the camera)
/// give or take 30 degrees, steered back to the spot by up to `max_turn`
/// radians a clip once more than `radius` metres away.
#[derive(Clone, Copy, Debug)]
pub struct Act {
    pub class: Class,
    pub spot: (f64, f64),
    pub radius: f64,
    pub max_turn: f64,
    pub yaw_deg: f64,
    pub start: f64,
}

const fn act(class: Class, spot: (f64, f64), radius: f64, max_turn: f64, yaw_deg: f64) -> Act {
    Act {
        class,
        spot,
        radius,
        max_turn,
        yaw_deg,
        start: 0.0,
    }
}

/// A street or a plaza, the walk camera: a walker and a runner going round
/// their spots (the runner at 8 m, often leaving the view and coming back),
/// a jumper and a basketball player near theirs.
pub(super) const STREET: [Act; 4] = [
    act(Class::Walk, (-1.5, 5.5), 1.5, 2.5, 90.0),
    act(Class::Run, (0.8, 8.0), 2.0, 2.5, -90.0),
    act(Class::Jump, (1.1, 5.0), 0.5, 1.5, 0.0),
    act(Class::Basketball, (-0.3, 6.8), 1.0, 2.0, 45.0),
];

/// In front of a kiosk's wide-angle camera, 2.5 to 4.5 m away: a person
/// striking close in front, a dancer behind them (often hidden), one
/// bending and lifting to the side, who steps in after 2 s.
pub(super) const KIOSK: [Act; 3] = [
    act(Class::Strike, (0.0, 2.6), 0.4, 1.0, 0.0),
    act(Class::Dance, (0.4, 4.2), 0.5, 3.0, 0.0),
    Act {
        start: 2.0,
        ..act(Class::Bend, (-1.3, 3.4), 0.4, 1.0, 20.0)
    },
];

/// Joint angles: gait at `phase` with amplitude `amp` (0 standing, 1 walking),
/// blended with arm gestures of weight `gesture` while standing.
pub(crate) fn angles(phase: f64, amp: f64, gesture: f64, t: f64, yaw: f64) -> [f64; NUM_DOFS] {
    use dof::*;
    let mut q = [0.0; NUM_DOFS];
    let s = phase.sin();
    let knee = |ph: f64| amp * (0.1 + 0.6 * (ph + 2.6).sin().max(0.0)) + (1.0 - amp) * 0.05;
    q[YAW] = yaw;
    q[PITCH] = 0.03 * amp;
    q[ROLL] = 0.03 * s * amp;
    q[SPINE] = 0.04 * amp + 0.02 * (2.0 * phase).sin() * amp;
    q[SPINE + 2] = 0.08 * s * amp;
    q[NECK] = 0.05 + 0.03 * (0.7 * t).sin();
    q[NECK + 2] = 0.1 * (0.4 * t).sin();
    q[L_HIP] = -0.35 * s * amp;
    q[R_HIP] = 0.35 * s * amp;
    q[L_KNEE] = knee(phase);
    q[R_KNEE] = knee(phase + PI);
    // Arms (shoulder flex, abduction, twist, elbow; left then right):
    // opposite-phase swing, blended into gestures when standing.
    let walk_l = [0.3 * s * amp, -0.12, 0.0, -0.3];
    let walk_r = [-0.3 * s * amp, 0.12, 0.0, -0.3];
    let wave = |period: f64, off: f64| 0.5 + 0.5 * (TAU * t / period + off).sin();
    let wave_l = [
        -0.3,
        -1.2 - 0.9 * wave(5.0, 0.0),
        0.2,
        -0.9 - 0.6 * (TAU * 1.2 * t).sin(),
    ];
    let wave_r = [
        -0.3 - 0.6 * wave(3.7, 1.0),
        0.2 + 0.3 * wave(4.3, 0.0),
        0.0,
        -0.7 - 0.5 * (TAU * t / 2.1).sin(),
    ];
    let g = gesture * (1.0 - amp);
    for (i, d) in [L_SHOULDER, L_SHOULDER + 1, L_SHOULDER + 2, L_ELBOW]
        .into_iter()
        .enumerate()
    {
        q[d] = (1.0 - g) * walk_l[i] + g * wave_l[i];
    }
    for (i, d) in [R_SHOULDER, R_SHOULDER + 1, R_SHOULDER + 2, R_ELBOW]
        .into_iter()
        .enumerate()
    {
        q[d] = (1.0 - g) * walk_r[i] + g * wave_r[i];
    }
    q[SPINE + 2] += g * 0.15 * (TAU * t / 6.0).sin();
    q[NECK + 2] += g * 0.3 * (TAU * t / 7.0).sin();
    clamp_to_limits(&mut q);
    q
}
