//! A track's motion between fits: the constant-velocity prediction of the
//! next frame and its projection (`predict`, with the radial part from the
//! facing, `heading`), storing a fit and updating the root's smoothed and
//! mean velocities and its mean place (`commit`), and the cap on the
//! radial speed; with the frame-interval handling every velocity is scaled
//! by.

use super::*;

/// Weight of the previous velocity in the smoothed velocity that predicts the
/// next frame (0 = the last frame difference alone, the plain constant-
/// velocity model, which feeds every frame's noise into the prediction).
pub(super) const VELOCITY_SMOOTHING: f64 = 0.6;

/// Time constant (s) of the root's mean velocity, which a hidden track
/// coasts at across the line of sight (`coast`). The smoothed velocity
/// answers within a few frames, and a person half behind someone nearer is
/// fitted from the few keypoints left to see: in kiosk seeds 16 and 19 the
/// dancer's last fits before they were hidden took the track from 0.3-0.5
/// to 1.1 m/s while they danced in place; coasting at that, the hidden
/// track left them within 0.3-1.2 s (16: it died, the dancer uncounted
/// for 2.6 s, count 0.775; 19: the dancer born again beside it, 19
/// duplicate person-frames). Along the line of sight a hidden person's
/// depth is not seen at all (the mean keeps a drift in depth: seed 14's
/// dancer, fitted half seen, ran from 5.5 to 8.9 m). Measured on the
/// tuning part's 24 seeds: 0.93, 0.967 and 0.98 a frame (kiosk 1, 0 and 0
/// duplicates, 26 before), the mean alone (55) and the smoothed velocity
/// without its depth (20).
pub(super) const HIDDEN_VELOCITY_S: f64 = 1.0;

/// Time constant (s) of the root's mean position and of its mean distance
/// from it (`in_place`). Measured at 2, 3 and 5 s (48 tuning seeds, street
/// and kiosk): 2 s as 3 s, 5 s street duplicates 45 -> 53.
pub(super) const IN_PLACE_S: f64 = 3.0;

/// Fastest a root is predicted to move towards or away from the camera,
/// m/s (a jog; people cross the view faster than they close on a camera).
/// Tuned on the bench's tuning part: 2, 3, 4 m/s and uncapped.
pub(super) const MAX_RADIAL_SPEED: f64 = 3.0;

/// The share of its root's velocity a track partly behind someone nearer
/// (`overlapped_now`) keeps per frame of REF_DT. Its depth is then barely
/// observed, the fit follows the prediction, and whatever radial velocity
/// the prediction carries sustains itself: in the kiosk a dancer behind
/// the striker went from 4.3 to 7.1 m in 0.9 s, matched all along (true
/// 4.4-4.9 m), and was later born again. Decayed (a time constant of 20
/// frames, 0.67 s), such a drift runs out sooner; it is not stopped (the
/// same dancer still reaches 7.3 m). Tuned on the bench's tuning part for
/// the radial part alone: 0.93, 0.95, 0.97 and 1 (none). The lateral part
/// decays too since fits from a few keypoints gave it as well: in kiosk
/// seed 2 the dancer, fitted from 5-7 keypoints, then hidden, coasted at
/// 1.4 m/s out from behind the striker within 0.2 s, was no longer hidden
/// and died at `death_s` (with FLIP_AFTER_SWAPS; measured with it, not
/// tuned again).
pub(super) const OVERLAPPED_VELOCITY_KEEP: f64 = 0.95;

/// The gates measured in predicted 2D torso lengths (the association
/// cost, `outran`) take at least this share of the torso's length at its
/// depth (`gate_size`): a fit folded along the line of sight projects a
/// torso too short for them. Kiosk tuning seed 105: the dancer's track,
/// fitted 0.5 m too high and leaning back along the line of sight,
/// predicted a 10-14 px torso (true about 40); their own detection cost
/// 1.10 gates and went unmatched, and a candidate born beside the track,
/// five such torso lengths from it, took a new id (one switch, 5
/// duplicate person-frames). Tuning part (count / ID switches /
/// duplicates): kiosk 97-192 0.9841 / 1 / 8 -> 0.9844 / 0 / 3 at 0.6 and
/// at 0.8; at 1.0 kiosk 49-96 0.9855 -> 0.9847; every other tuning scene
/// identical at each (kiosk MPJPE within 0.5 mm). The fit's kernel and the
/// second chance's size bar keep the projected torso (`pred_size`), which
/// a bent person's detection shares: with the larger size wherever
/// `pred_size` serves, the kernel included, benders 138.2 -> 142.4 mm
/// (kiosk 97-192).
pub(super) const GATE_UPRIGHT_SHARE: f64 = 0.6;

/// The frame interval the motion priors were tuned at (30 fps). Velocities
/// are per second, and the smoothing and the acceleration weight are scaled
/// from this interval to the actual one, so dropped frames or another frame
/// rate change the precision, not the model.
pub const REF_DT: f64 = 1.0 / 30.0;

