//! Legs the image does not show: whether the pose prior holds a track
//! crouched though the detection gives no verdict (`Posture::shown_by`
//! needs both hips and both knees). A person whose knees or hips are
//! unseen (behind someone nearer, a desk, a counter) and whose last fit
//! held the hips low above the floor is crouching or sitting; the prior
//! holds them crouched (`Posture::Crouched`: seated legs, the trunk
//! forward) behind someone nearer, seated behind furniture, until the
//! fitted hips rise again.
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
//!
//! A tall person seated behind a desk fools the hips' height: with the
//! stature unmeasured (no foot seen) the skeleton has the prior's, and a
//! tall seated upper body is a standing prior-sized one's nearer, its hips
//! high enough to stand (the office scenes' desk workers of 1.79-1.88 m
//! were fitted standing 0.44-0.54 m too near). The second cue is the
//! image's own: with the hips seen and the legs not, the stature an
//! upright stance gives the hips and eyes (`stature::upper_height_sample`,
//! the one people cut off by the image's edge are measured by) comes out
//! short for a seated person (for office seed 1's 1.87 m sitter the
//! geometry gives about 1.5 m); a stature more than SHORT_SDS population
//! spreads under the prior's mean says the stance is not upright. Lowered
//! so, the track is held seated (the upright trunk of someone at a desk):
//! its hips are seen, which a squat behind someone seldom shows; held
//! crouched instead, the office's desk workers erred 169.6 mm, seated
//! 132.3 (tuning 1-24; desk-up 164.5 -> 155.5, the squatter 145.0 ->
//! 146.5). A squatter who does show the hips is held seated so too, until
//! the fit sinks the hips under a seat's height (DEEP_HIPS): then crouched.
//!
//! Who hides the legs tells the two apart where the hips are unseen too.
//! Behind someone nearer (the tracker's `overlapped_now`: the moves'
//! squatter behind the sitter, the kiosk's dancers) low hips are a
//! crouch; with no one tracked before them the legs are behind something
//! else, furniture, and low hips are a seat (a desk, a table). Held
//! crouched whoever hid them, the office's sitters whose hips the desk
//! hides erred 132.3 mm (desk, tuning 1-24; desk-up 155.5), held seated
//! when no one overlaps them 112.4 (desk-up 143.6); the squatter, the
//! kiosk's and the street's figures within 0.5 mm.
//!
//! The same stance measures people who stand behind furniture: their feet
//! never seen, the skeleton kept the prior's stature, and a tall person
//! at a high desk, seated with the hips hidden, was fitted as a standing
//! prior-sized one nearer (office seed 13: desk-up 159.0 mm). Once they
//! stand with the hips seen, the upright stance's stature is a sample for
//! the track's height (`upright_sample`), kept only if not short
//! (SAMPLE_SDS): seed 13's 95.4 mm.

use super::*;
use crate::body::anthropometry::ADULT_STATURE_SD_M;
use crate::camera::Floor;
use glam::DVec3;

/// Fitted hips under this share of the skeleton's hip height above the
/// floor are a crouch or a seat. Chosen on the tuning part (kiosk 1-96,
/// moves 1-24, street 1-48; before -> 0.6 / 0.7 / 0.75 / 0.8): crouch
/// MPJPE 210.1 -> 178.8 / 176.2 / 175.1 / 172.8 mm, benders 131.6 ->
/// 131.2 / 130.1 / 127.4 / 124.7, dancers 183.1 -> 183.1 / 183.2 / 185.1
/// / 185.9 (hidden dancers fitted too deep were held low; measured with
/// the seated neutral, before `Posture::Crouched`).
const LOW_HIPS: f64 = 0.7;
/// Fitted hips under this share of the hip height, held seated, are a
/// squat's: a seat holds the hip joints at about the knees' height (0.54
/// of the hip height in the tables; the office's sitters were fitted at
/// 0.52-0.8 once settled), a squat sinks them below the knees. The moves'
/// squatter showing the hips behind the sitter (tuning seeds 3 and 8)
/// stood short and was held seated, the upright trunk wrong for a squat;
/// fitted so, its hips sank to 0.14-0.3. Only a seat whose hips have
/// stood at DEEP_HIPS or higher sinks so (`Lowered::seat_seen`): a new
/// track is lowered while its depth still settles, the hips at 0.1-0.3
/// (office seeds 2 and 14's desk workers, turned crouched at once: desk
/// 203.9 / 190.9 mm, kept seated 124.6 / 119.2), and may stand at a seat's
/// height a frame and sink again while the depth runs on (seed 13's,
/// fitted 2.6 -> 3.7 m deep in ten frames, its hips 0.65 -> 0.38).
/// Measured on the tuning part (24 seeds, with `seat_seen`) at 0.25 /
/// 0.3 / 0.35 / 0.4: the office's desk workers 103.7 / 103.7 / 106.1 /
/// 106.1 mm (seed 13 135.8 at 0.3, 193.3 at 0.4), desk-up 140.5 / 140.5 /
/// 142.4 / 140.5, the squatter 145.4 / 145.3 / 145.3 / 145.3 (never
/// sinking: 146.5); kiosk 1-192, street 1-96 and the approach identical
/// at 0.3 and 0.4. Requiring 2, 3 or 5 frames sunk at 0.4 instead gained
/// nothing (desk 106.1).
const DEEP_HIPS: f64 = 0.3;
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

