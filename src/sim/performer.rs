//! A person moving as a motion capture clip does, placed in a scene: the
//! clip's keypoints (`mocap::Motion`: y up, its floor at y = 0) stood on
//! the scene's floor at a floor point, turned so the person first faces a
//! chosen heading, from a start time for the clip's length. The scripted
//! people of `scene` walk by our own gait; a performer brings real motion
//! (dance, runs, jumps, punches) into the same scenes.

use super::mocap::Motion;
use super::scene::floor_point;
use crate::body::skeleton::Skeleton;
use crate::camera::Floor;
use crate::coco;
use glam::{DMat3, DVec2, DVec3};

pub struct Performer {
    motion: Motion,
    /// Floor point of the clip's first mid-hip, metres right and forward.
    at: DVec2,
    /// Clip (y up) to the body's frame (y down), turned to the heading.
    turn: DMat3,
    /// The first frame's mid-hip on the clip's floor.
    origin: DVec3,
    start: f64,
}

/// Yaw of a horizontal direction in the body frame (y down): the angle
/// `R_y(yaw)` turns (0, 0, -1) by to reach it, as `scene::heading`.
fn yaw_of(v: DVec3) -> f64 {
    f64::atan2(-v.x, -v.z)
}

/// A clip point (x, y up, z) in the body frame (x, y down, -z): a half
/// turn about x, so the person is not mirrored.
fn to_body(p: DVec3) -> DVec3 {
    DVec3::new(p.x, -p.y, -p.z)
}

impl Performer {
    /// `motion` from `start` seconds of scene time, its first mid-hip over
    /// floor point `at`, first facing `yaw` (0 faces the camera, as the
    /// scripted people's).
    pub fn new(motion: Motion, at: DVec2, yaw: f64, start: f64) -> Performer {
        let f = &motion.frames[0];
        let hip = (f[coco::LEFT_HIP] + f[coco::RIGHT_HIP]) / 2.0;
        let ears = (f[coco::LEFT_EAR] + f[coco::RIGHT_EAR]) / 2.0;
        let facing = to_body((f[coco::NOSE] - ears).with_y(0.0));
        let turn = DMat3::from_rotation_y(yaw - yaw_of(facing));
        Performer {
            motion,
            at,
            turn,
            origin: hip.with_y(0.0),
            start,
        }
    }

    /// Seconds the clip lasts.
    pub fn duration(&self) -> f64 {
        self.motion.frames.len() as f64 / self.motion.fps
    }

    /// The keypoints (camera frame) at scene time `t`, or None outside the
    /// clip's time.
    pub fn sites(&self, floor: &Floor, t: f64) -> Option<[DVec3; 17]> {
        // The frame shown at t (a scene frame's time is a clip frame's).
        let k = ((t - self.start) * self.motion.fps + 1e-6).floor();
        if k < 0.0 || k as usize >= self.motion.frames.len() {
            return None;
        }
        let base = Skeleton::base_for_up(floor.up);
        let ground = floor_point(floor, base, self.at.x, self.at.y);
        let frame = &self.motion.frames[k as usize];
        Some(frame.map(|p| ground + base * (self.turn * to_body(p - self.origin))))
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
            .map(|s| {
                floor
                    .height_of(s[coco::LEFT_ANKLE])
                    .min(floor.height_of(s[coco::RIGHT_ANKLE]))
            })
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
}
