//! The fitting energy of one person (paper eq. 1 and 5), written as a cost to
//! minimise, with its Gauss-Newton normal equations:
//!
//! E(q) = sum_k c_k (1 - exp(-|proj(site_k(q)) - j_k|^2 / sigma^2))   (fit, eq. 5)
//!      + w_L sum_d (s_L * violation_d)^2                                (joint limits)
//!      + w_A sum_d (s_d * (q_d - q_pred_d))^2                           (acceleration;
//!        the root's depth's times `fit.accel_depth`; the limbs' Cauchy-robust
//!        beyond `Weights::accel_robust_rad`)
//!      + w_P sum_d (p_d * (q_d - neutral_d))^2                          (pose prior: the
//!        neutral of `fit.posture`, `posture::Posture`; the knees', the pelvis's
//!        pitch and the spine's flexion Cauchy-robust beyond their scale s
//!        (`robust_scale`): p^2 s^2 ln(1 + (r / s)^2))
//!      + w_P (p_H * (hip_flex_L + hip_flex_R - 2 neutral_hip))^2        (hips' common mode;
//!        Cauchy-robust beyond HIP_COMMON_ROBUST_RAD)
//!      + w_F (s_F * (height(lower ankle) - ankle height))^2             (floor contact;
//!        the lower of the feet that may touch, none in a run's flight;
//!        Welsch-robust at HIDDEN_FLOOR_M for a foot out of view)
//!      + w_R (0.5 |a(q) - mu_k|^2_{P_k} + c_k - min_j c_j)             (learned prior:
//!        the best component k of `prior::Mixture::learned`, over the angles a(q))
//!
//! Maximising the paper's E_fit - w_L E_L - w_A E_A is minimising this. The
//! Gaussian-kernel term is the Welsch robust loss; its Gauss-Newton form is
//! iteratively reweighted least squares with weight c_k exp(-r^2/sigma^2) /
//! sigma^2 per keypoint. `q_pred` is the constant-velocity prediction
//! 2 q[t-1] - q[t-2], so (q - q_pred) is the parameters' acceleration.

use super::posture::Posture;
use super::prior::{self, Mixture};
use crate::body::skeleton::{dof, LIMITS};
use crate::body::{Pose, Skeleton, NUM_DOFS};
use crate::camera::{Camera, Floor};
use crate::coco::{self, NUM_KEYPOINTS};
use glam::{DMat2, DVec2, DVec3};
use nalgebra::{SMatrix, SVector};

pub type Mat = SMatrix<f64, NUM_DOFS, NUM_DOFS>;
pub type Vector = SVector<f64, NUM_DOFS>;

