//! A moving person's velocity towards or away from the camera, from the way
//! they face. One camera sees depth worst: a track's radial velocity comes
//! from its fitted depths, which follow the prediction where the image says
//! little, so after a runner turns towards the camera their depth trails the
//! truth by several frames (3-4 in the street, their root then fitted too
//! far while they close in). Their heading is seen at once, and walkers and
//! runners move where they face: a track moving at MOVING_SPEED or more (its
//! mean velocity, so a fit's jitter or a turn on the spot does not count)
//! has the radial part of its velocity set to its speed along its facing.
//! Across the line of sight the image measures the velocity well and it is
//! kept. Someone moving more than about 45 degrees off their facing
//! (sidestepping, backing away, or a fit turned the wrong way round) keeps
//! their velocity.

use crate::body::skeleton::dof;
use crate::body::{Skeleton, NUM_DOFS};
use glam::{DMat3, DVec3};

/// Least horizontal speed of a track's mean velocity (m/s) for it to count
/// as moving where it faces: a brisk walk. Tuned on the bench's tuning part
/// (48 street and kiosk seeds): 1 and 2 m/s (see `radial_from_facing`).
pub const MOVING_SPEED: f64 = 1.5;

/// A velocity whose direction lies further from the facing than this
/// (cosine; about 45 degrees) is kept as it is: someone sidestepping or
/// moving backwards, or a fit facing the wrong way. At 120 degrees (-0.5)
/// a person facing the camera and sidestepping at 2 m/s was drawn towards
/// it, their range 0.32 m off at 6 m (0.045 without the rule), and 0.17 m
/// moving diagonally towards it (0.068; `tracker_tests.rs`'
/// `a_person_moving_aside_from_their_facing_keeps_their_range`). The
/// runners' roots (48 tuning seeds, as in `radial_from_facing`): 6.22 %
/// at 120 degrees, 6.34 % at 60, 6.52 % at this.
const ALONG_COS: f64 = 0.7;

/// The horizontal direction a skeleton at `q` faces, camera frame (at
/// yaw 0 the body faces the camera; the yaw turns it about the body's
/// vertical).
pub fn facing(skel: &Skeleton, q: &[f64; NUM_DOFS]) -> DVec3 {
    let f = skel.base * DMat3::from_rotation_y(q[dof::YAW]) * DVec3::NEG_Z;
    horizontal(f, up(skel)).normalize_or_zero()
}

/// The floor's up (the body's vertical) of `skel`, camera frame.
pub fn up(skel: &Skeleton) -> DVec3 {
    -(skel.base * DVec3::Y)
}

/// `v` without its part along `up`.
fn horizontal(v: DVec3, up: DVec3) -> DVec3 {
    v - up * v.dot(up)
}

