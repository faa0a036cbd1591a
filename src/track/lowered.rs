//! Legs the image does not show: whether the pose prior holds a track
//! crouched though the detection gives no verdict (`Posture::shown_by`
//! needs both hips and both knees). A person whose knees or hips are
//! unseen (behind someone nearer, a desk, a counter) and whose last fit
//! held the hips low above the floor is crouching or sitting; the prior
//! holds them crouched (`Posture::Crouched`: seated legs, the trunk
//! forward) until the fitted hips rise again.
//!
//! Design: seen from the front, a knee bending moves the ankle and the
//! knee along the line of sight, so the image's terms change with the
//! square of the bend and the fit from straight legs has no gradient
//! towards it. With the legs unseen nothing else tells: the moves'
//! squatter behind the sitter (head and shoulders seen, hips and knees
//! mostly hidden) was fitted straight-legged through the floor, the
//! model 0.4-0.7 m too deep, for the whole of each squat (legs 0.5-0.6 m
//! off). The fitted hips' height above the floor is the cue the fit does
//! give: the shoulders go down and the straight model's hips with them.
//! Only the prior's posture changes: the track's own `posture` (which
//! the sizing, the height's samples and the image's verdict read) is
//! left as it is, and a hidden dancer in a plié fitted too deep keeps
//! being tracked (held seated as a whole, kiosk tuning seed 65 took an ID
//! switch). The seated neutral's upright trunk is wrong for a squat (the
//! squatter's head 0.4-0.6 m off in the frames held seated) and with it
//! kiosk seed 65's dancer was lost for 19 frames; with the trunk forward
//! (`Posture::Crouched`) the dancer is kept (count 0.942 -> 0.994) and
//! the squatter's MPJPE falls 33 mm more (moves 1-24: 178.5 -> 145.9).

use super::*;
use crate::camera::Floor;

/// Fitted hips under this share of the skeleton's hip height above the
/// floor are a crouch or a seat. Chosen on the tuning part (kiosk 1-96,
/// moves 1-24, street 1-48; before -> 0.6 / 0.7 / 0.75 / 0.8): crouch
/// MPJPE 210.1 -> 178.8 / 176.2 / 175.1 / 172.8 mm, benders 131.6 ->
/// 131.2 / 130.1 / 127.4 / 124.7, dancers 183.1 -> 183.1 / 183.2 / 185.1
/// / 185.9 (hidden dancers fitted too deep were held low; measured with
/// the seated neutral, before `Posture::Crouched`).
const LOW_HIPS: f64 = 0.7;
/// Fitted hips above this share of the hip height stand again.
const RISEN_HIPS: f64 = 0.85;
/// Fits a track has had before its hips can lower its legs: a new
/// track's first fits may stand anywhere in depth (moves tuning seed 6,
/// exact keypoints: the squatter born 7.5-8.8 m deep, true 5.9, had the
/// hips under the floor, was held low and lost for 90 frames). Measured
/// at 0, 3, 5, 10, 15, 20 and 30: at 5 and 15 every count of the moves'
/// tuning seeds 1-24 as before with exact keypoints; crouch MPJPE (noisy)
/// 176.2 at 0, 178.5 at 5, 180.8 at 15.
const SETTLED_FITS: u32 = 5;

/// The last fit's hip height above `floor` over `t`'s standing hip height.
fn hips_share(floor: &Floor, t: &Track) -> f64 {
    floor.height_of(coco::mid_hip(&t.sites)) / t.skel.dims.hip_height
}