/// Stiffness of the joint-limit penalty per radian of violation.
const LIMIT_SCALE: f64 = 30.0;
/// Acceleration scales: per metre of a root translation, per radian of a rotation.
const ACCEL_TRANSLATION: f64 = 20.0;
/// Was 10 (set with the scripted scenes of the first benchmark). Against
/// real motion it held limbs back: a joint turned 0.8 rad beyond its
/// prediction cost 1.9, more than two keypoints seen at 0.8 pay (1.6), so
/// a dancer's raised arm stayed down while the detector saw it up, and the
/// association cost grew until the track was lost (kiosk seed 10). Measured
/// on the bench's tuning part (twelve seeds) at 10, 8, 7, 6 and 5 (weights
/// 1, 0.64, 0.49, 0.36, 0.25): street 139.8 / 131.1 / 128.6 / 127.1 /
/// 126.4 mm, dance 217.0 / 212.5 / 206.3 / 198.9 / 195.9, run 183.0 /
/// 169.1 / 165.4 / 161.6 / 160.1, kiosk switches 2 / 0 / 0 / 3 / 3. The
/// root's (20) at half its weight, alone: street duplicates 66 -> 8,
/// street MPJPE 139.8 -> 141.7, switches in the scripted moves 0 -> 3; at
/// 0.56 of it with the joints' at 7: street duplicates 55 -> 8, kiosk
/// switches 0 -> 4. Not taken.
const ACCEL_ROTATION: f64 = 7.0;
/// Beyond this deviation from its constant-velocity prediction in one
/// frame at the reference rate (rad; 180 rad/s^2) a limb's acceleration
/// prior grows only logarithmically (Cauchy): a runner's or a dancer's
/// limbs reverse within a few frames, which the quadratic held back, while
/// the detector's jitter (a few hundredths of a radian) is damped as
/// before. The trunk, neck and root keep the quadratic (including them
/// changed nothing measurable). Measured on the tuning part (street and
/// kiosk 48 seeds, moves 24) at 0.1, 0.15, 0.2 and 0.3 rad; at 0.2
/// (`MOCAPD_BENCH_SEEDS=48 cargo bench --bench accuracy -- tune`): run
/// 165.9 -> 160.3 mm, dance 195.8 -> 191.8, jump 113.3 -> 110.4,
/// basketball 115.5 -> 113.1, walk 95.2 -> 95.6, sit 116.3 -> 117.2,
/// drivers 96.7 -> 97.6; street duplicates 91 -> 104, moves switches 1 ->
/// 3, the accel error (jitter) 46.8 -> 48.2 m/s^2 on the street. At 0.15
/// runners 158.3 and dancers 187.4 but walkers 96.1, drivers 98.2, kiosk
/// count 0.975 -> 0.970; at 0.1 kiosk duplicates 44.
pub const ACCEL_ROBUST_RAD: f64 = 0.2;
const ARM_PRIOR: f64 = 0.15;
/// The limbs' twists (the upper arms' and the thighs' turn about their
/// own axis, which sets the plane an elbow or a knee bends in) show in 2D
/// only through the bent limb, so they are held more firmly than the
/// arms' swings (ARM_PRIOR), as firmly as the legs'. At 1.5 (set with the
/// scripted scenes) they held a striker's bent arm or a bender's knee in
/// a plane the image did not show. Chosen on the tuning part (street and
/// kiosk 48 seeds, then every other tuning scene; `mocapd fit` and `eval`
/// per seed) at 1.5, 0.75, 0.5, 0.47, 0.3 and 0: at 0.5 street walkers
/// 91.1 -> 87.9 mm, basketball 108.5 -> 106.2, benders 153.5 -> 147.6,
/// strikers 110.0 -> 107.7, the sitter 119.8 -> 111.6, kiosk count 0.970
/// -> 0.977, roots and the scripted walk (53.7 -> 52.7) as before; at 0.3
/// street switches 52 -> 61, at 0 runners 146.7 -> 161.4.
const LIMB_TWIST_PRIOR: f64 = 0.5;
const LEG_PRIOR: f64 = 0.5;
/// Beyond this bend from neutral (rad) the knees' pose prior grows only
/// logarithmically (Cauchy): a quadratic pull outweighed the saturating
/// image term of a bent leg, and a squat seen whole (knees 1.0 / 1.8 / 2.2
/// rad, perfect keypoints, predicted where it is) was fitted at 0.72 /
/// 1.24 / 1.45. Near neutral, where a leg seen from the front bends in
/// depth unseen, it holds as before. Measured on the tuning part (street and
/// kiosk 48 seeds, moves 24) at 0.2, 0.3, 0.4 and 0.5 rad: at 0.4 walkers
/// 100.1 -> 95.8 mm, jumpers 117.2 -> 114.2, runners 167.1 -> 165.2,
/// dancers 198.4 -> 196.5, kiosk switches and duplicates unchanged (2 /
/// 2), street duplicates 87 -> 92; at 0.2-0.3 walkers 93.3-94.9 but kiosk
/// 6 / 51 and 3 / 4. Robust hips as well (0.3): street duplicates 104.
/// With the trunk's and the limbs' acceleration priors robust too
/// (TRUNK_ROBUST_RAD, ACCEL_ROBUST_RAD) 0.3 no longer costs the kiosk:
/// measured again at 0.2, 0.25, 0.3, 0.4 and 0.5 (same seeds), at 0.3
/// walkers 95.6 -> 94.6, jumpers 110.4 -> 108.6, runners 160.3 -> 158.8,
/// sitters 123.0 -> 118.9, street duplicates 104 -> 92, kiosk 1 / 2 and
/// moves counts unchanged; at 0.25 street switches 97 -> 101, at 0.2
/// street duplicates 148. 0.3 since then.
const KNEE_ROBUST_RAD: f64 = 0.3;
/// Beyond this lean or forward bend from neutral (rad) the trunk's pose
/// prior (the pelvis's pitch and the spine's flexion) grows only
/// logarithmically, as the knees' does: a person bending to lift, a
/// squatter or a sitter leans 0.5-1.2 rad, and facing the camera the lean
/// shows only as a shorter 2D torso, which the quadratic pull of an upright
/// trunk explained by distance. Small leans (a walker's, a runner's) are
/// held as before, which a trunk softened throughout was not (tried at a
/// third of its stiffness: bend 161 mm but street duplicates 92 -> 110,
/// kiosk 2 -> 25). Measured on the tuning part (street and kiosk 48
/// seeds, moves 24) at 0.25, 0.3, 0.4 and 0.5 rad: at 0.3 kiosk bend 178.2
/// -> 154.4 mm, crouch 213.0 -> 208.7, sit 135.0 -> 127.7, jump 114.2 ->
/// 113.3, street 0.950 / 97 / 92 -> 0.948 / 97 / 92, kiosk 2 / 2 -> 2 / 1,
/// moves switches 1 -> 0; at 0.25 bend 155.1, crouch 205.3 but kiosk
/// switches 3, count 0.976 -> 0.970. The spine's flexion alone: kiosk
/// duplicates 7; the pitch alone: bend 174.2.
const TRUNK_ROBUST_RAD: f64 = 0.3;
/// Beyond this common-mode flexion of the hips (their two deviations from
/// neutral summed, rad: both thighs 0.9 rad forward) the common mode's
/// prior is Cauchy: a squat or a sit flexes both hips 1.3-2 rad, which the
/// quadratic held back. Measured with the trunk's at 0.3 (same seeds) at
/// 0.8, 1.2, 1.5, 1.8 and 2.4: sit 127.7 -> 126.3 / 118.5 / 120.4 / 121.1
/// / 123.4 mm, jump 113.3 -> 118.3 / 116.4 / 113.9 / 113.3 / 113.4, kiosk
/// switches and duplicates 2 / 1 -> 2 / 2, 3 / 2, 2 / 2, 1 / 1, 2 / 2.
const HIP_COMMON_ROBUST_RAD: f64 = 1.8;
/// Hip flexion has a joint prior, the way gait data is distributed: the two
/// hips swing in anti-phase (the stride, up to +-0.35 rad in walking), while
/// both thighs forward or back together (sitting, leaning) is rarer. The
/// stride mode gets a quarter of the limbs' stiffness (HIP_FLEX_PRIOR per hip);
/// the common mode keeps exactly the stiffness it had with LEG_PRIOR per hip:
/// 2 HIP_FLEX^2 + 4 HIP_COMMON^2 = 2 LEG^2. Without it, a leg seen along the
/// line of sight (walking towards or away from the camera) was explained by
/// the depth-mirrored solution with both legs forward.
const HIP_FLEX_PRIOR: f64 = 0.5 * LEG_PRIOR;
const HIP_COMMON_PRIOR: f64 = 0.306_186_217_847_897_2; // sqrt((LEG^2 - HIP_FLEX^2) / 2)
/// Floor-contact scale per metre of the standing ankle's height error.
const FLOOR_SCALE: f64 = 10.0;
/// Kernel width (m) of the floor term for a foot out of view: a person
/// whose legs are hidden may stand or crouch. Near the floor the term
/// holds such a foot as a seen one; a foot far from it (a squat explained
/// by a standing model, whose feet then sink 0.3-0.7 m below the floor at
/// the depth the shoulders' width gives) is let go, where before the fit
/// brought the model nearer until its feet touched. 0.07, 0.1, 0.15 and
/// 0.2 m were measured on the benchmark's tuning part, and the kernel for
/// a hidden foot only while both are hidden: this one kept the kiosk's
/// and the moves' tracks apart best (the kiosk's hidden dancer keeps
/// their id).
const HIDDEN_FLOOR_M: f64 = 0.1;

