//! Which way a head faces, from its face as the detector sees it: the cue
//! a monocular view lacks otherwise. A person turned by an angle from the
//! camera and one turned by as much the other way round (their shoulder
//! lines mirrored in depth) project their shoulders, hips and limbs nearly
//! alike; their faces do not: a seen nose lies beside the ears on the side
//! the head is turned to. Read only from a face seen surely: a detector
//! only guesses (scores low) the eyes and nose of a head seen from behind.

use crate::coco;
use crate::fit::Observation;
use glam::DVec2;

/// A keypoint scored at least this is seen, not guessed: the detector's
/// guess at a face turned away scores low.
pub const SURE_CONF: f64 = 0.5;

/// Whether a detection shows the face surely: the nose and an eye scored
/// SURE_CONF or more (a head facing the camera, or seen in profile).
pub fn face_seen(obs: &Observation) -> bool {
    let sure = |k: usize| obs.conf[k] >= SURE_CONF;
    sure(coco::NOSE) && (sure(coco::LEFT_EYE) || sure(coco::RIGHT_EYE))
}

/// How far (image x, pixels) a nose at `nose` lies right of the midpoint of
/// the ears at `left` and `right`: which side the head is turned to.
pub fn nose_aside(nose: DVec2, left: DVec2, right: DVec2) -> f64 {
    nose.x - 0.5 * (left.x + right.x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::skeleton::dof;
    use crate::body::{BodyDims, Skeleton, NUM_DOFS};
    use crate::camera::Camera;

    /// The detection of a person 4 m ahead turned by `yaw` (0 faces the
    /// camera), every keypoint scored 0.9.
    fn seen_at(yaw: f64) -> Observation {
        let skel = Skeleton::new(BodyDims::from_stature(1.7));
        let cam = Camera::pinhole(640, 480, 600.0, 600.0, 320.0, 240.0);
        let mut q = [0.0; NUM_DOFS];
        q[dof::TZ] = 4.0;
        q[dof::YAW] = yaw;
        Observation::perfect(&skel, &cam, &q, 0.9)
    }

    #[test]
    fn a_guessed_face_is_not_seen() {
        let mut obs = seen_at(0.0);
        assert!(face_seen(&obs));
        obs.conf[coco::LEFT_EYE] = 0.2; // the detector's guess
        assert!(face_seen(&obs), "one eye suffices");
        obs.conf[coco::RIGHT_EYE] = 0.2;
        assert!(!face_seen(&obs));
        obs.conf[coco::RIGHT_EYE] = 0.9;
        obs.conf[coco::NOSE] = 0.0;
        assert!(!face_seen(&obs));
    }

    #[test]
    fn a_nose_lies_beside_the_ears_on_the_side_the_head_turns_to() {
        let aside = |yaw: f64| {
            let o = seen_at(yaw);
            let uv = |k: usize| o.uv[k];
            nose_aside(uv(coco::NOSE), uv(coco::LEFT_EAR), uv(coco::RIGHT_EAR))
        };
        assert!(aside(0.0).abs() < 1.0, "facing the camera: {}", aside(0.0));
        // Turned 70 degrees one way and the other: the shoulders project
        // within a few pixels of each other, the noses to either side.
        let (a, b) = (seen_at(1.2), seen_at(-1.2));
        for k in [coco::LEFT_SHOULDER, coco::RIGHT_SHOULDER] {
            assert!(
                (a.uv[k].x - b.uv[k].x).abs() < 3.0,
                "{} {}",
                a.uv[k],
                b.uv[k]
            );
        }
        let (left, right) = (aside(1.2), aside(-1.2));
        assert!(left * right < 0.0 && left.abs() > 5.0, "{left} {right}");
    }
}
