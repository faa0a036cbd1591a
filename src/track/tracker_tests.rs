//! The tracker's tests: the radial speed cap, the depth's share of the
//! acceleration weight, a birth's raised arm, the learned prior's keypoint
//! gate, a person hidden behind another and the velocity they coast at, a
//! drifted track found again, the velocity's decay behind someone, a
//! squatter's hidden feet, seated occupants' unseen legs, a sitter's seen
//! ones, someone whose feet the image cuts off measured from hips and
//! eyes, a track facing about and one in the depth mirror of its person, a
//! runner behind someone and one turning towards the camera followed in
//! depth, a person moving aside from their facing, a person first seen
//! sitting down measured standing, and a squat's knees kept bent.

use super::*;
use crate::sim::{generate, Part, Scenario};

#[test]
fn only_the_roots_speed_along_the_line_of_sight_is_capped() {
    let mut q = [0.0; NUM_DOFS];
    q[dof::TX..=dof::TZ].copy_from_slice(&[0.0, 0.0, 4.0]);
    let mut vel = [0.0; NUM_DOFS];
    vel[dof::TX..=dof::TZ].copy_from_slice(&[2.0, 0.5, -9.0]);
    vel[dof::L_KNEE] = 7.0;
    cap_radial_speed(&mut vel, &q);
    assert_eq!(&vel[dof::TX..=dof::TZ], &[2.0, 0.5, -MAX_RADIAL_SPEED]);
    assert_eq!(vel[dof::L_KNEE], 7.0, "angles untouched");
    // Off-axis: the component along the ray is capped, the rest kept.
    q[dof::TX..=dof::TZ].copy_from_slice(&[3.0, 0.0, 4.0]);
    vel[dof::TX..=dof::TZ].copy_from_slice(&[6.0, 1.0, 8.0]);
    cap_radial_speed(&mut vel, &q);
    let v = root(&vel);
    let ray = DVec3::new(0.6, 0.0, 0.8);
    assert!((v.dot(ray) - MAX_RADIAL_SPEED).abs() < 1e-12, "{v}");
    assert!((v - ray * v.dot(ray) - DVec3::new(0.0, 1.0, 0.0)).length() < 1e-12);
    // A walker's speed is left alone.
    vel[dof::TX..=dof::TZ].copy_from_slice(&[1.2, 0.0, 1.0]);
    cap_radial_speed(&mut vel, &q);
    assert_eq!(&vel[dof::TX..=dof::TZ], &[1.2, 0.0, 1.0]);
}

/// A person 8 m away seen whole, the frame's prediction 0.4 m too far
/// along the optical axis: one frame's fit at the tracker's default
/// weights but `fit.accel_depth = 1` moves the root 7 % of the way back
/// (depth is seen only through the image's size, and the acceleration
/// prior then holds it as firmly as the lateral position); at 0.12, 37 %.
#[test]
fn accel_depth_lets_the_image_pull_a_wrong_depth_back() {
    let skel = Skeleton::new(BodyDims::from_stature(1.8));
    let cam = Camera::pinhole(640, 480, 600.0, 600.0, 320.0, 240.0);
    let mut truth = [0.0; NUM_DOFS];
    truth[dof::TZ] = 8.0;
    let obs = Observation::perfect(&skel, &cam, &truth, 0.9);
    let mut q_pred = truth;
    q_pred[dof::TZ] += 0.4;
    // The torso's 2D length at 8 m, which sizes the kernel.
    let torso_px = 600.0 * skel.dims.torso / 8.0;
    let back = |accel_depth: f64| {
        let f = FitConfig {
            accel_depth,
            ..FitConfig::default()
        };
        let prob = Problem {
            skel: &skel,
            cam: &cam,
            obs: &obs,
            q_pred: &q_pred,
            use_accel: true,
            w: Weights {
                w_prior: 0.0,
                ..weights(&f, torso_px, REF_DT, Posture::Standing)
            },
            floor: None,
        };
        let mut q = q_pred;
        fit_by(&prob, &f, &mut q);
        (q_pred[dof::TZ] - q[dof::TZ]) / 0.4
    };
    let (firm, loose) = (back(1.0), back(0.12));
    assert!(
        firm < 0.1 && loose > 0.3,
        "moved {firm:.2} and {loose:.2} of the way back"
    );
}

/// The waver at the wide-angle edge of the distorted scene (seed 1)
/// holds his left arm out sideways; the depth-mirrored arm, pointing at
/// the camera, projects almost the same. The track born from his first
/// detection must have the arm where it is (the annealed birth fit alone
/// left it mirrored, elbow 0.5 m off, for the whole track).
#[test]
fn birth_keeps_a_raised_arm_out_of_its_depth_mirror() {
    let scene = generate(Scenario::Distorted, 1, 1.0);
    let cfg = Config::from_toml(&scene.camera_toml, "scene").unwrap();
    let mut tracker = Tracker::new(&cfg);
    tracker.step(scene.detections[0].t, &scene.detections[0].persons);
    let truth = scene.truth[0]
        .persons
        .iter()
        .find(|p| p.gt_id == 1)
        .unwrap();
    let root = DVec3::from_array(truth.root);
    let track = tracker
        .tracks
        .iter()
        .filter(|t| t.active)
        .min_by(|a, b| {
            let d = |t: &Track| coco::mid_hip(&t.sites).distance(root);
            d(a).total_cmp(&d(b))
        })
        .expect("a track was started");
    let (sho, elb) = (coco::LEFT_SHOULDER, coco::LEFT_ELBOW);
    let upper_arm = |s: &[DVec3]| s[elb] - s[sho];
    let truth_sites: Vec<DVec3> = truth
        .keypoints3d
        .iter()
        .map(|p| DVec3::from_array(*p))
        .collect();
    let err = upper_arm(&track.sites).distance(upper_arm(&truth_sites));
    assert!(err < 0.12, "upper arm off by {err:.3} m");
}