/// Frame intervals are clamped to this range: a repeated timestamp still
/// moves time on, and after a long gap the velocity is not extrapolated
/// over more than a second.
pub(super) const DT_RANGE: (f64, f64) = (1e-3, 1.0);

/// The root's three translation parameters of `q` (or of their velocity),
/// camera frame.
pub(super) fn root(q: &[f64; NUM_DOFS]) -> DVec3 {
    DVec3::from_slice(&q[dof::TX..=dof::TZ])
}

/// Stores a fitted pose, `dt` seconds after the previous one, and updates
/// the smoothed velocity (its time constant is the same at any frame rate).
pub(super) fn commit(cam: &Camera, t: &mut Track, q: [f64; NUM_DOFS], pose: &Pose, dt: f64) {
    let keep = VELOCITY_SMOOTHING.powf(dt / REF_DT);
    for d in 0..NUM_DOFS {
        t.vel[d] = if t.fitted == 0 {
            0.0
        } else {
            keep * t.vel[d] + (1.0 - keep) * (q[d] - t.q[d]) / dt
        };
    }
    cap_radial_speed(&mut t.vel, &q);
    t.vel_mean = if t.fitted == 0 {
        DVec3::ZERO
    } else {
        let keep = (-dt / HIDDEN_VELOCITY_S).exp();
        keep * t.vel_mean + (1.0 - keep) * (root(&q) - root(&t.q)) / dt
    };
    if t.fitted == 0 {
        (t.home, t.roam, t.home_s) = (root(&q), 0.0, 0.0);
    } else {
        let keep = (-dt / IN_PLACE_S).exp();
        t.home = keep * t.home + (1.0 - keep) * root(&q);
        t.roam = keep * t.roam + (1.0 - keep) * root(&q).distance(t.home);
        t.home_s += dt;
    }
    t.q = q;
    t.fitted += 1;
    for k in 0..NUM_KEYPOINTS {
        t.sites[k] = t.skel.site(pose, k);
    }
    t.in_view = init::in_view(cam, &t.sites);
}

/// Caps the root velocity's component along the line of sight to
/// MAX_RADIAL_SPEED, keeping the rest. Depth is what one camera measures
/// worst: a fit that jumps in depth gave its track a velocity the
/// acceleration prior then held, and the track flew away, matched or
/// coasting (a street walker's track at 1 m a frame, a half-seen person's
/// at 0.25).
pub(super) fn cap_radial_speed(vel: &mut [f64; NUM_DOFS], q: &[f64; NUM_DOFS]) {
    let v = root(vel);
    let ray = root(q).normalize_or_zero();
    let radial = v.dot(ray);
    let new = radial.clamp(-MAX_RADIAL_SPEED, MAX_RADIAL_SPEED);
    if new != radial {
        let v = v + ray * (new - radial);
        vel[dof::TX..=dof::TZ].copy_from_slice(&v.to_array());
    }
}

/// Constant (smoothed) velocity prediction of `t` for this frame, `dt`
/// seconds on, and its projection; a track in the clear moves towards or
/// away from the camera at its speed along its facing (`heading`).
pub(super) fn predict(cam: &Camera, t: &mut Track, dt: f64, pose: &mut Pose) {
    if t.in_clear {
        let (facing, up) = (heading::facing(&t.skel, &t.q), heading::up(&t.skel));
        let v = heading::radial_from_facing(root(&t.vel), t.vel_mean, root(&t.q), facing, up);
        t.vel[dof::TX..=dof::TZ].copy_from_slice(&v.to_array());
        cap_radial_speed(&mut t.vel, &t.q);
    }
    for d in 0..NUM_DOFS {
        t.q_pred[d] = t.q[d] + t.vel[d] * dt;
    }
    t.skel.forward(&t.q_pred, pose);
    let mut sites = [DVec3::ZERO; NUM_KEYPOINTS];
    for (k, site) in sites.iter_mut().enumerate() {
        let p = t.skel.site(pose, k);
        *site = p;
        t.pred_ok[k] = p.z > 0.05;
        t.pred_uv[k] = if t.pred_ok[k] {
            cam.project(p)
        } else {
            DVec2::ZERO
        };
    }
    let mid = |a: usize, b: usize| (t.pred_uv[a] + t.pred_uv[b]) * 0.5;
    let torso = mid(coco::LEFT_SHOULDER, coco::RIGHT_SHOULDER)
        .distance(mid(coco::LEFT_HIP, coco::RIGHT_HIP));
    t.pred_size = torso.max(5.0);
    let neck = (sites[coco::LEFT_SHOULDER] + sites[coco::RIGHT_SHOULDER]) * 0.5;
    let pelvis = coco::mid_hip(&sites);
    let upright = neck.distance(pelvis) * cam.fx / (0.5 * (neck.z + pelvis.z)).max(0.05);
    t.gate_size = torso.max(GATE_UPRIGHT_SHARE * upright).max(5.0);
}