/// An upright stance whose stature falls this many population spreads
/// (`ADULT_STATURE_SD_M`) under the prior's mean (1.52 m at the default
/// 1.70: 2 % of adults) is a seat or a crouch. Measured on the tuning
/// part as a bar of 1.45 / 1.5 / 1.516 / 1.55 m (one frame short was
/// enough then; SHORT_FRAMES): the office's desk workers 238.8 -> 175.8 /
/// 167.1 / 163.3 / 155.0 mm, the moves' squatter 145.9 -> 141.7 / 141.8 /
/// 141.7 / 142.0; the kiosk's dancers (1-96) 183.3 -> 183.5 / 183.7 /
/// 183.8 / 183.7.
const SHORT_SDS: f64 = 2.0;
/// Frames in a row the stance must stand short. At 1 the tuning part
/// paid for it (kiosk 97-192 duplicates 3 -> 4, street 49-96 switches 34
/// -> 35 and duplicates 107 -> 109, the kiosk's dancers 183.3 -> 183.8
/// mm); at 2 / 3 / 8 every kiosk and street figure is as without the
/// rule, the desk 163.3 -> 169.6 / 170.2 / 182.5 and the squatter 141.7
/// -> 144.9 / 145.9 / 145.9.
const SHORT_FRAMES: u32 = 2;
/// An upright stance behind furniture (hips seen, legs not) measures the
/// stature (`upright_sample`) only if it gives no less than this many
/// population spreads under the prior's mean (1.61 m at the default
/// 1.70). A seated person's stance comes out short by about a fifth
/// (office seed 1's 1.87 m desk worker: about 1.5 m), so only people
/// taller than about 2 m, seated, pass it; people standing shorter than
/// the bar keep the prior's stature. Measured on the tuning part (office
/// 1-24) with the bar at 2 / 1 / 0.5 / 0 spreads, against no such sample:
/// desk-up 140.5 -> 130.0 / 131.2 / 135.2 / 137.5 mm, the counter 97.3 ->
/// 94.3 throughout, the desk 103.7 -> 117.5 / 102.4 / 102.9 / 103.7
/// (at 2 spreads the tall seated were measured short: seeds 19 and 21
/// 87.2 / 135.7 -> 191.5 / 191.8), height error 0.106 -> 0.115 / 0.102 /
/// 0.097 / 0.097 m; at 1: moves, approach, kiosk 1-192 and street 1-96
/// within 0.3 mm, one street switch fewer (49-96).
const SAMPLE_SDS: f64 = 1.0;

/// What `prior_posture` keeps of a track from frame to frame; a new or
/// restarted track starts from `Lowered::default()`.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Lowered {
    /// The posture the prior holds the track to while set: crouched (its
    /// legs unseen, its fitted hips low behind someone) or seated (low
    /// hips behind furniture, or its upright stance short).
    held: Option<Posture>,
    /// Frames in a row `stands_short` held.
    short_run: u32,
    /// Held seated, its fitted hips have stood at a seat's height
    /// (DEEP_HIPS or higher): a seat that sinks under it is a squat.
    seat_seen: bool,
}

/// The last fit's hip height above `floor` over `t`'s standing hip height.
fn hips_share(floor: &Floor, t: &Track) -> f64 {
    floor.height_of(coco::mid_hip(&t.sites)) / t.skel.dims.hip_height
}