/// The learned prior weighs the fits of people seen nearly whole and
/// leaves those seen in part (here without knees and ankles: 13
/// keypoints) exactly as without it.
#[test]
fn the_learned_prior_weighs_only_people_seen_nearly_whole() {
    let scene = generate(Scenario::Walk, 1, 1.0);
    let legs = [
        coco::LEFT_KNEE,
        coco::RIGHT_KNEE,
        coco::LEFT_ANKLE,
        coco::RIGHT_ANKLE,
    ];
    let sites = |w_prior: f64, cut_legs: bool| {
        let text = format!("{}\n[fit]\nw_prior = {w_prior:?}\n", scene.camera_toml);
        let cfg = Config::from_toml(&text, "scene").unwrap();
        let mut tracker = Tracker::new(&cfg);
        for frame in &scene.detections[..60] {
            let mut persons = frame.persons.clone();
            if cut_legs {
                for p in &mut persons {
                    for k in legs {
                        p.keypoints[k][2] = 0.0;
                    }
                }
            }
            tracker.step(frame.t, &persons);
        }
        let out: Vec<DVec3> = (tracker.confirmed()).flat_map(|t| t.sites).collect();
        assert!(!out.is_empty(), "someone is tracked");
        out
    };
    let moved = |a: &[DVec3], b: &[DVec3]| {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .map(|(p, q)| p.distance(*q))
            .fold(0.0, f64::max)
    };
    let whole = moved(&sites(0.05, false), &sites(0.0, false));
    assert!(whole > 1e-3, "the prior moved a whole person by {whole} m");
    assert_eq!(moved(&sites(0.05, true), &sites(0.0, true)), 0.0);
}

/// The kiosk's dancer is hidden behind the striker in front of them for
/// stretches longer than death_s: kept while hidden and taken back under
/// the same id (seed 2), by the second chance where the gated
/// assignment does not, they are counted throughout. The second chance's
/// seed moves as the fit does (seed 6, then 13 since the trunk's robust
/// prior, now seed 38 with exact keypoints since the limbs' robust
/// acceleration prior: without second chances it has 2 switches and 11
/// duplicate person-frames, count 0.675 -> 0.644). At the default
/// `fit.accel_depth` (0.25) this also needs the dancer, while
/// partly behind the striker, to keep the depth's full acceleration
/// weight: without it their fits from 5-6 keypoints moved in depth, the
/// velocity coasted the hidden track away and a new id was born (one
/// switch each in seeds 2 and 6). Without keeping hidden tracks
/// (`occlusion_s = 0`, and `away_s = 0` so that the track lost is not
/// held unlisted either) seed 2 has a switch and counts 0.947 (0.969
/// with).
#[test]
fn a_person_hidden_behind_another_is_kept_and_keeps_their_id() {
    let (kept, stats) = kiosk(2, "");
    let (dropped, _) = kiosk(2, "[tracking]\nocclusion_s = 0.0\naway_s = 0.0");
    assert!(stats.hidden > 10, "{stats:?}");
    assert!(
        kept.count_accuracy >= 0.96 && kept.id_switches == 0,
        "{kept}"
    );
    assert!(
        dropped.count_accuracy < kept.count_accuracy - 0.01 && dropped.id_switches > 0,
        "without it: {dropped}"
    );
    assert!(kept.precision > 0.99, "no duplicate: {kept}");
    let (kept, stats) = run_at(Scenario::Kiosk(Part::Tune), 38, 0.0, "");
    assert!(
        stats.second_chances > 0 && kept.id_switches == 0,
        "{stats:?} {kept}"
    );
    assert!(kept.precision > 0.99, "no duplicate: {kept}");
}

/// A hidden track coasts at its root's mean velocity (HIDDEN_VELOCITY_S),
/// not at the last fits' smoothed one, and never along its line of sight.
#[test]
fn a_hidden_track_coasts_at_its_mean_velocity_across_the_line_of_sight() {
    let scene = generate(Scenario::Walk, 1, 0.0);
    let cfg = Config::from_toml(&scene.camera_toml, "scene").unwrap();
    let mut t = Tracker::new(&cfg).tracks[0].clone();
    t.q[dof::TX..=dof::TZ].copy_from_slice(&[3.0, 0.0, 4.0]);
    t.vel[dof::TX..=dof::TZ].copy_from_slice(&[-1.1, 0.0, 0.0]);
    t.vel_mean = DVec3::new(0.3, 0.1, 0.4);
    hide_velocity(&mut t, 0.1);
    // The ray is (0.6, 0, 0.8): the mean's 0.5 m/s along it is dropped.
    let across = DVec3::new(0.0, 0.1, 0.0);
    assert!((t.vel_mean - across).length() < 1e-12, "{}", t.vel_mean);
    assert!((root(&t.vel) - across).length() < 1e-12);
    let pred = root(&t.q_pred);
    assert!(
        (pred - DVec3::new(3.0, 0.01, 4.0)).length() < 1e-12,
        "{pred}"
    );
}

/// Kiosk seeds 16 and 19 (tuning part): the dancer behind the striker,
/// fitted from a few keypoints just before being hidden, had their
/// track's velocity raised to 1.1 m/s while dancing in place; coasting at
/// it, the hidden track left them (seed 16: it died and the dancer went
/// uncounted for 2.6 s, count 0.775, one switch; seed 19: the dancer was
/// born again beside it, 19 duplicate person-frames and 2 switches).
/// Coasting at the mean velocity across the line of sight, one track
/// keeps them.
#[test]
fn a_dancer_hidden_after_a_few_half_seen_fits_is_kept_where_they_dance() {
    for seed in [16, 19] {
        let (r, stats) = kiosk(seed, "");
        assert!(stats.hidden > 10, "seed {seed}: {stats:?}");
        assert_eq!(r.duplicates, 0, "seed {seed}: {r}");
        assert!(r.id_switches <= 1, "seed {seed}: {r}");
        assert!(r.count_accuracy >= 0.98, "seed {seed}: {r}");
    }
}

/// People who come out from behind someone where their hidden track's
/// prediction did not go (tuning part, exact keypoints: kiosk seed 21)
/// are confirmed under the hidden track's id, not as a second track
/// beside it (before: 42 duplicate person-frames, 2 switches). The
/// kiosk's dancer is found again (`refind`, since REFIND_COVER 0.4)
/// before a track is born on them, or comes out, as the fit has it
/// (refound since the limbs' robust acceleration prior; come out without
/// refind); with neither, 42 duplicate person-frames and a switch. (Street
/// seed 16's walker came out until the walkers' floors were levelled; no
/// street tuning seed 1-48 has a come-out since, noisy or exact.)
#[test]
fn a_person_come_out_where_their_hidden_track_did_not_keeps_their_id() {
    let (r, stats) = run_at(Scenario::Kiosk(Part::Tune), 21, 0.0, "");
    assert!(stats.refound + stats.come_out > 0, "{stats:?}");
    assert_eq!(r.duplicates, 0, "{r}");
    assert!(r.id_switches <= 1, "{r}");
}