/// The root velocity `vel` of a person at root `at`, facing `facing`
/// (`facing()`), whose mean velocity is `vel_mean`, with its radial part
/// (horizontal, along the line of sight) set to its horizontal speed along
/// its facing; `vel` unchanged for a person slower than MOVING_SPEED or
/// moving off their facing (ALONG_COS). `up` is the floor's up.
///
/// Chosen on the tuning part (48 street and kiosk seeds, `fit`/`eval` per
/// seed: runners' root error, street count / switches / duplicates, kiosk
/// the same): without 7.19 %, 0.951 / 93 / 93, 0.975 / 2 / 2; the radial
/// part set (this; the tracker then caps it at MAX_RADIAL_SPEED as every
/// prediction) 6.52 %, 0.951 / 97 / 87, the kiosk identical. The variants,
/// all measured with the gate at 120 degrees instead of ALONG_COS's 45:
/// this rule 6.22 %, 0.950 / 96 / 87 (uncapped 6.16 %, 0.951 / 94 / 91);
/// moved a third of the way to it per frame 6.50 %, 0.951 / 92 / 95; for
/// tracks partly behind someone nearer too 5.91 %, but street duplicates
/// 132, for those of them seen from 6 keypoints 5.87 % and 107, from 10
/// 6.14 % and 88 (their velocity decays on purpose,
/// `OVERLAPPED_VELOCITY_KEEP`); the whole horizontal velocity turned to
/// the facing, a third of the way per frame, 5.99 % with the overlapped,
/// duplicates 130, without them 6.55 % and 103; gated on the smoothed
/// instead of the mean velocity, the kiosk 0.974 / 5 / 13; from 1 m/s (a
/// third of the way) 6.46 %, from 2 m/s (uncapped) 6.59 %.
pub fn radial_from_facing(
    vel: DVec3,
    vel_mean: DVec3,
    at: DVec3,
    facing: DVec3,
    up: DVec3,
) -> DVec3 {
    let out = horizontal(at, up).normalize_or_zero();
    let vh = horizontal(vel, up);
    let moving = horizontal(vel_mean, up).length() >= MOVING_SPEED;
    if !moving || out == DVec3::ZERO || facing == DVec3::ZERO {
        return vel;
    }
    if vh.normalize_or_zero().dot(facing) < ALONG_COS {
        return vel;
    }
    let radial = vh.length() * facing.dot(out);
    vel + out * (radial - vh.dot(out))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::BodyDims;
    use crate::coco;

    const UP: DVec3 = DVec3::NEG_Y;

    #[test]
    fn a_skeleton_faces_where_its_nose_points() {
        let skel = Skeleton::new(BodyDims::from_stature(1.75));
        let mut pose = Default::default();
        for yaw in [0.0, 0.7, 1.6, -2.0, 3.0] {
            let mut q = [0.0; NUM_DOFS];
            q[dof::YAW] = yaw;
            q[dof::TZ] = 5.0;
            skel.forward(&q, &mut pose);
            let neck = (skel.site(&pose, coco::LEFT_SHOULDER)
                + skel.site(&pose, coco::RIGHT_SHOULDER))
                * 0.5;
            let nose = skel.site(&pose, coco::NOSE) - neck;
            let nose = (nose - UP * nose.dot(UP)).normalize();
            let f = facing(&skel, &q);
            assert!(f.dot(nose) > 0.95, "yaw {yaw}: facing {f}, nose {nose}");
            assert!(f.dot(UP).abs() < 1e-12);
        }
    }

    #[test]
    fn a_runner_turned_towards_the_camera_is_given_their_speed_towards_it() {
        let at = DVec3::new(1.0, 0.0, 8.0);
        let out = DVec3::new(1.0, 0.0, 8.0).normalize();
        let across = DVec3::new(8.0, 0.0, -1.0).normalize();
        // Running across at 4 m/s, now turned 40 degrees towards the camera.
        let vel = across * 4.0;
        let turn = 40f64.to_radians();
        let facing = across * turn.cos() - out * turn.sin();
        let v = radial_from_facing(vel, vel, at, facing, UP);
        assert!((v.dot(out) + 4.0 * turn.sin()).abs() < 1e-9, "{v}");
        assert!((v.dot(across) - 4.0).abs() < 1e-9, "across kept: {v}");
        // Facing it straight on while still moving across: a sidestep
        // (90 degrees off the facing), kept.
        assert_eq!(radial_from_facing(vel, vel, at, -out, UP), vel);
        // The vertical part is kept.
        let v = radial_from_facing(vel + UP * 0.5, vel, at, facing, UP);
        assert!((v.dot(UP) - 0.5).abs() < 1e-9, "{v}");
    }

    #[test]
    fn slow_sidestepping_or_backward_movers_keep_their_velocity() {
        let at = DVec3::new(0.0, 0.0, 5.0);
        let out = DVec3::Z;
        // Coming on along the facing: at a mean speed of MOVING_SPEED the
        // radial part is set, below it (a stride's jitter) it is kept.
        let vel = DVec3::new(1.0, 0.0, -1.8);
        let mean = |s: f64| DVec3::new(s, 0.0, 0.0);
        let set = radial_from_facing(vel, mean(MOVING_SPEED), at, -out, UP);
        assert!((set.z + vel.length()).abs() < 1e-9, "{set}");
        assert_eq!(
            radial_from_facing(vel, mean(MOVING_SPEED * 0.9), at, -out, UP),
            vel
        );
        // Sidestepping while facing the camera.
        let aside = DVec3::new(2.0, 0.0, 0.0);
        assert_eq!(radial_from_facing(aside, aside, at, -out, UP), aside);
        // Backing away from the camera while facing it.
        let back = out * 2.0;
        assert_eq!(radial_from_facing(back, back, at, -out, UP), back);
        // Without a facing (degenerate), nothing changes.
        assert_eq!(radial_from_facing(vel, vel, at, DVec3::ZERO, UP), vel);
    }
}