/// The stature an upright stance gives `obs`'s hips and eyes, the eyes
/// `ahead` off the hips' vertical, when it shows both hips but no knee or
/// ankle and the image's edge does not cut them off
/// (`stature::upper_height_sample`): None otherwise.
fn upright_behind(
    cam: &Camera,
    floor: &Floor,
    obs: &Observation,
    ahead: DVec3,
) -> Option<stature::StatureSample> {
    let hips = [coco::LEFT_HIP, coco::RIGHT_HIP];
    let legs = coco::KNEES_AND_ANKLES;
    if hips.iter().any(|&k| obs.conf[k] <= 0.0) || legs.iter().any(|&k| obs.conf[k] > 0.0) {
        return None;
    }
    if stature::legs_below_image(cam, obs) {
        return None;
    }
    stature::upper_height_sample(cam, floor, obs, ahead)
}

/// Whether `obs` shows both hips but no knee or ankle, the image's edge
/// not cutting them off, and an upright stance would give its hips and
/// eyes a stature under `bar` (m): seated or crouched behind something.
fn stands_short(cam: &Camera, floor: &Floor, t: &Track, obs: &Observation, bar: f64) -> bool {
    let ahead = stature::eyes_ahead(floor, &t.sites);
    upright_behind(cam, floor, obs, ahead).is_some_and(|s| s.stature < bar)
}

/// A stature sample of `t` seen as `obs` standing behind furniture, the
/// eyes `ahead` off the hips' vertical: its upright stance's
/// (`upright_behind`) while the prior holds it neither lowered nor
/// short, if no shorter than SAMPLE_SDS under `prior_height`.
pub(super) fn upright_sample(
    cam: &Camera,
    floor: &Floor,
    prior_height: f64,
    t: &Track,
    obs: &Observation,
    ahead: DVec3,
) -> Option<stature::StatureSample> {
    if t.lowered.held.is_some() || t.lowered.short_run > 0 {
        return None;
    }
    let bar = prior_height - SAMPLE_SDS * ADULT_STATURE_SD_M;
    upright_behind(cam, floor, obs, ahead).filter(|s| s.stature >= bar)
}

/// The posture the pose prior holds `t`'s legs to, seen as `obs` by `cam`
/// under `mode`, `prior_height` the stature an unmeasured person is given,
/// `behind` whether someone nearer overlaps the track this frame:
/// `t.lowered`'s held posture while set, else `t.posture`. A standing track after
/// SETTLED_FITS, with no verdict from the image, is lowered when its last
/// fit held the hips under LOW_HIPS (crouched `behind` someone, else
/// seated: the furniture's sitter), seated when `stands_short`
/// held SHORT_SDS under `prior_height` for SHORT_FRAMES in a row; it
/// stays so, in the posture it was lowered to (a seat turned to a crouch
/// once hips that stood at DEEP_HIPS sink under it), until the fitted
/// hips rise above RISEN_HIPS or the image gives a verdict.
pub(super) fn prior_posture(
    mode: PostureMode,
    cam: &Camera,
    prior_height: f64,
    t: &mut Track,
    obs: &Observation,
    behind: bool,
) -> Posture {
    if Posture::shown_by(obs).is_some() {
        t.lowered = Lowered::default();
    } else if let (PostureMode::Auto, Some(floor)) = (mode, cam.floor.as_ref()) {
        let share = hips_share(floor, t);
        let bar = prior_height - SHORT_SDS * ADULT_STATURE_SD_M;
        let settled = t.posture == Posture::Standing && t.fitted >= SETTLED_FITS;
        let short = settled && stands_short(cam, floor, t, obs, bar);
        let low = &mut t.lowered;
        low.short_run = if short { low.short_run + 1 } else { 0 };
        low.seat_seen &= low.held == Some(Posture::Seated);
        let cause = match settled {
            false => None,
            true if share < LOW_HIPS && behind => Some(Posture::Crouched),
            true if share < LOW_HIPS => Some(Posture::Seated),
            true if low.short_run >= SHORT_FRAMES => Some(Posture::Seated),
            true => None,
        };
        match cause {
            Some(held) => {
                low.held.get_or_insert(held);
            }
            None if share > RISEN_HIPS => low.held = None,
            None => {}
        }
        if low.held == Some(Posture::Seated) {
            if share >= DEEP_HIPS {
                low.seat_seen = true;
            } else if low.seat_seen {
                low.held = Some(Posture::Crouched);
                low.seat_seen = false;
            }
        }
    }
    t.lowered.held.unwrap_or(t.posture)
}