/// A standing candidate confirmed where a standing track hidden behind
/// someone is predicted is that person come out (`whose`), unless the
/// track is hidden behind the candidate itself: a person who hides
/// another as they pass is not the one hidden (street seed 18's walker,
/// 0.35 m from the hidden player, took their id before that rule: one
/// switch more; since the walkers' floors were levelled no tuning scene
/// has such a pass, so the rule is tested on the tracker's state).
#[test]
fn a_person_hiding_someone_is_not_them_come_out() {
    let (mut feed, live) = two_tracked(6.0, 1.5);
    let tr = &mut feed.tracker;
    let (hidden, near) = (live[0], live[1]);
    // The hidden one predicted where the other one stands.
    let at = tr.tracks[near].q;
    hide(tr, hidden, near, at);
    assert_eq!(tr.whose(near), None, "hidden behind them: not them");
    let other = (0..tr.tracks.len()).find(|k| !live.contains(k)).unwrap();
    hide(tr, hidden, other, at);
    assert_eq!(tr.whose(near), Some((hidden, false)), "come out");
}

/// Track `hidden` unmatched this frame, hidden behind the track in slot
/// `behind`, predicted at `q`.
fn hide(tr: &mut Tracker, hidden: usize, behind: usize, q: [f64; NUM_DOFS]) {
    tr.tracks[hidden].q_pred = q;
    (tr.row_match[hidden], tr.refound[hidden]) = (None, None);
    tr.tracks[hidden].hidden_by = Some(behind);
    tr.hidden_now[hidden] = Some(behind);
}

/// Two people standing at depth `z`, `x` m left and right of the axis,
/// tracked for 20 frames: the feed and their confirmed tracks' slots.
fn two_tracked(z: f64, x: f64) -> (Feed, Vec<usize>) {
    let mut feed = Feed::new();
    let at = |x: f64| {
        let mut q = fit::Posture::Standing.pose();
        (q[dof::TX], q[dof::TZ]) = (x, z);
        q
    };
    for _ in 0..20 {
        let dets = [at(-x), at(x)].map(|q| detected(&feed.cam, &q, false));
        feed.frame(&dets);
    }
    let tr = &feed.tracker;
    let live: Vec<usize> = (0..tr.tracks.len())
        .filter(|&k| tr.tracks[k].active && tr.tracks[k].life.is_confirmed())
        .collect();
    assert_eq!(live.len(), 2);
    (feed, live)
}

/// Two people tracked at depth `z`, one then hidden behind a third slot
/// and predicted `off` m beside the other: whether the other is taken for
/// them come out (and for nobody else).
fn comes_out_at(z: f64, off: f64) -> bool {
    let (mut feed, live) = two_tracked(z, 0.3 * z);
    let tr = &mut feed.tracker;
    let (hidden, near) = (live[0], live[1]);
    let other = (0..tr.tracks.len()).find(|k| !live.contains(k)).unwrap();
    let mut at = tr.tracks[near].q;
    at[dof::TX] += off;
    hide(tr, hidden, other, at);
    let whose = tr.whose(near);
    assert!(
        whose.is_none() || whose == Some((hidden, false)),
        "{whose:?}"
    );
    whose.is_some()
}

/// The come-out radius grows with depth (`come_out_radius`): 0.8 m from a
/// hidden track's prediction is them come out at 6 m (street tuning seed
/// 24's walker came out 0.6 m from it at 5.3 m and was born again), not
/// at 2 m, where 0.5 m still is; beyond the cap (1 m) nobody is.
#[test]
fn the_come_out_radius_grows_with_depth() {
    assert!(comes_out_at(6.0, 0.8), "0.8 m at 6 m");
    assert!(!comes_out_at(6.0, 1.1), "1.1 m at 6 m");
    assert!(!comes_out_at(2.0, 0.8), "0.8 m at 2 m");
    assert!(comes_out_at(2.0, 0.45), "0.45 m at 2 m");
    assert!(!comes_out_at(9.0, 1.1), "1.1 m at 9 m: the cap");
}

/// People who go out of view at the image's edge and come back (street
/// seed 48, tuning part: five returns; seed 12's three until the walkers'
/// floors were levelled) are confirmed again under their ids (`whose`)
/// where they return within `away_s` of leaving: no ID switch where each
/// return was one (5); no duplicates. With `away_s = 0` nobody is held.
#[test]
fn a_person_come_back_into_view_keeps_their_id() {
    let (r, stats) = run(Scenario::Street(Part::Tune), 48, "");
    assert!(stats.come_back > 0 && stats.away > 0, "{stats:?}");
    assert!(r.id_switches <= 1 && r.duplicates == 0, "{r}");
    let (r, stats) = run(
        Scenario::Street(Part::Tune),
        48,
        "[tracking]\naway_s = 0.0\n",
    );
    assert_eq!((stats.come_back, stats.away), (0, 0), "{stats:?}");
    assert!(r.id_switches >= 3, "{r}");
}

/// A still person hidden behind someone stays hidden while any of them is
/// covered (HIDDEN_STILL_SPEED): in the cabin with the default config
/// (tuning seed 4) the rear passenger's hidden track was lost once the
/// front passenger's detection covered a little less than half of it, and
/// the passenger went uncounted for the last 2.7 s (count 0.503, one
/// switch).
#[test]
fn a_still_person_hidden_stays_hidden_while_partly_covered() {
    let (r, stats) = run(Scenario::Cabin(Part::Tune), 4, "");
    assert!(stats.hidden > 0, "{stats:?}");
    assert!(r.count_accuracy >= 0.95 && r.id_switches == 0, "{r}");
}

/// A walker (walk scene, seed 1, exact keypoints) tracked for a second
/// whose track is then put 1.9 times too far along its line of sight (the
/// drift of a half-seen person's depth), then stepped on the next frame
/// with all but `sure` of each detection's keypoints turned into guesses
/// (confidence 0.15, REFIND_KEYPOINT_CONF below): the tracker, the track's
/// slot, its id and depth before the drift, the ids allocated and the
/// candidates started before the step.
fn drifted_walker(sure: usize) -> (Tracker, usize, Option<u32>, f64, u32, u64) {
    let scene = generate(Scenario::Walk, 1, 0.0);
    let cfg = Config::from_toml(&scene.camera_toml, "scene").unwrap();
    let mut tracker = Tracker::new(&cfg);
    let frames = &scene.detections;
    for f in &frames[..30] {
        tracker.step(f.t, &f.persons);
    }
    let i = (0..tracker.tracks.len())
        .find(|&i| tracker.tracks[i].active && tracker.tracks[i].life.is_confirmed())
        .expect("someone is tracked");
    let (id, before) = (tracker.tracks[i].life.id(), depth(&tracker.tracks[i]));
    let ids = tracker.ids_allocated();
    let t = &mut tracker.tracks[i];
    for d in dof::TX..=dof::TZ {
        t.q[d] *= 1.9;
        t.vel[d] = 0.0;
    }
    let candidates = tracker.stats.candidates;
    let mut persons = frames[30].persons.clone();
    for p in &mut persons {
        for k in p.keypoints.iter_mut().skip(sure) {
            k[2] = k[2].min(0.15);
        }
    }
    tracker.step(frames[30].t, &persons);
    (tracker, i, id, before, ids, candidates)
}

