//! The neutral postures the pose prior pulls towards (`fit.posture`): a
//! person standing (the street, a kiosk) or seated (a car, a desk). The
//! prior weighs every DOF towards its posture's angle (`energy`), a new
//! track's limbs are fitted again from it (`track::starts`), and a new
//! track's first fit starts from it (`track::init`).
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

use crate::body::skeleton::dof;
use crate::body::NUM_DOFS;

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

/// Which posture the pose prior holds people to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Posture {
    /// Upright, arms hanging slightly forward, legs straight.
    #[default]
    Standing,
    /// On a seat: thighs forward, knees bent, arms forward, elbows bent;
    /// the trunk as standing (a seat back's recline of 10-25 degrees is
    /// not the prior's to guess).
    Seated,
}

impl Posture {
    /// The `fit.posture` names, in the order the config lists them.
    pub const NAMES: [&'static str; 2] = ["standing", "seated"];

    /// The posture named `name` (`NAMES`), or None.
    pub fn from_name(name: &str) -> Option<Posture> {
        match name {
            "standing" => Some(Posture::Standing),
            "seated" => Some(Posture::Seated),
            _ => None,
        }
    }

    /// The neutral angle of DOF `d` (the root's translation and turn: 0).
    pub fn neutral(self, d: usize) -> f64 {
        let seated = self == Posture::Seated;
        match d {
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

    #[test]
    fn names_round_trip_and_unknown_names_are_none() {
        for name in Posture::NAMES {
            let p = Posture::from_name(name).expect("a listed name");
            assert_eq!(Posture::NAMES[p as usize], name);
        }
        assert_eq!(Posture::from_name("sitting"), None);
        assert_eq!(Posture::default(), Posture::Standing);
    }

    #[test]
    fn both_postures_lie_within_the_joint_limits() {
        for p in [Posture::Standing, Posture::Seated] {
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