/// One person's 2D evidence in ideal (undistorted) pixels.
#[derive(Debug, Clone, Copy)]
pub struct Observation {
    pub uv: [DVec2; NUM_KEYPOINTS],
    /// Confidence per keypoint; 0 = not seen.
    pub conf: [f64; NUM_KEYPOINTS],
    /// Per keypoint, the lens distortion's Jacobian at `uv` (raw pixels per
    /// ideal pixel; identity without distortion). Residuals are measured in
    /// raw pixels through it, where the detector's noise is isotropic.
    pub to_raw: [DMat2; NUM_KEYPOINTS],
}

impl Default for Observation {
    fn default() -> Self {
        Observation {
            uv: [DVec2::ZERO; NUM_KEYPOINTS],
            conf: [0.0; NUM_KEYPOINTS],
            to_raw: [DMat2::IDENTITY; NUM_KEYPOINTS],
        }
    }
}

impl Observation {
    /// Every keypoint of `skel` at `q` seen exactly, confidence `conf`
    /// (test scenes).
    #[cfg(test)]
    pub(crate) fn perfect(skel: &Skeleton, cam: &Camera, q: &[f64; NUM_DOFS], conf: f64) -> Self {
        let mut pose = Pose::default();
        skel.forward(q, &mut pose);
        let mut obs = Observation::default();
        for k in 0..NUM_KEYPOINTS {
            obs.uv[k] = cam.project(skel.site(&pose, k));
            obs.conf[k] = conf;
        }
        obs
    }

    /// Mean of the seen keypoints among `ks` (ideal pixels), if any is seen.
    pub fn mean_seen(&self, ks: &[usize]) -> Option<DVec2> {
        let (mut s, mut n) = (DVec2::ZERO, 0.0);
        for &k in ks.iter().filter(|&&k| self.conf[k] > 0.0) {
            s += self.uv[k];
            n += 1.0;
        }
        (n > 0.0).then(|| s / n)
    }

