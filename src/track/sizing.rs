//! A moving person's depth from their size in the image. One camera sees
//! depth through size alone, and the acceleration prior holds a fit near
//! its constant-velocity prediction in depth, whose velocity comes from
//! the fitted depths themselves: a runner who turns towards the camera
//! while partly behind someone nearer stays where the track was (street
//! seed 21: fitted at 9.4 m for a second while the runner closed from 9.3
//! to 4.7 m, seen from 6-13 keypoints), and a runner in flight, whom no
//! foot holds to the floor, trails the truth. After the fit, the spread of
//! the detection's seen keypoints against the spread of the fit's own
//! projection of them tells how much nearer or farther the person is than
//! fitted; smoothed over frames, a share of it moves the fit along its
//! line of sight (`along_ray`), and the velocity the track keeps follows.
//!
//! The tracker applies it only where nothing else holds the depth and the
//! prediction is the likely culprit: a standing person seen from
//! MIN_KEYPOINTS or more, moving at MOVING_SPEED or more (a still person's
//! prediction is their depth, and their size is no better: a croucher
//! fitted straight-legged shows smaller than the fit), partly behind someone
//! nearer or with no foot on the floor. Where a foot stands, the floor
//! holds the depth against a stature the benchmark's performers are
//! mostly shorter than (eyes at 0.83-0.90 of stature), and pulling them
//! to their size moved walkers' roots from 2.63 to 3.35 % of depth.

use super::tracker::REF_DT;
use crate::body::{Pose, Skeleton};
use crate::camera::Camera;
use crate::coco::NUM_KEYPOINTS;
use crate::fit::Observation;
use glam::DVec2;

/// Fewest seen keypoints whose spread counts as the person's size. Chosen
/// on the tuning part (48 street and kiosk seeds): from 6 the street's
/// duplicates rose (47 -> 78).
pub const MIN_KEYPOINTS: usize = 8;
/// Least mean speed (m/s, the track's mean velocity) for the size to move
/// the depth. Measured at 0 (the moves' squatter, partly hidden, fitted
/// straight-legged: root 9.1 -> 16.0 % of depth), 0.5 (12.0 %) and 1.
pub const MOVING_SPEED: f64 = 1.0;
/// The share of the smoothed size error the fit is moved by per frame of
/// REF_DT. Measured at 0.2, 0.35 (street duplicates 47 -> 59, jitter up)
/// and, before the speed gate, 0.1-1.
const PULL: f64 = 0.2;
/// The previous size error's weight in the smoothed one, per frame of
/// REF_DT: one frame's spread is noisy (keypoint noise, a limb the fit
/// places off). Measured at 0 (jitter +14 % street and kiosk), 0.5 and 0.75.
const SMOOTHING: f64 = 0.5;
/// Least spread (RMS distance from their centroid, ideal pixels) of the
/// seen keypoints for a size to be read from them.
const MIN_SPREAD_PX: f64 = 10.0;

/// The logarithm of how much larger detection `obs`'s seen keypoints spread
/// in the image than the same keypoints of `skel` posed at `pose`: positive
/// when the person is nearer than fitted. None with fewer than
/// MIN_KEYPOINTS seen or a spread under MIN_SPREAD_PX.
pub fn log_size_ratio(
    cam: &Camera,
    skel: &Skeleton,
    pose: &Pose,
    obs: &Observation,
) -> Option<f64> {
    let mut seen = [(DVec2::ZERO, DVec2::ZERO); NUM_KEYPOINTS];
    let mut n = 0;
    for k in (0..NUM_KEYPOINTS).filter(|&k| obs.conf[k] > 0.0) {
        seen[n] = (obs.uv[k], cam.project(skel.site(pose, k)));
        n += 1;
    }
    if n < MIN_KEYPOINTS {
        return None;
    }
    let seen = &seen[..n];
    let spread = |pick: fn(&(DVec2, DVec2)) -> DVec2| {
        let c = seen.iter().map(pick).sum::<DVec2>() / n as f64;
        (seen
            .iter()
            .map(|p| (pick(p) - c).length_squared())
            .sum::<f64>()
            / n as f64)
            .sqrt()
    };
    let (det, fit) = (spread(|p| p.0), spread(|p| p.1));
    (det >= MIN_SPREAD_PX && fit > 0.0).then(|| (det / fit).ln())
}