/// The drifted walker's track: the gate refuses the next detection, and
/// the track starts again from it under its own id, near its depth before,
/// with no second track.
#[test]
fn a_track_drifted_in_depth_is_found_again_under_its_id() {
    let (tracker, i, id, before, ids, candidates) = drifted_walker(NUM_KEYPOINTS);
    let t = &tracker.tracks[i];
    assert_eq!(t.life.id(), id, "the same id");
    assert!(t.life.is_confirmed());
    let after = depth(t);
    assert!(
        (after / before - 1.0).abs() < 0.1,
        "depth {before:.2} m, put at {:.2}, found again at {after:.2}",
        before * 1.9
    );
    assert_eq!(tracker.stats.candidates, candidates, "no second track");
    assert_eq!(tracker.ids_allocated(), ids);
    assert_eq!(tracker.stats.refound, 1, "{:?}", tracker.stats);
}

/// Not from guesses (REFIND_MIN_KEYPOINTS): with three keypoints surely
/// seen and the rest guessed, the drifted track is not started again (it
/// coasts where it drifted, under its id); with four it is.
#[test]
fn a_drifted_track_is_not_started_again_from_guesses() {
    let (tracker, i, id, before, _, _) = drifted_walker(3);
    let t = &tracker.tracks[i];
    assert_eq!(tracker.stats.refound, 0, "{:?}", tracker.stats);
    assert_eq!(t.life.id(), id);
    assert!(depth(t) > 1.7 * before, "{:.2} m", depth(t));
    let (tracker, i, id, before, _, _) = drifted_walker(4);
    assert_eq!(tracker.stats.refound, 1, "{:?}", tracker.stats);
    assert_eq!(tracker.tracks[i].life.id(), id);
    assert!((depth(&tracker.tracks[i]) / before - 1.0).abs() < 0.1);
}

/// Kiosk seeds 7 and 12 (tuning part): the dancer half hidden behind the
/// striker is matched from 9-14 keypoints while their track drifts 2 m
/// too far within a second; refused by the gate, it was born again beside
/// itself (seed 7: 4 ID switches and 18 duplicate person-frames; seed 12:
/// 1 and 5). Found again, it keeps its id with no duplicate. Since an
/// overlapped track's velocity decays (OVERLAPPED_VELOCITY_KEEP),
/// seed 12's drift stays within the gate and needs no refind; since the
/// trunk's robust prior neither does seed 7's (no switch, count 0.953).
/// Seed 21 holds a refind (seed 18 did before the limbs' robust
/// acceleration prior): without it 2 switches and 41 duplicate
/// person-frames, with it none.
#[test]
fn a_dancer_behind_the_striker_is_found_again_not_doubled() {
    for (seed, switches, refinds) in [(21, 0, true), (7, 0, false), (12, 0, false)] {
        let (r, stats) = kiosk(seed, "");
        assert_eq!(r.duplicates, 0, "seed {seed}: {r}");
        assert!(r.id_switches <= switches, "seed {seed}: {r}");
        assert!(r.count_accuracy >= 0.94, "seed {seed}: {r}");
        assert!(!refinds || stats.refound > 0, "seed {seed}: {stats:?}");
    }
}

/// Kiosk seed 36 (tuning part): the dancer comes out from behind the
/// striker with arms out; their detection's box covered 0.47 of the
/// hidden track's predicted box (limbs held still), short of half, so
/// `refind` did not try it and a second track was born on them (2 ID
/// switches, 10 duplicate person-frames). From REFIND_COVER (0.4) on, the
/// hidden track takes them back. Since the knees' robust prior seed 36's
/// dancer is no longer lost (no refind, no switch, count 0.992); seed 16
/// holds such a refind: with REFIND_COVER at 0.5 its dancer is not taken
/// back and goes uncounted (count 0.908), at 0.4 one track keeps them.
#[test]
fn a_dancer_come_out_with_arms_out_is_found_again_not_doubled() {
    let (r, stats) = kiosk(16, "");
    assert!(stats.refound > 0, "{stats:?}");
    assert_eq!((r.id_switches, r.duplicates), (0, 0), "{r}");
    assert!(r.count_accuracy >= 0.99, "{r}");
}

/// Kiosk seed 10: the dancer behind the striker, matched from 7-17
/// keypoints, drifted from 4.3 to 7.1 m in 0.9 s (true 4.4-4.9 m), and
/// later the gate refused the track and the dancer was born again (one
/// switch, count 0.983). With the overlapped track's radial velocity
/// decaying, one track followed the dancer throughout, until the scene
/// hid the faces of heads turned away (2026-12-20): the dancer, turned
/// away behind the striker, was then seen as 7-10 keypoints above the
/// striker's head, arms raised, which the track's arms did not follow
/// (held by the joints' acceleration prior); its cost crept past the
/// gate (0.7 -> 1.4), it died and the dancer was born again (one switch,
/// 5 duplicate person-frames, count 0.981). With the prior at half its
/// weight (ACCEL_ROTATION 10 -> 7) the arms follow and one track keeps
/// the dancer (count 0.994). The drift stays out: the dancer's root
/// error is 12.9 % of depth (8.6 % before, with the reborn track); the
/// runaway was 60 %.
#[test]
fn a_half_hidden_dancers_drift_in_depth_runs_out_under_one_id() {
    let (r, _) = kiosk(10, "");
    assert_eq!(r.id_switches, 0, "{r}");
    assert_eq!(r.duplicates, 0, "{r}");
    assert!(r.count_accuracy >= 0.99, "{r}");
    let dancer = scored(&r, "dance");
    assert!(dancer.root_err_pct < 15.0, "{r}");
}