/// The posture the pose prior holds `t`'s legs to, seen as `obs` under
/// `mode`: crouched while `t.hips_low` (set when a standing track's last fit,
/// after SETTLED_FITS, held the hips under LOW_HIPS with no verdict from
/// the image, cleared above RISEN_HIPS or by the image's verdict), else
/// `t.posture`.
pub(super) fn prior_posture(
    mode: PostureMode,
    floor: Option<&Floor>,
    t: &mut Track,
    obs: &Observation,
) -> Posture {
    if Posture::shown_by(obs).is_some() {
        t.hips_low = false;
    } else if let (PostureMode::Auto, Some(floor)) = (mode, floor) {
        let share = hips_share(floor, t);
        if share < LOW_HIPS && t.posture == Posture::Standing && t.fitted >= SETTLED_FITS {
            t.hips_low = true;
        } else if share > RISEN_HIPS {
            t.hips_low = false;
        }
    }
    if t.hips_low {
        Posture::Crouched
    } else {
        t.posture
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{run, scored};
    use super::*;
    use crate::body::skeleton::dof;
    use crate::sim::{Part, Scenario};

    /// `t`'s last fit with both hips at `share` of its hip height above
    /// `floor`, below the camera's horizon.
    fn hips_at(t: &mut Track, floor: &Floor, share: f64) {
        let h = share * t.skel.dims.hip_height;
        for (k, x) in [(coco::LEFT_HIP, -0.02), (coco::RIGHT_HIP, 0.02)] {
            let ray = DVec3::new(x, 0.2, 1.0);
            t.sites[k] = floor.intersect(ray, h).expect("below the horizon");
        }
    }

    #[test]
    fn unseen_legs_under_low_hips_are_held_crouched_until_the_hips_rise() {
        let camera =
            "[camera]\nwidth = 640\nheight = 480\nfx = 600.0\nfy = 600.0\ncx = 320.0\ncy = 240.0\n";
        let tracker = Tracker::new(&Config::from_toml(camera, "camera").unwrap());
        let mut t = tracker.tracks[0].clone();
        let floor = Floor::from_mounting(1.6, 10.0, 0.0);
        let legless = Observation::default();
        let cam = Camera::pinhole(640, 480, 600.0, 600.0, 320.0, 240.0);
        let mut q = Posture::Standing.pose();
        q[dof::TZ] = 4.0;
        let whole = Observation::perfect(&t.skel, &cam, &q, 0.8);
        assert_eq!(Posture::shown_by(&whole), Some(Posture::Standing));
        let auto = PostureMode::Auto;
        // A new track's low hips say nothing yet.
        hips_at(&mut t, &floor, 0.6);
        let fresh = prior_posture(auto, Some(&floor), &mut t, &legless);
        assert_eq!(fresh, Posture::Standing);
        t.fitted = SETTLED_FITS;
        let at = floor;
        let mut prior = |share: f64, mode, floor: Option<&Floor>, obs: &Observation| {
            hips_at(&mut t, &at, share);
            (prior_posture(mode, floor, &mut t, obs), t.posture)
        };
        let (stand, low) = (Posture::Standing, Posture::Crouched);
        // Standing hips; low ones held crouched (the track's own posture
        // kept), and on while between the two bars.
        assert_eq!(prior(1.0, auto, Some(&floor), &legless), (stand, stand));
        assert_eq!(prior(0.6, auto, Some(&floor), &legless), (low, stand));
        assert_eq!(prior(0.8, auto, Some(&floor), &legless), (low, stand));
        // Risen: standing again, and 0.8 is not low.
        assert_eq!(prior(0.9, auto, Some(&floor), &legless).0, stand);
        assert_eq!(prior(0.8, auto, Some(&floor), &legless).0, stand);
        // The image's verdict (legs seen standing) clears it.
        assert_eq!(prior(0.6, auto, Some(&floor), &legless).0, low);
        assert_eq!(prior(0.6, auto, Some(&floor), &whole).0, stand);
        assert_eq!(prior(0.6, auto, Some(&floor), &legless).0, low);
        // A fixed posture, or no floor: never (risen first, to clear it).
        let fixed = PostureMode::Always(stand);
        assert_eq!(prior(1.0, auto, Some(&floor), &legless).0, stand);
        assert_eq!(prior(0.6, fixed, Some(&floor), &legless).0, stand);
        assert_eq!(prior(0.6, auto, None, &legless).0, stand);
    }

    /// Moves seeds 4 and 12 (tuning part): the squatter behind the sitter,
    /// hips and knees mostly hidden, was fitted straight-legged through
    /// the floor for each squat (crouch MPJPE 220.1 and 233.2 mm); held
    /// crouched by their low hips 140.1 and 131.0 (seated with the trunk
    /// upright 178.5 and 169.4).
    #[test]
    fn a_squatter_whose_legs_are_hidden_is_fitted_crouching() {
        for seed in [4, 12] {
            let (r, stats) = run(Scenario::Moves(Part::Tune), seed, "");
            assert!(stats.lowered > 0, "seed {seed}: {stats:?}");
            let squat = scored(&r, "crouch");
            assert!(squat.mpjpe_mm < 160.0, "seed {seed}: {r}");
            assert_eq!((r.id_switches, r.duplicates), (0, 0), "seed {seed}: {r}");
        }
    }
}
