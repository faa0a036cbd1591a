//! The neutral postures the pose prior pulls towards: a person standing
//! (the street, a kiosk), seated (a car, a desk) or crouched behind
//! something (`track::lowered`), and which one a person is held to
//! (`fit.posture`: one for everyone, or each person's own from their legs
//! in the image). The prior weighs every DOF towards its
//! posture's angle (`energy`), a new track's limbs are fitted again from
//! it (`track::starts`), and a new track's first fit starts from it
//! (`track::init`).
//!
//! Design: a seated person's unseen legs and their reaching arms are where
//! the standing posture is most wrong. The car's occupants are seen from the
//! chest up: their legs, posed by the prior alone, stood straight under the
//! seat (knees and ankles 0.34-0.44 m off), and the arms, pulled towards
//! hanging while they reach forward, were met by a model placed 8-10 % of
//! depth too far. The seated angles are the middle of the comfortable
//! driving postures ergonomics reports (Porter and Gyi 1998, Park et al.
//! 2000: trunk-thigh 90-115 degrees, knee 99-138, elbow 86-164, shoulder
//! flexion 19-75), not fitted to our scenes.
//!
//! Seen legs do not free a sitter from the standing posture either: a
//! sitter facing the camera was fitted with the thighs at most 39 degrees
//! forward (true about 86): a knee's residual past the robust kernel's
//! width costs less than the prior's pull. So `auto` (the
//! default) holds a person seated while the image shows both knees about
//! level with the hips, a cue from the detection, not from the fit the
//! prior biases.

use super::energy::Observation;
use crate::body::skeleton::dof;
use crate::body::NUM_DOFS;
use crate::coco;

/// Neutral shoulder abduction: relaxed arms hang about 9 degrees away from
/// the body. (Chosen from anatomy, not tuned: 0.3 scored better on the
/// benchmark's gesturing people, which would be fitting our own scenes.)
const ABD: f64 = 0.15;
const ABD_L: usize = dof::L_SHOULDER + 1;
const ABD_R: usize = dof::R_SHOULDER + 1;

/// Seated: shoulders flexed 40 degrees (the arms forward, to a wheel, a
/// desk or the lap).
const SEATED_SHOULDER: f64 = -0.70;
/// Seated: elbows flexed 55 degrees (125 between the arm and forearm).
const SEATED_ELBOW: f64 = -0.96;
/// Seated: thighs 78 degrees forward of the trunk (trunk-thigh 102).
const SEATED_HIP: f64 = -1.36;
/// Seated: knees flexed 62 degrees (118 between the thigh and shank).
const SEATED_KNEE: f64 = 1.08;
/// Crouched: the trunk 0.6 rad (34 degrees) forward, split between the
/// pelvis's pitch and the spine's flexion about as `track_a_lean`'s leans
/// are (0.6 : 0.4); a squat's trunk leans 30-45 degrees forward. Measured
/// on the tuning part at 0.35, 0.6 and 0.85 rad (moves 1-24, the squatter
/// 178.5 -> 154.1 / 145.9 / 150.2 mm).
const CROUCHED_PITCH: f64 = 0.35;
const CROUCHED_SPINE: f64 = 0.25;

/// Which posture the pose prior holds a person to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Posture {
    /// Upright, arms hanging slightly forward, legs straight.
    #[default]
    Standing,
    /// On a seat: thighs forward, knees bent, arms forward, elbows bent;
    /// the trunk as standing (a seat back's recline of 10-25 degrees is
    /// not the prior's to guess).
    Seated,
    /// Low behind something, legs unseen (`track::lowered`): the seated
    /// legs and arms, the trunk leaning forward as in a squat.
    Crouched,
}

/// `fit.posture`: one posture for everyone, or each person's own from
/// their legs in the image (`Posture::shown_by`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PostureMode {
    /// Standing, seated while the detection shows a seat (`shown_by`);
    /// the last verdict holds while the legs are not seen.
    #[default]
    Auto,
    Always(Posture),
}