    /// The torso's ends: the mid-shoulder and the mid-hip (ideal pixels, the
    /// seen one of a pair alone), if a shoulder and a hip are seen.
    pub fn torso_ends(&self) -> Option<(DVec2, DVec2)> {
        let sh = self.mean_seen(&[coco::LEFT_SHOULDER, coco::RIGHT_SHOULDER])?;
        let hip = self.mean_seen(&[coco::LEFT_HIP, coco::RIGHT_HIP])?;
        Some((sh, hip))
    }

    /// The 2D torso length (`torso_ends`' distance, ideal pixels).
    pub fn torso_2d(&self) -> Option<f64> {
        self.torso_ends().map(|(sh, hip)| sh.distance(hip))
    }

    /// Mean linear scale of raw over ideal pixels at the seen keypoints (1
    /// without distortion): turns an ideal-pixel size into raw pixels.
    pub fn raw_scale(&self) -> f64 {
        let (mut sum, mut n) = (0.0, 0.0);
        for k in (0..NUM_KEYPOINTS).filter(|&k| self.conf[k] > 0.0) {
            sum += self.to_raw[k].determinant().abs().sqrt();
            n += 1.0;
        }
        if n > 0.0 {
            sum / n
        } else {
            1.0
        }
    }
}

/// Weights of one fit (validated config values, plus the kernel width).
#[derive(Debug, Clone, Copy)]
pub struct Weights {
    pub sigma_px: f64,
    pub w_limits: f64,
    pub w_accel: f64,
    /// The root depth's share of `w_accel` (`fit.accel_depth`).
    pub accel_depth: f64,
    /// Beyond this deviation of a limb's angle from its constant-velocity
    /// prediction (rad, this frame) the acceleration prior is Cauchy
    /// ([`ACCEL_ROBUST_RAD`] at the reference frame rate); None: quadratic.
    pub accel_robust_rad: Option<f64>,
    pub w_pose: f64,
    pub w_floor: f64,
    /// The learned prior's weight (`prior::Mixture::learned`); 0 = off.
    pub w_prior: f64,
    /// The posture `w_pose` pulls towards (`fit.posture`).
    pub posture: Posture,
}

/// The pose prior's stiffness of the trunk's forward lean: the pelvis's
/// pitch (TRUNK_PITCH_PRIOR) and the spine's flexion (SPINE_FLEX_PRIOR).
/// They were 3 and 2, as the pelvis's roll and the spine's side bend and
/// twist still are, set when our people only walked; real people lean
/// forward to bend, lift, strike, squat or sit, and facing the camera a
/// lean shows only as a shorter 2D torso, which a trunk held upright
/// explains by distance: the moves' squatter (true 6.2 m) was fitted at
/// 7.5-7.8 m while down. Measured on the tuning part (24 seeds, `cargo
/// bench --bench accuracy -- tune`) at 1, 0.75, 0.5, 0.35 and 0.25 of
/// those values: nearly every class gained down to 0.5 (bend 262 -> 204
/// mm, sitter 161 -> 140, kiosk 190 -> 171, its duplicates 49 -> 26);
/// below it the kiosk's duplicates fell further (8 at 0.35) while the
/// runners, turners, walkers and the street's duplicates lost. 0.5, the
/// least change that took most of the gain. (Halved for seated people
/// alone first: the drivers 95.1 -> 92.5 mm; at a quarter 97.5, at 0
/// 146, the car's occupants lost.)
const TRUNK_PITCH_PRIOR: f64 = 1.5;
const SPINE_FLEX_PRIOR: f64 = 1.0;

/// Relative stiffness of the pose prior per DOF: the trunk stays upright
/// (pelvis lean, spine, neck) more firmly than the limbs move freely.
fn pose_scale(d: usize) -> f64 {
    use dof::*;
    match d {
        PITCH => TRUNK_PITCH_PRIOR,
        ROLL => 3.0,
        SPINE => SPINE_FLEX_PRIOR,
        _ if (SPINE..SPINE + 3).contains(&d) => 2.0,
        _ if (NECK..NECK + 3).contains(&d) => 1.0,
        _ if d == L_SHOULDER + 2 || d == R_SHOULDER + 2 || d == L_HIP + 2 || d == R_HIP + 2 => {
            LIMB_TWIST_PRIOR
        }
        _ if (L_SHOULDER..L_HIP).contains(&d) => ARM_PRIOR,
        L_HIP | R_HIP => HIP_FLEX_PRIOR,
        _ if d >= L_HIP => LEG_PRIOR,
        _ => 0.0,
    }
}