/// Street seed 46 (tuning part; seed 2 until the walkers' floors were
/// levelled): the runner, often partly behind a nearer person while head
/// and torso show, was fitted with the depth's full acceleration weight
/// whenever their predicted box met that person's detection, and trailed
/// the truth in depth (their root 12.17 % of depth off). Fitted from 6
/// keypoints or more, their size is their own (SIZED_MIN_KEYPOINTS): 4.16 %.
#[test]
fn a_runner_partly_behind_someone_keeps_up_in_depth() {
    let (r, _) = run(Scenario::Street(Part::Tune), 46, "");
    let runner = scored(&r, "run");
    assert!(runner.root_err_pct < 8.0, "{r}");
}

/// Street seed 26 (tuning part): the runner, turning back to their spot
/// in the clear, was fitted in depth where their prediction took them,
/// at the speed they had run across the view, and trailed the truth
/// (their root 8.25 % of depth off). Moving where they face
/// (`heading`), their radial velocity turns with them: 5.27 % (3.56 with
/// the rule's gate at 120 degrees off the facing instead of 45).
#[test]
fn a_runner_turning_towards_the_camera_is_followed_in_depth() {
    let (r, _) = run(Scenario::Street(Part::Tune), 26, "");
    let runner = scored(&r, "run");
    assert!(runner.root_err_pct < 6.5, "{r}");
}

/// Moves seed 4 (tuning part): the squatter at 5.9 m behind the sitter
/// shows head and shoulders, the ankles only as the detector's guesses.
/// The fit held the hidden feet on the floor, and a standing model held
/// there explains a squat by coming nearer: the squatter's first fit,
/// placed at 5.8 m by the shoulders' width, ended at 2.8 m, the track
/// stood at 3.4-4.1 m and a second track was born on the squatter (34
/// duplicate person-frames; the squatter's recall 0.903, root 17.6 % of
/// depth off). With the floor term robust for a foot out of view, one
/// track keeps the squatter (recall 0.997, root 10.6 %).
#[test]
fn a_squatter_whose_feet_are_hidden_is_not_pulled_nearer() {
    let (r, _) = run(Scenario::Moves(Part::Tune), 4, "");
    assert_eq!(r.duplicates, 0, "{r}");
    assert_eq!(r.id_switches, 0, "{r}");
    assert!(r.count_accuracy >= 0.99, "{r}");
    let squat = scored(&r, "crouch");
    assert!(squat.recall >= 0.99 && squat.root_err_pct < 13.0, "{r}");
}

/// Moves seed 1 (tuning part): the sitter is first seen sitting down, and
/// each frame's eye height, taken for a standing person's, made them 1.0-1.27
/// m tall: the stature froze at the 1.40 m clamp (truth 1.525) for the
/// whole clip (height error 0.125 m). Frames whose last fit holds the
/// eyes low give no sample and do not count towards the freeze: measured
/// once they stand, 1.49 m (error over the clip 0.054 m).
#[test]
fn a_person_first_seen_sitting_down_is_measured_standing() {
    let (r, _) = run(Scenario::Moves(Part::Tune), 1, "");
    let sitter = scored(&r, "sit");
    assert!(sitter.height_err_m < 0.08, "{}: {r}", sitter.height_err_m);
}

/// Approach seeds 7 and 9 (tuning part): the person stepping in from the
/// side at 1.2 m never shows a foot, so the floor gave no height sample and
/// they kept the default 1.70 m (truth 1.51 and 1.96 m): the root 5.2 and
/// 6.8 % of depth off for both people at the camera (theirs 7.3 and 10.8
/// %), height error 0.09 and 0.12 m. From the hips and eyes (1.48 and
/// 1.95 m): 1.9 and 2.0 %, 0.03 and 0.02 m.
#[test]
fn a_person_whose_feet_the_image_cuts_off_is_measured_from_hips_and_eyes() {
    for seed in [7, 9] {
        let (r, _) = run(Scenario::Approach(Part::Tune), seed, "");
        let close = scored(&r, "approach");
        assert!(close.root_err_pct < 2.5, "{seed}: {r}");
        assert!(close.height_err_m < 0.05, "{seed}: {r}");
    }
}

/// A squat seen whole (perfect keypoints, 3.5 m before a kiosk-like
/// camera, feet on the floor) and predicted where it is, fitted with the
/// tracker's default weights: the knees keep their bend, the trunk its
/// lean and the depth within 2.5 %. With a quadratic knee prior the fit
/// gave knees of 1.0 / 1.8 / 2.2 rad 0.72 / 1.24 / 1.45: its pull
/// outweighed the saturating image term of the bent legs. With a
/// quadratic trunk prior (and hips' common mode) leans of 0.3 / 0.5 / 0.7
/// rad were fitted at 0.19 / 0.32 / 0.50 and the squat put 2.2 / 3.8 /
/// 3.9 % too far (now 0.23 / 0.45 / 0.68, 1.7 / 1.7 / 1.1 %).
#[test]
fn a_squat_seen_whole_keeps_its_bend_and_depth() {
    use crate::camera::Floor;
    use crate::fit::Ground;
    let mut cam = Camera::pinhole(640, 480, 420.0, 420.0, 320.0, 240.0);
    let floor = Floor::from_mounting(1.3, 12.0, 0.0);
    cam.floor = Some(floor);
    let mut skel = Skeleton::new(BodyDims::from_stature(1.75));
    skel.base = Skeleton::base_for_up(floor.up);
    let mut pose = crate::body::Pose::default();
    // Root 3.5 m ahead, moved up or down the floor's normal until the
    // lower ankle is at ankle height (a translation: once is exact).
    let mut on_floor = |q: &mut [f64; NUM_DOFS]| {
        let ahead = skel.base * DVec3::Z * 3.5 - floor.up * floor.camera_height;
        skel.forward(q, &mut pose);
        let sites = std::array::from_fn(|k| skel.site(&pose, k) - root(q) + ahead);
        let lift = floor.up * (skel.dims.ankle_height - floor.lower_ankle_height(&sites));
        q[dof::TX..=dof::TZ].copy_from_slice(&(ahead + lift).to_array());
    };
    let cfg = FitConfig::default();
    for (hip, knee, lean) in [(-0.6, 1.0, 0.3), (-1.2, 1.8, 0.5), (-1.6, 2.2, 0.7)] {
        let mut squat = fit::Posture::Standing.pose();
        squat[dof::YAW] = std::f64::consts::PI;
        for (h, k) in [(dof::L_HIP, dof::L_KNEE), (dof::R_HIP, dof::R_KNEE)] {
            (squat[h], squat[k]) = (hip, knee);
        }
        squat[dof::SPINE] = lean;
        on_floor(&mut squat);
        let obs = Observation::perfect(&skel, &cam, &squat, 0.9);
        let size = obs.torso_2d().unwrap();
        let prob = Problem {
            skel: &skel,
            cam: &cam,
            obs: &obs,
            q_pred: &squat,
            use_accel: true,
            w: weights(&cfg, size, REF_DT, fit::Posture::Standing),
            floor: Some(Ground {
                floor,
                ankle_height: skel.dims.ankle_height,
                touch: [true; 2],
                hidden: [false; 2],
            }),
        };
        let mut q = squat;
        fit_by(&prob, &cfg, &mut q);
        for k in [dof::L_KNEE, dof::R_KNEE] {
            assert!((q[k] - knee).abs() < 0.1 * knee, "knee {knee}: {}", q[k]);
        }
        let spine = q[dof::SPINE];
        assert!(
            (spine - lean).abs() < 0.1 * lean + 0.05,
            "lean {lean}: {spine}"
        );
        let depth = q[dof::TZ] / squat[dof::TZ] - 1.0;
        assert!(depth.abs() < 0.025, "lean {lean}: depth off by {depth}");
    }
}