/// A knee this share of the 2D torso (shoulders' to hips' midpoint) or
/// less below its hip in the image shows a seat: a standing person's lies
/// about 0.8 below, a seated one's about level with it (thighs forward,
/// towards the camera or across the image). Measured on the bench's tuning
/// part at 0.35, 0.45 and 0.55.
const SEAT_KNEE_DROP: f64 = 0.45;
/// A knee more than this share of the 2D torso above its hip is a leg
/// thrown up (a kick, a leap, a cartwheel), not a seat.
const SEAT_KNEE_RISE: f64 = 0.25;

impl PostureMode {
    /// The `fit.posture` names, in the order the config lists them.
    pub const NAMES: [&'static str; 3] = ["auto", "standing", "seated"];

    /// The mode named `name` (`NAMES`), or None.
    pub fn from_name(name: &str) -> Option<PostureMode> {
        match name {
            "auto" => Some(PostureMode::Auto),
            "standing" => Some(PostureMode::Always(Posture::Standing)),
            "seated" => Some(PostureMode::Always(Posture::Seated)),
            _ => None,
        }
    }

    /// The posture for a person seen as `obs` whose fit last used `last`.
    pub fn posture(self, obs: &Observation, last: Posture) -> Posture {
        match self {
            PostureMode::Auto => Posture::shown_by(obs).unwrap_or(last),
            PostureMode::Always(p) => p,
        }
    }
}

impl Posture {
    /// What `obs` shows, or None without both shoulders, hips and knees:
    /// seated when each knee lies between SEAT_KNEE_RISE above its hip and
    /// SEAT_KNEE_DROP below it, in 2D torso lengths along the image's
    /// vertical (a bow or a bend, trunk forward and legs straight, keeps
    /// its knees well below the hips; both knees, so a kick is no seat).
    pub fn shown_by(obs: &Observation) -> Option<Posture> {
        use coco::*;
        let needed = [
            LEFT_SHOULDER,
            RIGHT_SHOULDER,
            LEFT_HIP,
            RIGHT_HIP,
            LEFT_KNEE,
            RIGHT_KNEE,
        ];
        if needed.iter().any(|&k| obs.conf[k] <= 0.0) {
            return None;
        }
        let uv = &obs.uv;
        let torso = obs.torso_2d()?.max(1.0);
        let seat = [(LEFT_HIP, LEFT_KNEE), (RIGHT_HIP, RIGHT_KNEE)]
            .iter()
            .map(|&(h, k)| (uv[k].y - uv[h].y) / torso)
            .all(|drop| (-SEAT_KNEE_RISE..SEAT_KNEE_DROP).contains(&drop));
        Some(if seat {
            Posture::Seated
        } else {
            Posture::Standing
        })
    }

    /// The neutral angle of DOF `d` (the root's translation and turn: 0).
    pub fn neutral(self, d: usize) -> f64 {
        let seated = self != Posture::Standing;
        match d {
            dof::PITCH if self == Posture::Crouched => CROUCHED_PITCH,
            dof::SPINE if self == Posture::Crouched => CROUCHED_SPINE,
            dof::L_ELBOW | dof::R_ELBOW if seated => SEATED_ELBOW,
            dof::L_ELBOW | dof::R_ELBOW => -0.5,
            dof::L_SHOULDER | dof::R_SHOULDER if seated => SEATED_SHOULDER,
            dof::L_SHOULDER | dof::R_SHOULDER => -0.2,
            ABD_L => -ABD,
            ABD_R => ABD,
            dof::L_HIP | dof::R_HIP if seated => SEATED_HIP,
            dof::L_KNEE | dof::R_KNEE if seated => SEATED_KNEE,
            dof::L_KNEE | dof::R_KNEE => 0.1,
            _ => 0.0,
        }
    }