/// The scale (rad) beyond which DOF `d`'s pose prior is robust, if it is.
fn robust_scale(d: usize) -> Option<f64> {
    match d {
        dof::L_KNEE | dof::R_KNEE => Some(KNEE_ROBUST_RAD),
        dof::PITCH | dof::SPINE => Some(TRUNK_ROBUST_RAD),
        _ => None,
    }
}

/// A prior term of stiffness `k` at deviation `r`: its energy and its IRLS
/// stiffness (the weight of `r` in the normal equations), quadratic without
/// a robust `scale`, Cauchy beyond it: k s^2 ln(1 + (r / s)^2), k / (1 +
/// (r / s)^2).
fn prior_cost(k: f64, r: f64, scale: Option<f64>) -> (f64, f64) {
    match scale {
        Some(s) => {
            let t = 1.0 + (r / s).powi(2);
            (k * s * s * t.ln(), k / t)
        }
        None => (k * r * r, k),
    }
}

fn accel_scale(d: usize) -> f64 {
    if d <= dof::TZ {
        ACCEL_TRANSLATION
    } else {
        ACCEL_ROTATION
    }
}

/// How far `v` lies outside DOF `d`'s limits (0 inside).
pub(crate) fn violation(d: usize, v: f64) -> f64 {
    let (lo, hi) = LIMITS[d];
    if v < lo {
        v - lo
    } else if v > hi {
        v - hi
    } else {
        0.0
    }
}

/// Everything the energy needs besides the parameters.
#[derive(Clone, Copy)]
pub struct Problem<'a> {
    pub skel: &'a Skeleton,
    pub cam: &'a Camera,
    pub obs: &'a Observation,
    pub q_pred: &'a [f64; NUM_DOFS],
    /// false for a new track: no acceleration term yet.
    pub use_accel: bool,
    pub w: Weights,
    /// The floor contact, when the floor is known.
    pub floor: Option<Ground>,
}

/// The floor a person stands on: the plane, their ankle height, and which
/// feet (left, right) may touch it this frame (the tracker clears both
/// while both are seen swinging).
#[derive(Clone, Copy, Debug)]
pub struct Ground {
    pub floor: Floor,
    pub ankle_height: f64,
    pub touch: [bool; 2],
    /// Which feet (left, right) are out of view: the floor term holds such
    /// a foot robustly (HIDDEN_FLOOR_M).
    pub hidden: [bool; 2],
}