#[cfg(test)]
mod tests {
    use super::super::tests::{run, scored};
    use super::*;
    use crate::body::skeleton::dof;
    use crate::sim::{Part, Scenario};
    use crate::track::stature::tests::scene_at;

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
        let (mut floored, floorless) = (cam.clone(), cam.clone());
        floored.floor = Some(floor);
        let h = t.height_m;
        // A new track's low hips say nothing yet.
        hips_at(&mut t, &floor, 0.6);
        let fresh = prior_posture(auto, &floored, h, &mut t, &legless, true);
        assert_eq!(fresh, Posture::Standing);
        t.fitted = SETTLED_FITS;
        let at = floor;
        let mut prior = |share: f64, mode, floor: Option<&Floor>, obs: &Observation| {
            hips_at(&mut t, &at, share);
            let cam = if floor.is_some() {
                &floored
            } else {
                &floorless
            };
            (prior_posture(mode, cam, h, &mut t, obs, true), t.posture)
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
        // Held seated (the short stance's verdict): hips at a seat's height
        // stay seated; sunk under DEEP_HIPS, a squat's, crouched from then.
        let sit = Posture::Seated;
        t.lowered.held = Some(sit);
        let mut held = |share: f64| {
            hips_at(&mut t, &floor, share);
            prior_posture(auto, &floored, h, &mut t, &legless, true)
        };
        // Lowered with the hips under a seat's height (a fit still
        // settling): a seat until they have stood at one.
        assert_eq!(held(0.2), sit);
        assert_eq!(held(0.5), sit);
        assert_eq!(held(0.25), low);
        assert_eq!(held(0.5), low);
        // Low hips no one nearer overlaps: a seat behind furniture.
        t.lowered = Lowered::default();
        hips_at(&mut t, &floor, 0.6);
        let clear = prior_posture(auto, &floored, h, &mut t, &legless, false);
        assert_eq!((clear, t.posture), (sit, stand));
    }

    /// Standing behind a desk before the office's camera (2.4 m high,
    /// pitched 22 degrees, f = 400), the hips seen and the legs not: the
    /// upright stance measures a tall person, not one shorter than the bar
    /// (1.61 m), nor anyone the prior holds lowered or whose stance stood
    /// short.
    #[test]
    fn an_upright_stance_behind_furniture_measures_the_standing_tall() {
        let camera =
            "[camera]\nwidth = 640\nheight = 480\nfx = 400.0\nfy = 400.0\ncx = 320.0\ncy = 240.0\n";
        let tracker = Tracker::new(&Config::from_toml(camera, "camera").unwrap());
        for (h, kept) in [(1.85, true), (1.65, true), (1.55, false)] {
            let (cam, floor, skel, mut obs, q) = scene_at(h, 400.0, (2.4, 22.0), 3.5);
            let mut t = tracker.tracks[0].clone();
            t.sites = skel.sites(&q);
            let ahead = stature::eyes_ahead(&floor, &t.sites);
            let sample =
                |t: &Track, obs: &Observation| upright_sample(&cam, &floor, 1.7, t, obs, ahead);
            // Legs seen: the floor's sample, not this one.
            assert_eq!(sample(&t, &obs), None, "{h}");
            for k in coco::KNEES_AND_ANKLES {
                obs.conf[k] = 0.0;
            }
            let got = sample(&t, &obs);
            assert_eq!(got.is_some(), kept, "{h}: {got:?}");
            if let Some(s) = got {
                assert!((s.stature - h).abs() < 0.01, "{h}: {s:?}");
            }
            t.lowered.short_run = 1;
            assert_eq!(sample(&t, &obs), None, "{h}: short");
            t.lowered = Lowered {
                held: Some(Posture::Seated),
                ..Lowered::default()
            };
            assert_eq!(sample(&t, &obs), None, "{h}: held seated");
        }
    }