/// The car's occupants are seen from the chest up, so their legs are
/// posed by the prior alone: standing, it hung them straight under the
/// hips; seated (`fit.posture`), on the seat. Cabin seed 1 with the in-car
/// config, standing -> seated: knees 504 / 497 -> 72 / 71 mm, ankles 639 /
/// 631 -> 117 / 119; the arms no longer pulled to hang, the upper body
/// 111.1 -> 99.0 mm and the shoulder centre 9.27 -> 7.95 % of depth.
#[test]
fn seated_occupants_unseen_legs_are_posed_on_the_seat() {
    use crate::coco::{BODY_JOINTS, LEFT_ANKLE, LEFT_KNEE, RIGHT_ANKLE, RIGHT_KNEE};
    let seated = crate::sim::in_car_keys();
    assert!(seated.contains("posture = \"seated\""), "{seated}");
    let standing = seated.replace("\"seated\"", "\"standing\"");
    let cabin = Scenario::Cabin(Part::Tune);
    let (sit, _) = run(cabin, 1, &seated);
    let (stand, _) = run(cabin, 1, &standing);
    let err = |r: &crate::sim::Report, k: usize| {
        let j = BODY_JOINTS.iter().position(|&b| b == k).unwrap();
        r.joint_err_mm[j]
    };
    for k in [LEFT_KNEE, RIGHT_KNEE, LEFT_ANKLE, RIGHT_ANKLE] {
        let (a, b) = (err(&sit, k), err(&stand, k));
        assert!(
            a < 0.3 * b,
            "keypoint {k}: seated {a:.1} mm, standing {b:.1}"
        );
    }
    assert!(sit.upper_mpjpe_mm < stand.upper_mpjpe_mm, "{sit}\n{stand}");
    assert!(
        sit.shoulder_err_pct < stand.shoulder_err_pct,
        "{sit}\n{stand}"
    );
    assert!(
        sit.count_accuracy >= stand.count_accuracy - 0.005,
        "{sit}\n{stand}"
    );
}

/// A sitter seen whole, standing prior: the thighs, towards the camera,
/// were fitted at most 39 degrees forward of the trunk (true about 86):
/// past the robust kernel's width the prior outweighs the knees' and
/// ankles' keypoints. `auto` holds a person seated while both knees lie
/// about level with the hips in the image. Moves seed 1, standing ->
/// auto: the sitter 171.5 -> 116.2 mm, root 7.96 -> 4.39 % of depth; the
/// squatter 252.0 -> 220.4 mm; the kicker and the turner unchanged.
#[test]
fn a_sitter_seen_whole_is_held_seated_by_their_legs() {
    let moves = Scenario::Moves(Part::Tune);
    let (auto, _) = run(moves, 1, "");
    let (stand, _) = run(moves, 1, "[fit]\nposture = \"standing\"\n");
    let motion = |r: &crate::sim::Report, m: &str| {
        let s = scored(r, m);
        (s.mpjpe_mm, s.root_err_pct)
    };
    let (sit, sit0) = (motion(&auto, "sit"), motion(&stand, "sit"));
    assert!(sit.0 < 0.8 * sit0.0 && sit.1 < sit0.1, "{auto}\n{stand}");
    let (squat, squat0) = (motion(&auto, "crouch"), motion(&stand, "crouch"));
    assert!(squat.0 < squat0.0, "{auto}\n{stand}");
    for m in ["kick", "turn"] {
        let (a, b) = (motion(&auto, m), motion(&stand, m));
        assert!((a.0 - b.0).abs() < 1.0, "{m}: {auto}\n{stand}");
    }
    assert!(
        auto.count_accuracy >= stand.count_accuracy,
        "{auto}\n{stand}"
    );
}

/// Fits `q` from where it is, as the tracker does with config `f` (its
/// iterations and annealing, Gauss-Newton).
fn fit_by(prob: &Problem, f: &FitConfig, q: &mut [f64; NUM_DOFS]) {
    let schedule = Schedule {
        iterations: f.iterations,
        anneal: f.anneal,
    };
    fit::fit(
        prob,
        q,
        schedule,
        Solver::GaussNewton,
        &mut Workspace::default(),
    );
}

/// The report's scores of motion class `motion` (which it must hold).
fn scored<'a>(r: &'a crate::sim::Report, motion: &str) -> &'a crate::sim::eval::MotionScore {
    let found = r.per_motion.iter().find(|m| m.motion == motion);
    found.unwrap_or_else(|| panic!("no {motion} in {r}"))
}

/// [`run`] on kiosk seed `seed` (tuning part).
fn kiosk(seed: u64, extra: &str) -> (crate::sim::Report, TrackerStats) {
    run(Scenario::Kiosk(Part::Tune), seed, extra)
}

/// `scenario`'s scene `seed` through the stage with `extra` TOML appended
/// to its camera config: the evaluation and the tracker's stats.
fn run(scenario: Scenario, seed: u64, extra: &str) -> (crate::sim::Report, TrackerStats) {
    run_at(scenario, seed, 1.0, extra)
}