impl Problem<'_> {
    /// The observed keypoints: index, confidence and the model's site.
    fn seen_sites<'p>(&'p self, pose: &'p Pose) -> impl Iterator<Item = (usize, f64, DVec3)> + 'p {
        (0..NUM_KEYPOINTS)
            .filter(|&k| self.obs.conf[k] > 0.0)
            .map(|k| (k, self.obs.conf[k], self.skel.site(pose, k)))
    }

    /// Energy of `q`, whose forward kinematics is `pose`.
    pub fn energy(&self, q: &[f64; NUM_DOFS], pose: &Pose) -> f64 {
        let inv_s2 = 1.0 / (self.w.sigma_px * self.w.sigma_px);
        let mut e = 0.0;
        for (k, c, p) in self.seen_sites(pose) {
            if p.z <= 1e-3 {
                e += c;
                continue;
            }
            let r2 = self.residual(k, self.cam.project(p)).length_squared();
            e += c * (1.0 - (-r2 * inv_s2).exp());
        }
        if let Some((r, k, _)) = self.floor_residual(pose) {
            e += self.floor_cost(r, k).0;
        }
        e + self.prior_energy(q) + self.learned_energy(q)
    }

    /// The learned prior's cost at `q`: its best component and the cost
    /// (times the weight); None while the prior is off.
    fn learned(&self, q: &[f64; NUM_DOFS]) -> Option<(usize, f64)> {
        (self.w.w_prior > 0.0).then(|| {
            let (k, e) = Mixture::learned().best(&prior::angles(q));
            (k, self.w.w_prior * e)
        })
    }

    fn learned_energy(&self, q: &[f64; NUM_DOFS]) -> f64 {
        self.learned(q).map_or(0.0, |(_, e)| e)
    }

    /// Keypoint `k`'s reprojection residual in raw pixels, from the model's
    /// ideal-pixel projection `uv`.
    fn residual(&self, k: usize, uv: DVec2) -> DVec2 {
        self.obs.to_raw[k] * (uv - self.obs.uv[k])
    }

    /// The hips' common-mode flexion: both hips' deviations from neutral
    /// summed, rad (its stiffness is HIP_COMMON_PRIOR's).
    fn hip_common(q: &[f64; NUM_DOFS], posture: Posture) -> f64 {
        let (l, r) = (dof::L_HIP, dof::R_HIP);
        q[l] + q[r] - posture.neutral(l) - posture.neutral(r)
    }

    /// The hips' common mode as a prior term: stiffness, deviation and
    /// robust scale, as `diagonal_terms` gives them.
    fn hip_common_term(&self, q: &[f64; NUM_DOFS]) -> (f64, f64, Option<f64>) {
        (
            self.w.w_pose * HIP_COMMON_PRIOR * HIP_COMMON_PRIOR,
            Self::hip_common(q, self.w.posture),
            Some(HIP_COMMON_ROBUST_RAD),
        )
    }

    fn prior_energy(&self, q: &[f64; NUM_DOFS]) -> f64 {
        let (k, x, scale) = self.hip_common_term(q);
        let mut e = prior_cost(k, x, scale).0;
        for d in 0..NUM_DOFS {
            for (k, r, scale) in self.diagonal_terms(q, d) {
                e += prior_cost(k, r, scale).0;
            }
        }
        e
    }

    /// The per-DOF prior terms of `q[d]` (limits, acceleration, pose): each
    /// one's stiffness `k`, deviation `r` and robust scale (`prior_cost`).
    fn diagonal_terms(&self, q: &[f64; NUM_DOFS], d: usize) -> [(f64, f64, Option<f64>); 3] {
        let w = &self.w;
        // Inactive inside the limits: no curvature either.
        let v = violation(d, q[d]);
        let limit = if v != 0.0 {
            (w.w_limits * LIMIT_SCALE * LIMIT_SCALE, v, None)
        } else {
            (0.0, 0.0, None)
        };
        let accel = if self.use_accel {
            let share = if d == dof::TZ { w.accel_depth } else { 1.0 };
            let limb = d >= dof::L_SHOULDER;
            (
                w.w_accel * share * accel_scale(d) * accel_scale(d),
                q[d] - self.q_pred[d],
                w.accel_robust_rad.filter(|_| limb),
            )
        } else {
            (0.0, 0.0, None)
        };
        let p = pose_scale(d);
        let pose = (
            w.w_pose * p * p,
            q[d] - w.posture.neutral(d),
            robust_scale(d),
        );
        [limit, accel, pose]
    }

    /// The standing ankle's height error (the lower of the feet that may
    /// touch the floor), that ankle and the floor's up vector; None without
    /// a floor or with both feet swinging (a run's or a jump's flight).
    fn floor_residual(&self, pose: &Pose) -> Option<(f64, usize, DVec3)> {
        let g = self.floor?;
        let feet = [coco::LEFT_ANKLE, coco::RIGHT_ANKLE];
        let (h, k) = (feet.into_iter().zip(g.touch))
            .filter(|(_, touch)| *touch)
            .map(|(k, _)| (g.floor.height_of(self.skel.site(pose, k)), k))
            .min_by(|a, b| a.0.total_cmp(&b.0))?;
        Some((h - g.ankle_height, k, g.floor.up))
    }

    /// The floor term's cost at foot `k`'s height error `r` (m) and its
    /// IRLS weight: quadratic, or Welsch with HIDDEN_FLOOR_M for a foot out
    /// of view (the same curvature at r = 0).
    fn floor_cost(&self, r: f64, k: usize) -> (f64, f64) {
        let scale = self.w.w_floor * FLOOR_SCALE * FLOOR_SCALE;
        let foot = usize::from(k != coco::LEFT_ANKLE);
        if self.floor.is_some_and(|g| g.hidden[foot]) {
            let t2 = HIDDEN_FLOOR_M * HIDDEN_FLOOR_M;
            let weight = (-r * r / t2).exp();
            (scale * t2 * (1.0 - weight), weight)
        } else {
            (scale * r * r, 1.0)
        }
    }

    /// Gauss-Newton normal equations at `q` (FK `pose`): `h` ~ Hessian / 2,
    /// `g` = gradient / 2 of the energy, so the step solves h * delta = -g.
    pub fn normal_equations(&self, q: &[f64; NUM_DOFS], pose: &Pose, h: &mut Mat, g: &mut Vector) {
        h.fill(0.0);
        g.fill(0.0);
        let inv_s2 = 1.0 / (self.w.sigma_px * self.w.sigma_px);
        let mut ju = [0.0; NUM_DOFS];
        let mut jv = [0.0; NUM_DOFS];
        let mut active = [0usize; NUM_DOFS];
        for (k, c, p) in self.seen_sites(pose) {
            if p.z <= 1e-3 {
                continue;
            }
            let (uv, [du, dv]) = self.cam.project_jacobian(p);
            let a = self.obs.to_raw[k];
            let r = self.residual(k, uv);
            let (du, dv) = (
                du * a.x_axis.x + dv * a.y_axis.x,
                du * a.x_axis.y + dv * a.y_axis.y,
            );
            let wgt = c * (-r.length_squared() * inv_s2).exp() * inv_s2;
            if wgt < 1e-12 {
                continue;
            }
            let mask = self.skel.dof_mask[self.skel.site_node[k]];
            let mut n = 0;
            for d in 0..NUM_DOFS {
                if mask & (1 << d) != 0 {
                    let dp = self.skel.site_derivative(pose, k, d);
                    ju[d] = du.dot(dp);
                    jv[d] = dv.dot(dp);
                    active[n] = d;
                    n += 1;
                }
            }
            for (i, &a) in active[..n].iter().enumerate() {
                g[a] += wgt * (ju[a] * r.x + jv[a] * r.y);
                for &b in &active[i..n] {
                    let v = wgt * (ju[a] * ju[b] + jv[a] * jv[b]);
                    h[(a, b)] += v;
                }
            }
        }
        // Mirror the upper triangle filled above.
        for a in 0..NUM_DOFS {
            for b in a + 1..NUM_DOFS {
                h[(b, a)] = h[(a, b)];
            }
        }
        if let Some((r, k, up)) = self.floor_residual(pose) {
            let mut j = [0.0; NUM_DOFS];
            let mask = self.skel.dof_mask[self.skel.site_node[k]];
            for d in 0..NUM_DOFS {
                if mask & (1 << d) != 0 {
                    j[d] = up.dot(self.skel.site_derivative(pose, k, d)) * FLOOR_SCALE;
                }
            }
            let (w, r) = (self.w.w_floor * self.floor_cost(r, k).1, r * FLOOR_SCALE);
            for a in 0..NUM_DOFS {
                if j[a] == 0.0 {
                    continue;
                }
                g[a] += w * j[a] * r;
                for b in 0..NUM_DOFS {
                    h[(a, b)] += w * j[a] * j[b];
                }
            }
        }
        for d in 0..NUM_DOFS {
            for (k, r, scale) in self.diagonal_terms(q, d) {
                let k = prior_cost(k, r, scale).1;
                h[(d, d)] += k;
                g[d] += k * r;
            }
        }
        // The learned prior, w (0.5 d' P d + c) at the best component:
        // gradient w P d, Hessian w P (halved, as everything here).
        if let Some((k, _)) = self.learned(q) {
            let mix = Mixture::learned();
            let p = mix.precision(k);
            let d = prior::angles(q) - mix.components[k].mean;
            let pd = p * d;
            let w = 0.5 * self.w.w_prior;
            for i in 0..prior::DIM {
                g[prior::FIRST + i] += w * pd[i];
                for j in 0..prior::DIM {
                    h[(prior::FIRST + i, prior::FIRST + j)] += w * p[(i, j)];
                }
            }
        }
        // The common mode has the Jacobian 1 on both hips.
        let (k, x, scale) = self.hip_common_term(q);
        let k = prior_cost(k, x, scale).1;
        for a in [dof::L_HIP, dof::R_HIP] {
            g[a] += k * x;
            for b in [dof::L_HIP, dof::R_HIP] {
                h[(a, b)] += k;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::BodyDims;

    #[test]
    fn hip_prior_keeps_the_common_mode_and_softens_the_stride() {
        let stiffness = |dl: f64, dr: f64| {
            let mut q = [0.0; NUM_DOFS];
            q[dof::L_HIP] = dl;
            q[dof::R_HIP] = dr;
            let diag = |d: usize| (pose_scale(d) * q[d]).powi(2);
            let common = HIP_COMMON_PRIOR * Problem::hip_common(&q, Posture::Standing);
            diag(dof::L_HIP) + diag(dof::R_HIP) + common.powi(2)
        };
        let old = 2.0 * LEG_PRIOR * LEG_PRIOR; // per unit of each mode, before
        assert!((stiffness(1.0, 1.0) - old).abs() < 1e-12);
        assert!((stiffness(1.0, -1.0) - old / 4.0).abs() < 1e-12);
    }

    #[test]
    fn gradient_matches_finite_differences_of_the_energy() {
        let skel = Skeleton::new(BodyDims::from_stature(1.7));
        let cam = Camera::pinhole(640, 480, 600.0, 600.0, 320.0, 240.0);
        let mut q = [0.0; NUM_DOFS];
        for (i, v) in q.iter_mut().enumerate() {
            *v = ((i * 13 % 9) as f64 - 4.0) * 0.1;
        }
        q[dof::TZ] = 4.0;
        q[dof::L_KNEE] = -0.1; // violates its limit
        q[dof::R_ELBOW] = -0.3; // away from the kink at its limit
        let mut pose = Pose::default();
        skel.forward(&q, &mut pose);
        let mut obs = Observation::default();
        for k in 0..NUM_KEYPOINTS {
            obs.uv[k] = cam.project(skel.site(&pose, k)) + DVec2::new(7.0 * (k as f64).sin(), 5.0);
            obs.conf[k] = 0.5 + 0.02 * k as f64;
            // A lens Jacobian that scales and shears, as near a wide-angle edge.
            let t = k as f64 * 0.1;
            obs.to_raw[k] = DMat2::from_cols(
                DVec2::new(0.6 + 0.02 * t, 0.1 * t),
                DVec2::new(-0.05 * t, 0.8),
            );
        }
        let q_pred = q.map(|v| v + 0.03);
        let p = Problem {
            skel: &skel,
            cam: &cam,
            obs: &obs,
            q_pred: &q_pred,
            use_accel: true,
            w: Weights {
                sigma_px: 20.0,
                w_limits: 0.1,
                w_accel: 0.05,
                accel_depth: 0.5,
                accel_robust_rad: Some(0.1),
                w_pose: 0.01,
                w_floor: 0.3,
                w_prior: 0.05,
                // The seated neutral moves the hips' common mode too.
                posture: Posture::Seated,
            },
            floor: Some(Ground {
                floor: Floor::from_mounting(1.5, 10.0, 0.0),
                ankle_height: 0.07,
                touch: [true; 2],
                hidden: [false; 2],
            }),
        };
        // `p` with its floor contact changed by `f`.
        fn ground<'a>(p: &Problem<'a>, f: impl FnOnce(&mut Ground)) -> Problem<'a> {
            let mut out = *p;
            if let Some(g) = out.floor.as_mut() {
                f(g);
            }
            out
        }
        // Feet in view (a quadratic floor term) and hidden (Welsch, the
        // foot 6 cm off the floor where the kernel bends).
        let hidden = ground(&p, |g| {
            g.hidden = [true; 2];
            g.ankle_height -= 0.06;
        });
        for p in [&p, &hidden] {
            let (mut h, mut g) = (Mat::zeros(), Vector::zeros());
            p.normal_equations(&q, &pose, &mut h, &mut g);
            let mut tmp = Pose::default();
            let step = 1e-6;
            for d in 0..NUM_DOFS {
                let (mut a, mut b) = (q, q);
                a[d] += step;
                b[d] -= step;
                skel.forward(&a, &mut tmp);
                let ea = p.energy(&a, &tmp);
                skel.forward(&b, &mut tmp);
                let eb = p.energy(&b, &tmp);
                let fd = (ea - eb) / (2.0 * step) / 2.0;
                assert!(
                    (fd - g[d]).abs() < 1e-5 * (1.0 + fd.abs()),
                    "dof {d}: fd {fd} vs {}",
                    g[d]
                );
            }
            // h is symmetric positive semi-definite.
            assert!((h - h.transpose()).abs().max() < 1e-12);
            assert!(h.symmetric_eigenvalues().min() > -1e-9);
        }
        // A hidden foot's floor term is a seen one's near the floor and
        // lets a foot far from it go; a seen foot beside it keeps its own.
        let (r, k, _) = hidden.floor_residual(&pose).unwrap();
        assert!(
            r.abs() > 0.02 && r.abs() < HIDDEN_FLOOR_M,
            "{r}: the check above covers the kernel"
        );
        let ((seen, _), (near, w)) = (p.floor_cost(0.01, k), hidden.floor_cost(0.01, k));
        assert!(
            (near / seen - 1.0).abs() < 0.01 && w > 0.99,
            "{near} {seen} {w}"
        );
        let ((seen, _), (far, w)) = (p.floor_cost(0.5, k), hidden.floor_cost(0.5, k));
        assert!(far < 0.05 * seen && w < 1e-10, "{far} {seen} {w}");
        let one = ground(&p, |g| g.hidden = [true, false]);
        let (l, r) = (coco::LEFT_ANKLE, coco::RIGHT_ANKLE);
        assert!(one.floor_cost(0.5, l).1 < 1e-10 && one.floor_cost(0.5, r).1 == 1.0);
        // The floor holds the lower foot that may touch it; none in flight.
        let floor = |touch: [bool; 2]| ground(&p, |g| g.touch = touch);
        let (_, low, _) = p.floor_residual(&pose).unwrap();
        let other = if low == l { r } else { l };
        let touch = |k: usize| [k == l, k == r];
        assert_eq!(floor(touch(other)).floor_residual(&pose).unwrap().1, other);
        assert_eq!(floor(touch(low)).floor_residual(&pose).unwrap().1, low);
        let flight = floor([false; 2]);
        assert!(flight.floor_residual(&pose).is_none());
        assert!(flight.energy(&q, &pose) < p.energy(&q, &pose));
    }
}