    /// `scenario` at `seed`: some track lowered, no ID switch and no
    /// duplicate, and each class of `bars` (class, MPJPE mm) under its bar.
    fn lowered_under(scenario: Scenario, seed: u64, bars: &[(&str, f64)]) {
        let (r, stats) = run(scenario, seed, "");
        assert!(stats.lowered > 0, "seed {seed}: {stats:?}");
        for &(class, bar) in bars {
            assert!(
                scored(&r, class).mpjpe_mm < bar,
                "seed {seed}, {class}: {r}"
            );
        }
        assert_eq!((r.id_switches, r.duplicates), (0, 0), "seed {seed}: {r}");
    }

    #[test]
    fn tall_desk_workers_whose_hips_stand_high_are_held_seated_by_their_short_stance() {
        // Office tuning seeds 6 and 9: desk workers of 1.79 m, the hips
        // seen over the desk, were fitted standing too near (319.5 / 322.7
        // mm); held crouched, trunk forward, 138.2 / 143.3; seated 97.4 /
        // 93.9. The one standing at the counter, hips hidden, stays
        // standing (107.8 / 107.1 mm).
        for seed in [6, 9] {
            lowered_under(
                Scenario::Office(Part::Tune),
                seed,
                &[("desk", 120.0), ("counter", 130.0)],
            );
        }
    }

    /// Office tuning seeds 5 and 11: the sitters whose hips the desk
    /// hides, the fitted hips low, no one before them: held crouched
    /// (trunk forward) the desk erred 131.9 / 131.7 mm and desk-up 141.0 /
    /// 153.5; held seated 77.8 / 79.2 and 98.5 / 122.3.
    #[test]
    fn sitters_whose_hips_furniture_hides_are_held_seated() {
        for seed in [5, 11] {
            lowered_under(
                Scenario::Office(Part::Tune),
                seed,
                &[("desk", 100.0), ("desk-up", 130.0)],
            );
        }
    }

    /// Office tuning seeds 2 and 14: the desk workers, lowered seated
    /// while the new track's depth still settled (the fitted hips at 0.1-0.3
    /// of the hip height), were turned crouched at once as a seat that
    /// sank (desk 203.9 / 190.9 mm); a seat only once the hips have stood
    /// at one, 124.6 / 119.2. Seed 13's, its hips at a seat's height one
    /// frame and 0.38 the next while the depth ran on, was turned crouched
    /// with DEEP_HIPS at 0.4 (193.3 mm); 135.8 at 0.3.
    #[test]
    fn a_sitter_lowered_before_the_fit_settles_stays_seated() {
        for seed in [2, 13, 14] {
            lowered_under(Scenario::Office(Part::Tune), seed, &[("desk", 150.0)]);
        }
    }

    /// Office tuning seeds 13 and 16: the person at the high desk, tall
    /// (1.93 / 1.91 m), seated with the hips hidden, was fitted standing
    /// near with the prior's stature (desk-up 159.0 / 159.1 mm); measured
    /// by the upright stance once standing (`upright_sample`), 95.4 /
    /// 106.6.
    #[test]
    fn a_person_standing_up_behind_a_desk_is_measured_by_the_stance() {
        for seed in [13, 16] {
            lowered_under(Scenario::Office(Part::Tune), seed, &[("desk-up", 125.0)]);
        }
    }

    /// Moves seeds 4 and 12 (tuning part): the squatter behind the sitter,
    /// hips and knees mostly hidden, was fitted straight-legged through
    /// the floor for each squat (crouch MPJPE 220.1 and 233.2 mm); held
    /// crouched by their low hips 140.1 and 131.0 (seated with the trunk
    /// upright 178.5 and 169.4).
    #[test]
    fn a_squatter_whose_legs_are_hidden_is_fitted_crouching() {
        for seed in [4, 12] {
            lowered_under(Scenario::Moves(Part::Tune), seed, &[("crouch", 160.0)]);
        }
    }

    /// Moves seeds 3 and 8 (tuning part): the squatter shows the hips
    /// behind the sitter, stands short and is held seated; kept seated,
    /// the trunk upright, its crouch MPJPE was 130.1 and 153.9 mm; turned
    /// crouched once the fit sinks the hips (DEEP_HIPS), 113.5 and 142.5.
    #[test]
    fn a_squatter_held_seated_is_crouched_once_the_hips_sink() {
        for (seed, bar) in [(3, 122.0), (8, 147.5)] {
            lowered_under(Scenario::Moves(Part::Tune), seed, &[("crouch", bar)]);
        }
    }
}