/// [`run`] at detector noise `noise` (0: exact keypoints).
fn run_at(
    scenario: Scenario,
    seed: u64,
    noise: f64,
    extra: &str,
) -> (crate::sim::Report, TrackerStats) {
    use crate::formats::PoseFrame;
    use crate::sim::evaluate;
    let scene = generate(scenario, seed, noise);
    let text = format!("{}\n{extra}", scene.camera_toml);
    let cfg = Config::from_toml(&text, "scene").unwrap();
    let mut stage = crate::stage::Stage::new(&cfg);
    let poses: Vec<PoseFrame> = (scene.detections.iter())
        .map(|f| stage.process(f.frame, f.t, &f.persons).clone())
        .collect();
    let stats = stage.tracker().stats;
    (evaluate(&scene.camera(), &scene.truth, &poses), stats)
}

/// A person standing 5 m before a floorless pinhole camera, facing it
/// (`yaw` 0) or turned about (`PI`), as a detector sees them; `swap`
/// swaps left and right, as a detector sometimes does.
fn standing(cam: &Camera, yaw: f64, swap: bool) -> DetPerson {
    let mut q = fit::Posture::Standing.pose();
    q[dof::TZ] = 5.0;
    q[dof::YAW] = yaw;
    detected(cam, &q, swap)
}

/// A 1.7 m person at `q` as a detector sees them (every keypoint scored
/// 0.9, raw pixels), left and right swapped if `swap`.
fn detected(cam: &Camera, q: &[f64; NUM_DOFS], swap: bool) -> DetPerson {
    let skel = Skeleton::new(BodyDims::from_stature(1.7));
    let obs = Observation::perfect(&skel, cam, q, 0.9);
    let at = |k: usize| {
        let p = cam.distort(obs.uv[k]);
        [p.x, p.y, 0.9]
    };
    DetPerson {
        score: 0.9,
        keypoints: std::array::from_fn(|k| at(if swap { MIRROR[k] } else { k })),
    }
}

/// Whether the track's left shoulder is on the image's right: facing the camera.
fn faces_the_camera(t: &Track) -> bool {
    t.sites[coco::LEFT_SHOULDER].x > t.sites[coco::RIGHT_SHOULDER].x
}

/// A tracker on a floorless 640x480 pinhole camera (f = 600 px), fed one
/// detection a frame at 30 fps.
struct Feed {
    tracker: Tracker,
    cam: Camera,
    t: f64,
}

impl Feed {
    fn new() -> Feed {
        let toml =
            "[camera]\nwidth = 640\nheight = 480\nfx = 600.0\nfy = 600.0\ncx = 320.0\ncy = 240.0\n";
        let tracker = Tracker::new(&Config::from_toml(toml, "test").unwrap());
        let cam = tracker.camera().clone();
        Feed {
            tracker,
            cam,
            t: 0.0,
        }
    }

    /// One frame showing `standing(yaw, swap)`.
    fn step(&mut self, yaw: f64, swap: bool) {
        let det = standing(&self.cam, yaw, swap);
        self.frame(&[det]);
    }

    /// One frame showing `dets`.
    fn frame(&mut self, dets: &[DetPerson]) {
        self.tracker.step(self.t, dets);
        self.t += REF_DT;
    }

    /// The one live track.
    fn live(&self) -> Track {
        let mut live = self.tracker.tracks.iter().filter(|t| t.active);
        let track = live.next().unwrap().clone();
        assert!(live.next().is_none(), "one track");
        track
    }
}

/// A standing person the detector loses in view is unlisted after
/// `death_s` and held (`hold`); seen again there, they are confirmed under
/// their id with no event. Lost for good, their `left` comes `away_s`
/// after they were last seen.
#[test]
fn a_person_lost_in_view_and_seen_again_keeps_their_id() {
    let mut feed = Feed::new();
    for _ in 0..10 {
        feed.step(0.0, false);
    }
    let id = feed.live().life.id().expect("confirmed");
    let mut events = Vec::new();
    let gap = |feed: &mut Feed, frames: usize, events: &mut Vec<Event>| {
        for _ in 0..frames {
            feed.frame(&[]);
            events.extend_from_slice(feed.tracker.events());
        }
    };
    gap(&mut feed, 15, &mut events);
    assert_eq!(feed.tracker.confirmed().count(), 0, "unlisted at death_s");
    assert!(events.is_empty(), "{events:?}");
    for _ in 0..3 {
        feed.step(0.0, false);
        events.extend_from_slice(feed.tracker.events());
    }
    let back: Vec<_> = feed.tracker.confirmed().map(|t| t.life.id()).collect();
    assert_eq!(back, [Some(id)]);
    assert!(events.is_empty(), "{events:?}");
    assert_eq!(feed.tracker.stats.come_back, 1);
    // Unlisted at 0.25 s, held until 3 s after last seen: then left.
    gap(&mut feed, 88, &mut events);
    assert!(events.is_empty(), "{events:?}");
    gap(&mut feed, 3, &mut events);
    assert_eq!(events, [Event::Left { id }]);
}

/// Kiosk tuning seeds 28 and 43: the dancer, lost behind the striker (not
/// hidden: their half-seen fits gave the track more than
/// HIDDEN_MAX_SPEED), is held while lost and coasts on at its mean
/// velocity; they stayed, and were seen again 2.3 s later 1.4 m from
/// where the hold began but 2 m from the coasted track: a new id. Taken
/// back where either lies within BACK_M, they keep their id. (Seed 28 no
/// longer serves since SIZED_MIN_KEYPOINTS: its dancer's hold began 1.55
/// m from where their new track was fitted on their return, that fit 1 m
/// too far; just outside BACK_M, one switch, the count as it was. Seed
/// 43's dancer is no longer lost since the limbs' robust acceleration
/// prior; seed 17's is, twice: without coming back 2 switches.)
#[test]
fn a_dancer_lost_in_view_and_seen_again_where_they_stood_keeps_their_id() {
    let (r, stats) = kiosk(17, "");
    assert!(stats.come_back > 0, "{stats:?}");
    assert_eq!((r.id_switches, r.duplicates), (0, 0), "{r}");
}