    /// The whole neutral posture (`neutral` per DOF), root at the origin.
    pub fn pose(self) -> [f64; NUM_DOFS] {
        std::array::from_fn(|d| self.neutral(d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::skeleton::LIMITS;
    use crate::body::{BodyDims, Pose, Skeleton};
    use crate::coco;
    use crate::fit::energy::ACCEL_ROBUST_RAD;

    #[test]
    fn names_round_trip_and_unknown_names_are_none() {
        let modes = [
            PostureMode::Auto,
            PostureMode::Always(Posture::Standing),
            PostureMode::Always(Posture::Seated),
        ];
        for (name, mode) in PostureMode::NAMES.iter().zip(modes) {
            assert_eq!(PostureMode::from_name(name), Some(mode));
        }
        assert_eq!(PostureMode::from_name("sitting"), None);
        assert_eq!(PostureMode::default(), PostureMode::Auto);
    }

    /// A 1.7 m person 3 m before a pinhole camera at `q`'s pose (root
    /// translation set here), keypoints `hidden` unseen.
    fn seen(q: [f64; NUM_DOFS], hidden: &[usize]) -> Observation {
        use crate::camera::Camera;
        let skel = Skeleton::new(BodyDims::from_stature(1.7));
        let cam = Camera::pinhole(640, 480, 600.0, 600.0, 320.0, 240.0);
        let mut q = q;
        q[dof::TZ] = 3.0;
        let mut obs = Observation::perfect(&skel, &cam, &q, 0.8);
        hidden.iter().for_each(|&k| obs.conf[k] = 0.0);
        obs
    }

    #[test]
    fn the_legs_in_the_image_tell_a_seat() {
        let (stand, sit) = (Posture::Standing, Posture::Seated);
        // Facing the camera, thighs towards it; turned side-on, across
        // the image: both seated.
        assert_eq!(Posture::shown_by(&seen(sit.pose(), &[])), Some(sit));
        let mut side = sit.pose();
        side[dof::YAW] = 1.5;
        assert_eq!(Posture::shown_by(&seen(side, &[])), Some(sit));
        // Standing, facing or side-on; bent forward with straight legs.
        assert_eq!(Posture::shown_by(&seen(stand.pose(), &[])), Some(stand));
        let mut side = stand.pose();
        side[dof::YAW] = 1.5;
        assert_eq!(Posture::shown_by(&seen(side, &[])), Some(stand));
        let mut bow = stand.pose();
        (bow[dof::PITCH], bow[dof::SPINE]) = (0.6, 0.9);
        (bow[dof::L_HIP], bow[dof::R_HIP]) = (-0.6, -0.6);
        assert_eq!(Posture::shown_by(&seen(bow, &[])), Some(stand));
        // One knee up (a kick) is no seat; both thrown above the hips
        // neither.
        let mut kick = stand.pose();
        (kick[dof::L_HIP], kick[dof::L_KNEE]) = (-1.5, 1.2);
        assert_eq!(Posture::shown_by(&seen(kick, &[])), Some(stand));
        let mut tuck = sit.pose();
        (tuck[dof::L_HIP], tuck[dof::R_HIP]) = (-2.2, -2.2);
        (tuck[dof::PITCH], tuck[dof::SPINE]) = (-0.6, -0.4);
        assert_eq!(Posture::shown_by(&seen(tuck, &[])), Some(stand));
        // A knee unseen: no verdict, and `auto` keeps the last one.
        let legless = seen(sit.pose(), &[coco::LEFT_KNEE]);
        assert_eq!(Posture::shown_by(&legless), None);
        assert_eq!(PostureMode::Auto.posture(&legless, sit), sit);
        assert_eq!(PostureMode::Auto.posture(&legless, stand), stand);
        let fixed = PostureMode::Always(stand);
        assert_eq!(fixed.posture(&seen(sit.pose(), &[]), sit), stand);
    }

    /// Frames of tracking a still person facing the camera 5 m away in
    /// `posture`'s neutral, their trunk leaning forward by `lean` rad
    /// (pelvis and spine; seen only as a shorter torso), feet and wrists
    /// unseen, from an upright start at the true depth, each frame fitted
    /// from the last at `posture`: the fitted lean and depth.
    fn track_a_lean(posture: Posture, lean: f64) -> (f64, f64) {
        use crate::camera::Camera;
        use crate::config::FitConfig;
        use crate::fit::{fit, Problem, Schedule, Solver, Weights, Workspace};
        let skel = Skeleton::new(BodyDims::from_stature(1.7));
        let cam = Camera::pinhole(640, 480, 600.0, 600.0, 320.0, 240.0);
        let mut truth = posture.pose();
        (truth[dof::PITCH], truth[dof::SPINE]) = (0.6 * lean, 0.4 * lean);
        truth[dof::TZ] = 5.0;
        let mut obs = Observation::perfect(&skel, &cam, &truth, 0.8);
        let hidden = [
            coco::LEFT_ANKLE,
            coco::RIGHT_ANKLE,
            coco::LEFT_WRIST,
            coco::RIGHT_WRIST,
        ];
        hidden.iter().for_each(|&k| obs.conf[k] = 0.0);
        let f = FitConfig::default();
        let w = Weights {
            sigma_px: 10.0,
            w_limits: f.w_limits,
            w_accel: f.w_accel,
            accel_depth: f.accel_depth,
            accel_robust_rad: Some(ACCEL_ROBUST_RAD),
            w_pose: f.w_pose,
            w_floor: f.w_floor,
            w_prior: 0.0,
            posture,
        };
        let mut q = truth;
        (q[dof::PITCH], q[dof::SPINE]) = (0.0, 0.0);
        let mut ws = Workspace::default();
        for _ in 0..30 {
            let q_pred = q;
            let prob = Problem {
                skel: &skel,
                cam: &cam,
                obs: &obs,
                q_pred: &q_pred,
                use_accel: true,
                w,
                floor: None,
            };
            let schedule = Schedule {
                iterations: f.iterations,
                anneal: f.anneal,
            };
            fit(&prob, &mut q, schedule, Solver::GaussNewton, &mut ws);
        }
        (q[dof::PITCH] + q[dof::SPINE], q[dof::TZ])
    }

    #[test]
    fn a_trunk_leaning_towards_the_camera_keeps_its_depth() {
        // A squatter (the seated legs) and a bow (straight legs), each
        // 0.75 rad forward: 0.65 and 0.55 rad fitted, at 5.10 and 5.51 m.
        // With the trunk's prior as firm as before (energy's
        // TRUNK_PITCH_PRIOR 3, SPINE_FLEX_PRIOR 2) the trunks stayed
        // upright (0.16, 0.13 rad) and the people went to 5.28 and 6.05 m.
        let (lean, z) = track_a_lean(Posture::Seated, 0.75);
        assert!(
            lean > 0.5 && (z - 5.0).abs() < 0.15,
            "squat: lean {lean} z {z}"
        );
        let (lean, z) = track_a_lean(Posture::Standing, 0.75);
        assert!(
            lean > 0.4 && (5.0..5.75).contains(&z),
            "bow: lean {lean} z {z}"
        );
    }

    #[test]
    fn every_posture_lies_within_the_joint_limits() {
        for p in [Posture::Standing, Posture::Seated, Posture::Crouched] {
            for (d, (lo, hi)) in LIMITS.iter().enumerate() {
                let v = p.neutral(d);
                assert!(
                    (*lo..=*hi).contains(&v),
                    "{p:?} DOF {d}: {v} outside [{lo}, {hi}]"
                );
            }
        }
    }

    #[test]
    fn seated_knees_come_forward_and_down_and_wrists_forward() {
        // Model frame: y down, the body facing -z (towards a camera ahead).
        let skel = Skeleton::new(BodyDims::from_stature(1.7));
        let site = |p: Posture, k: usize| {
            let mut pose = Pose::default();
            skel.forward(&p.pose(), &mut pose);
            skel.site(&pose, k)
        };
        let (stand, sit) = (Posture::Standing, Posture::Seated);
        let hip = site(sit, coco::LEFT_HIP);
        let knee = site(sit, coco::LEFT_KNEE);
        let ankle = site(sit, coco::LEFT_ANKLE);
        let thigh = skel.dims.thigh;
        // The thigh reaches forward, nearly level (78 degrees from down).
        assert!(hip.z - knee.z > 0.9 * thigh, "knee {knee} hip {hip}");
        assert!(
            (knee.y - hip.y).abs() < 0.3 * thigh,
            "knee {knee} hip {hip}"
        );
        // The shank hangs down from the knee (16 degrees forward of down).
        assert!(
            ankle.y - knee.y > 0.9 * skel.dims.shank,
            "ankle {ankle} knee {knee}"
        );
        // Standing, the knee is below the hip, straight.
        let k0 = site(stand, coco::LEFT_KNEE);
        assert!(k0.y - hip.y > 0.9 * thigh, "standing knee {k0}");
        // Seated, the wrists are held further forward than standing.
        let w = |p| site(p, coco::LEFT_WRIST).z;
        assert!(
            w(stand) - w(sit) > 0.15,
            "wrist z {} vs {}",
            w(sit),
            w(stand)
        );
    }
}