/// Smooths the track's size error `smoothed` with this frame's `ratio`
/// (`log_size_ratio`), `dt` seconds on, and returns the factor by which
/// the fitted root's camera-frame position is to be scaled: along its line
/// of sight, so its image stays where it is and its size moves towards the
/// detection's.
pub fn along_ray(smoothed: &mut f64, ratio: f64, dt: f64) -> f64 {
    let keep = SMOOTHING.powf(dt / REF_DT);
    *smoothed = keep * *smoothed + (1.0 - keep) * ratio;
    let pull = 1.0 - (1.0 - PULL).powf(dt / REF_DT);
    (-pull * *smoothed).exp()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::skeleton::dof;
    use crate::body::{BodyDims, NUM_DOFS};

    fn person(z: f64) -> (Camera, Skeleton, [f64; NUM_DOFS]) {
        let cam = Camera::pinhole(640, 480, 600.0, 600.0, 320.0, 240.0);
        let skel = Skeleton::new(BodyDims::from_stature(1.75));
        let mut q = [0.0; NUM_DOFS];
        q[dof::TX] = 0.4;
        q[dof::TZ] = z;
        (cam, skel, q)
    }

    #[test]
    fn a_person_nearer_than_fitted_reads_larger_by_the_depths_ratio() {
        let (cam, skel, q_true) = person(6.0);
        let obs = Observation::perfect(&skel, &cam, &q_true, 0.9);
        let (_, _, q_fit) = person(8.0);
        let mut pose = Pose::default();
        skel.forward(&q_fit, &mut pose);
        let r = log_size_ratio(&cam, &skel, &pose, &obs).unwrap();
        // Seen as a whole the size is the depth (to the body's own depth).
        assert!((r - (8.0f64 / 6.0).ln()).abs() < 0.02, "{r}");
        // The same fit where the person is: no error.
        skel.forward(&q_true, &mut pose);
        assert!(log_size_ratio(&cam, &skel, &pose, &obs).unwrap().abs() < 1e-9);
    }

    #[test]
    fn too_few_keypoints_or_too_small_a_spread_tell_no_size() {
        let (cam, skel, q) = person(6.0);
        let mut pose = Pose::default();
        skel.forward(&q, &mut pose);
        let mut obs = Observation::perfect(&skel, &cam, &q, 0.9);
        for k in MIN_KEYPOINTS - 1..NUM_KEYPOINTS {
            obs.conf[k] = 0.0;
        }
        assert_eq!(log_size_ratio(&cam, &skel, &pose, &obs), None);
        // The face alone, far away: a few pixels across.
        let (cam, skel, q) = person(60.0);
        skel.forward(&q, &mut pose);
        let mut obs = Observation::perfect(&skel, &cam, &q, 0.9);
        obs.conf[MIN_KEYPOINTS + 2..]
            .iter_mut()
            .for_each(|c| *c = 0.0);
        assert_eq!(log_size_ratio(&cam, &skel, &pose, &obs), None);
    }

    #[test]
    fn a_steady_size_error_is_taken_out_a_share_at_a_time() {
        // Fitted 8 m away, the person at 6 m: each frame moves the fit a
        // share of the way, the smoothing delaying the first frames, and
        // it hardly overshoots.
        let (mut z, truth) = (8.0f64, 6.0f64);
        let mut smoothed = 0.0;
        let mut steps = vec![];
        for _ in 0..60 {
            let k = along_ray(&mut smoothed, (z / truth).ln(), REF_DT);
            z *= k;
            steps.push(z);
        }
        assert!(steps[0] < 7.8 && steps[0] > 7.7, "{steps:?}");
        assert!(
            (steps[9] - truth).abs() < 0.2,
            "a third of a second: {steps:?}"
        );
        assert!((steps[29] - truth).abs() < 0.01, "{steps:?}");
        assert!(steps.iter().all(|&z| z > truth - 0.05), "{steps:?}");
        // A size that agrees moves nothing.
        let mut s = 0.0;
        assert_eq!(along_ray(&mut s, 0.0, REF_DT), 1.0);
    }
}