/// A person who turns about (here at once) is seen with left and right on
/// the other sides; the association takes that as the detector's swap and
/// fits the mirrored labels, so the track went on facing the camera. After
/// FLIP_AFTER_SWAPS such matches it is started again as labelled, under its
/// id; a detector's swap for fewer frames turns nothing.
#[test]
fn a_track_matched_swapped_frame_after_frame_turns_about() {
    let mut feed = Feed::new();
    for _ in 0..10 {
        feed.step(0.0, false);
    }
    let id = feed.live().life.id();
    assert!(id.is_some() && faces_the_camera(&feed.live()));
    // The detector's swap, FLIP_AFTER_SWAPS - 1 frames long.
    for _ in 1..FLIP_AFTER_SWAPS {
        feed.step(0.0, true);
    }
    for _ in 0..5 {
        feed.step(0.0, false);
    }
    assert!(feed.tracker.stats.swaps_fixed >= u64::from(FLIP_AFTER_SWAPS - 1));
    assert_eq!(
        feed.tracker.stats.turned_about, 0,
        "{:?}",
        feed.tracker.stats
    );
    assert!(faces_the_camera(&feed.live()));
    // Turned about.
    for n in 1..=FLIP_AFTER_SWAPS + 2 {
        feed.step(std::f64::consts::PI, false);
        let track = feed.live();
        assert_eq!(faces_the_camera(&track), n < FLIP_AFTER_SWAPS, "frame {n}");
        assert_eq!(track.life.id(), id);
    }
    assert_eq!(
        feed.tracker.stats.turned_about, 1,
        "{:?}",
        feed.tracker.stats
    );
}

/// Street seed 6 (tuning part): the runner turns 120 degrees within 0.3 s
/// (frames 68-78); the track fitted the swapped labels and faced away
/// over frames 74-164 (the runner's MPJPE 270.1 mm). Turned about after
/// FLIP_AFTER_SWAPS swapped matches, 183.5 mm. Since the knees' robust
/// prior seed 6's track follows the turn by itself (147.1 mm, no turn
/// about); seed 43's is turned about five times: 159.3 mm, without
/// (FLIP_AFTER_SWAPS 4000) 210.7 and 5 ID switches.
#[test]
fn a_runner_turning_about_is_not_tracked_facing_away() {
    let (r, stats) = run(Scenario::Street(Part::Tune), 43, "");
    assert!(stats.turned_about >= 1, "{stats:?}");
    let runner = scored(&r, "run");
    assert!(runner.mpjpe_mm < 185.0, "{r}");
    // Seed 6 had 2 duplicate person-frames before the scene hid the faces
    // of heads turned away (2026-12-20), 6 since, and 7 switches with the
    // joints' acceleration prior at half its weight; seed 43 has 4 and 1.
    assert!(r.duplicates <= 6 && r.id_switches <= 7, "{r}");
}

/// A person turned 70 degrees one way (`yaw` 1.2) and one turned as far
/// the other way (-1.2) project shoulders, hips and limbs within a few
/// pixels; their noses lie on either side of the ears. A track standing in
/// the depth mirror of its person fits the body all the same and stays
/// there (checked: with MIRROR_AFTER at 2000 it kept the mirror for 1999
/// frames). After MIRROR_AFTER matches whose nose lies clearly on
/// the other side it is started again from the detection, under its id.
#[test]
fn a_track_in_the_depth_mirror_of_its_person_is_turned_by_the_face() {
    let mut feed = Feed::new();
    for _ in 0..10 {
        feed.step(1.2, false);
    }
    let id = feed.live().life.id();
    assert!(id.is_some());
    // The side the track's nose lies on in the image, from its sites.
    let cam = feed.cam.clone();
    let side = |t: &Track| {
        let uv = |k: usize| cam.project(t.sites[k]);
        facing::nose_aside(uv(coco::NOSE), uv(coco::LEFT_EAR), uv(coco::RIGHT_EAR))
    };
    let first = side(&feed.live());
    assert!(first.abs() > 5.0, "{first}");
    for n in 1..=MIRROR_AFTER + 2 {
        feed.step(-1.2, false);
        let track = feed.live();
        let turned = side(&track) * first < 0.0;
        assert_eq!(turned, n >= MIRROR_AFTER, "frame {n}: {}", side(&track));
        assert_eq!(track.life.id(), id);
    }
    assert_eq!(feed.tracker.stats.unmirrored, 1, "{:?}", feed.tracker.stats);
}

/// Street seed 5 (tuning part): the basketball player, seen from behind,
/// turns from facing away to a profile; the track turned the other way
/// round (the depth mirror, the face hidden) and stayed there, 100-180
/// degrees off over frames 120-235, once the face was seen again too (the
/// player's MPJPE 202.5 mm). Started again by the face after MIRROR_AFTER
/// matches, it faces right from frame 200 on: 165.4 mm (154.3 mm, 6
/// switches and 3 duplicate person-frames since a track and a detection
/// left apart cost one gate in the assignment, not two: 1 before; 154.5
/// mm, 3 switches and 4 duplicates since the trunk's lean was held half
/// as firmly). Since the limbs' robust acceleration prior seed 5's player
/// is no longer mirrored; seed 46's was (104.4 mm, 158.9 without), and
/// since the walkers' floors were levelled seed 15's is: started again
/// by the face, 110.1 mm (135.9 without).
#[test]
fn a_player_tracked_in_their_depth_mirror_turns_back_by_their_face() {
    let (r, stats) = run(Scenario::Street(Part::Tune), 15, "");
    assert!(stats.unmirrored >= 1, "{stats:?}");
    let player = scored(&r, "basketball");
    assert!(player.mpjpe_mm < 130.0, "{r}");
    assert!(r.duplicates <= 4 && r.id_switches <= 6, "{r}");
}

/// A person facing the camera who moves at 2 m/s from 6 m away, not
/// where they face: straight across (90 degrees from their facing) and
/// diagonally towards the camera (60 degrees). `heading` must leave them
/// alone: with its gate at 120 degrees instead of 45 the fit was drawn
/// 0.32 and 0.17 m off in range (0.045 and 0.068 m without the rule, as
/// now).
#[test]
fn a_person_moving_aside_from_their_facing_keeps_their_range() {
    for deg in [90.0f64, 120.0] {
        // Motion direction (x, z): 90 degrees is +x, 120 turns it
        // towards the camera.
        let (sin, cos) = deg.to_radians().sin_cos();
        let at = |f: usize| {
            let d = 2.0 * REF_DT * f as f64;
            DVec3::new(-2.0 + d * sin, 0.0, 6.0 + d * cos)
        };
        let mut feed = Feed::new();
        let mut worst: f64 = 0.0;
        for f in 0..70 {
            let p = at(f);
            let mut q = fit::Posture::Standing.pose();
            (q[dof::TX], q[dof::TZ]) = (p.x, p.z);
            let det = detected(&feed.cam, &q, false);
            feed.frame(&[det]);
            let t = feed.live();
            let range = |v: DVec3| v.with_y(0.0).length();
            worst = worst.max((range(root(&t.q)) - range(p)).abs());
        }
        assert!(worst < 0.1, "{deg} degrees: range off by {worst} m");
    }
}
