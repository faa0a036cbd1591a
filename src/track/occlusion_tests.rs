//! The tracker's tests of occlusion and re-identification: a person hidden
//! behind another and the velocity they coast at, coming out where the
//! hidden track's prediction did not go and the radius that allows, a
//! person hiding someone not taken for them, a drifted track found again
//! (and not from guesses), the velocity's decay behind someone, people
//! in place hidden at any speed, second chances for a person the gate
//! missed in the open, dancers found again rather than doubled, runners
//! behind someone followed in depth, and people lost in view and seen
//! again. Helpers shared with the other tracker tests are in
//! `tracker_tests.rs`.

use super::starts::Kind;
use super::tests::{detected, kiosk, run, run_at, scored, Feed};
use super::*;
use crate::sim::{generate, Part, Scenario};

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

/// Kiosk seed 192 (tuning part): a track the gated assignment missed in
/// the open had no second chance, which was for tracks hidden behind
/// someone alone: its person went uncounted and was born again (count
/// 0.95, 2 switches, 13 duplicate person-frames). Any listed confirmed
/// track now has it.
#[test]
fn a_person_the_gate_missed_in_the_open_takes_their_second_chance() {
    let (r, stats) = kiosk(192, "");
    assert!(stats.second_chances > 0, "{stats:?}");
    assert_eq!((r.id_switches, r.duplicates), (0, 0), "{r}");
    assert!(r.count_accuracy >= 0.98, "{r}");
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

/// A person swaying on the spot stays in place (`in_place`) once their
/// mean position has run IN_PLACE_MIN_S, whatever their speed of the
/// moment; a walker does not, nor someone just found.
#[test]
fn a_dancer_on_the_spot_stays_in_place_a_walker_does_not() {
    let scene = generate(Scenario::Walk, 1, 0.0);
    let cfg = Config::from_toml(&scene.camera_toml, "scene").unwrap();
    let cam = Camera::from_config(&cfg.camera);
    let blank = Tracker::new(&cfg).tracks[0].clone();
    let follow = |path: &dyn Fn(f64) -> DVec3, secs: f64| {
        let (mut t, mut pose) = (blank.clone(), Pose::default());
        for f in 0..(secs / REF_DT).round() as usize {
            let mut q = t.q;
            q[dof::TX..=dof::TZ].copy_from_slice(&path(f as f64 * REF_DT).to_array());
            t.skel.forward(&q, &mut pose);
            commit(&cam, &mut t, q, &pose, REF_DT);
        }
        t
    };
    // Swaying 0.4 m either side, at up to 1.9 m/s, 3 m away; followed
    // for 3.3 s, to a moment of full speed.
    let sway = |s: f64| DVec3::new(0.4 * (4.7 * s).sin(), 0.0, 3.0);
    let dancer = follow(&sway, 5.0 * std::f64::consts::PI / 4.7);
    assert!(in_place(&dancer), "roam {}", dancer.roam);
    assert!(root(&dancer.vel).length() > HIDDEN_MAX_SPEED);
    assert!(!in_place(&follow(&sway, 1.5)));
    let walk = |s: f64| DVec3::new(-2.0 + 1.3 * s, 0.0, 4.0);
    let walker = follow(&walk, 3.0);
    assert!(!in_place(&walker), "roam {}", walker.roam);
}

/// Kiosk seed 28 (tuning part): the dancer going behind the striker, fitted
/// from 6-11 keypoints at 1.9 m/s (0.8 true), was too fast to be hidden,
/// died at `death_s`, went uncounted for 2.3 s and was born again with a
/// new id (count 0.80, one switch). Dancing in place (`in_place`), they are
/// hidden at any speed and kept.
#[test]
fn a_dancer_fitted_fast_behind_the_striker_is_kept_as_they_dance_in_place() {
    let (r, stats) = kiosk(28, "");
    assert!(stats.hidden > 10, "{stats:?}");
    assert_eq!((r.id_switches, r.duplicates), (0, 0), "{r}");
    assert!(r.count_accuracy >= 0.98, "{r}");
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
    unmatched(tr, hidden, Some(near), at);
    assert_eq!(tr.whose(near), None, "hidden behind them: not them");
    let other = (0..tr.tracks.len()).find(|k| !live.contains(k)).unwrap();
    unmatched(tr, hidden, Some(other), at);
    assert_eq!(tr.whose(near), Some((hidden, Kind::Hidden)), "come out");
}

/// A standing candidate confirmed beside a track missed but not hidden is
/// that track's person, who outran it (`outran`): a runner faster than
/// HIDDEN_MAX_SPEED behind someone is not held by prediction, their track
/// coasts and lags, and they were born again beside it (street tuning
/// seed 22: the runner came out 75 px, under 2 torso lengths, from their
/// coasting track at 7.6 m; born again at 6.8 m). Within OUTRUN_TORSOS
/// of the track's predicted 2D torso length and REFIND_DEPTH_RATIO of its
/// depth, not beyond either.
#[test]
fn a_person_who_outran_their_track_keeps_its_id() {
    assert!(
        taken_for(Kind::Missed, 6.0, 0.5, 1.0),
        "0.5 m beside at 6 m: a torso length"
    );
    assert!(
        taken_for(Kind::Missed, 6.0, 1.2, 1.2),
        "1.2 m beside, 1.2 times as deep"
    );
    assert!(
        !taken_for(Kind::Missed, 6.0, 2.5, 1.0),
        "2.5 m beside: five torso lengths"
    );
    assert!(
        !taken_for(Kind::Missed, 6.0, 0.0, 2.5),
        "on the same ray, 2.5 times as deep"
    );
}

/// Pose `q` moved `off` m to the side, then `ratio` times as deep along
/// its new ray.
fn beside(mut q: [f64; NUM_DOFS], off: f64, ratio: f64) -> [f64; NUM_DOFS] {
    q[dof::TX] += off;
    for d in [dof::TX, dof::TY, dof::TZ] {
        q[d] *= ratio;
    }
    q
}

/// Track `k` unmatched this frame, predicted at `q`, hidden behind the
/// track in slot `behind` if any.
fn unmatched(tr: &mut Tracker, k: usize, behind: Option<usize>, q: [f64; NUM_DOFS]) {
    tr.tracks[k].q_pred = q;
    (tr.row_match[k], tr.refound[k]) = (None, None);
    (tr.tracks[k].hidden_by, tr.hidden_now[k]) = (behind, behind);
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

/// A hidden track whose depth drifted behind someone is its person's come
/// out beside it across the line of sight (`across`): 0.6 m beside at 6 m,
/// the track predicted 1.5 times as deep (3 m off in depth; 0.9 m beside
/// at its 9 m, within its 1 m come-out radius), is them; 1.2 m beside is
/// not, nor 2.5 times as deep.
#[test]
fn a_hidden_track_drifted_in_depth_is_its_person_come_out_beside_it() {
    assert!(
        taken_for(Kind::Hidden, 6.0, 0.6, 1.5),
        "0.6 m beside, 1.5 times as deep"
    );
    assert!(!taken_for(Kind::Hidden, 6.0, 1.2, 1.5), "1.2 m beside");
    assert!(!taken_for(Kind::Hidden, 6.0, 0.0, 2.5), "2.5 times as deep");
}

/// Two people tracked at depth `z`, one then unmatched and predicted
/// `off` m beside the other, `ratio` times as deep along that ray
/// (`beside`): hidden behind a third slot (`Kind::Hidden`), or missed and
/// not hidden (`Kind::Missed`), or held there after it was lost in view
/// (`Kind::Held`). Whether the other is taken for them (and for nobody
/// else, nor as another kind).
fn taken_for(kind: Kind, z: f64, off: f64, ratio: f64) -> bool {
    taken(kind, true, z, off, ratio)
}

/// [`taken_for`], a held track held after it was lost in view or, if not
/// `lost_in_view`, after it went out of view.
fn taken(kind: Kind, lost_in_view: bool, z: f64, off: f64, ratio: f64) -> bool {
    let (mut feed, live) = two_tracked(z, 0.3 * z);
    let tr = &mut feed.tracker;
    let (them, near) = (live[0], live[1]);
    let at = beside(tr.tracks[near].q, off, ratio);
    match kind {
        Kind::Hidden => {
            let other = (0..tr.tracks.len()).find(|k| !live.contains(k)).unwrap();
            unmatched(tr, them, Some(other), at);
        }
        Kind::Missed => {
            unmatched(tr, them, None, at);
            let params = tr.life;
            let _ = tr.tracks[them].life.on_miss(REF_DT, &params);
        }
        Kind::Held => {
            unmatched(tr, them, None, at);
            let t = &mut tr.tracks[them];
            (t.q, t.held_at, t.away, t.lost_in_view) = (at, root(&at), true, lost_in_view);
        }
    }
    let whose = tr.whose(near);
    assert!(whose.is_none() || whose == Some((them, kind)), "{whose:?}");
    whose.is_some()
}

/// The come-out radius grows with depth (`come_out_radius`): 0.8 m from a
/// hidden track's prediction is them come out at 6 m (street tuning seed
/// 24's walker came out 0.6 m from it at 5.3 m and was born again), not
/// at 2 m, where 0.5 m still is; beyond the cap (1 m) nobody is.
#[test]
fn the_come_out_radius_grows_with_depth() {
    assert!(taken_for(Kind::Hidden, 6.0, 0.8, 1.0), "0.8 m at 6 m");
    assert!(!taken_for(Kind::Hidden, 6.0, 1.1, 1.0), "1.1 m at 6 m");
    assert!(!taken_for(Kind::Hidden, 2.0, 0.8, 1.0), "0.8 m at 2 m");
    assert!(taken_for(Kind::Hidden, 2.0, 0.45, 1.0), "0.45 m at 2 m");
    assert!(
        !taken_for(Kind::Hidden, 9.0, 1.1, 1.0),
        "1.1 m at 9 m: the cap"
    );
}

/// People who go out of view at the image's edge and come back (street
/// seed 31, tuning part: three returns; seed 48's five until performers
/// kept apart, seed 12's three until the walkers' floors were levelled)
/// are confirmed again under their ids (`whose`) where they return within
/// `away_s` of leaving: no ID switch where each return was one (3); no
/// duplicates. With `away_s = 0` nobody is held.
#[test]
fn a_person_come_back_into_view_keeps_their_id() {
    let (r, stats) = run(Scenario::Street(Part::Tune), 31, "");
    assert!(stats.come_back > 0 && stats.away > 0, "{stats:?}");
    assert!(r.id_switches <= 1 && r.duplicates == 0, "{r}");
    let (r, stats) = run(
        Scenario::Street(Part::Tune),
        31,
        "[tracking]\naway_s = 0.0\n",
    );
    assert_eq!((stats.come_back, stats.away), (0, 0), "{stats:?}");
    assert!(r.id_switches >= 3, "{r}");
}

/// A person lost in view who outran their held track is taken back
/// beyond BACK_M (`whose`): within HELD_OUTRUN_TORSOS (6) of the track in
/// the image, REFIND_DEPTH_RATIO in depth. 1.2 m beside the held track at
/// 6 m, 1.2 times as deep (2.2 m from it), is them, and so is 2.5 m
/// beside (five torso lengths); held gone out of view, where a stranger
/// may enter, neither is; 4 m beside (eight) is nobody's. Street tuning
/// seed 48: a runner behind a walker, too fast to count as hidden, lost
/// with their track 3 m too deep and held, came out 4.7 m from where the
/// hold began, a new id (one switch) until held tracks lost in view took
/// back who outran them; seed 30: a runner who turned back unseen behind
/// a walker came out beyond OUTRUN_TORSOS of the coasted track (one
/// switch until HELD_OUTRUN_TORSOS).
#[test]
fn a_runner_who_outran_their_held_track_keeps_its_id() {
    // (lost in view, metres beside, times as deep, taken, what)
    let cases = [
        (
            true,
            1.2,
            1.2,
            true,
            "lost in view: 1.2 m beside, 1.2 times as deep",
        ),
        (
            false,
            1.2,
            1.2,
            false,
            "gone out of view: 1.2 m beside, 1.2 times as deep",
        ),
        (true, 2.5, 1.0, true, "lost in view: 2.5 m beside"),
        (false, 2.5, 1.0, false, "gone out of view: 2.5 m beside"),
        (true, 4.0, 1.0, false, "lost in view: 4 m beside"),
    ];
    for (lost_in_view, beside, deeper, expected, what) in cases {
        assert_eq!(
            taken(Kind::Held, lost_in_view, 6.0, beside, deeper),
            expected,
            "{what}"
        );
    }
    for seed in [48, 30] {
        let (r, stats) = run(Scenario::Street(Part::Tune), seed, "");
        assert!(stats.come_back > 0, "seed {seed}: {stats:?}");
        assert_eq!(r.id_switches, 0, "seed {seed}: {r}");
    }
}

/// A track folded along the line of sight is gated at its torso's length
/// at its depth (GATE_UPRIGHT_SHARE): kiosk tuning seed 105's dancer,
/// fitted leaning back 0.5 m too high, predicted a 10-14 px torso (true
/// about 40), their own detection missed the gate and a second track was
/// born beside them (one switch, 5 duplicate person-frames, count 0.978).
#[test]
fn a_folded_track_is_gated_at_its_torsos_length() {
    let (r, _) = kiosk(105, "");
    assert_eq!((r.id_switches, r.duplicates), (0, 0), "{r}");
    assert!(r.count_accuracy >= 0.99, "{r}");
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

/// A still person missed under a nearer person's box is hidden under any
/// cover, not only once hidden (HIDDEN_STILL_SPEED): in the cabin with the
/// default config (tuning seed 19) a rear passenger missed in the open
/// under the front one's box was lost, uncounted for 2.1 s (count 0.731);
/// with the in-car config (seed 5) one was born again (one switch, 15
/// duplicate person-frames).
#[test]
fn a_still_person_missed_under_someone_is_hidden_under_any_cover() {
    let (r, stats) = run(Scenario::Cabin(Part::Tune), 19, "");
    assert!(stats.hidden > 0, "{stats:?}");
    assert!(r.count_accuracy >= 0.85 && r.id_switches == 0, "{r}");
    let (r, _) = run(Scenario::Cabin(Part::Tune), 5, &crate::sim::in_car_keys());
    assert_eq!((r.id_switches, r.duplicates), (0, 0), "{r}");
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
/// Seed 67 holds two refinds, the dancer's track drifted to 6.4-6.7 m
/// (true 4.3): without them (REFIND_MIN_KEYPOINTS out of reach) one switch
/// and 43 duplicate person-frames, count 0.875; with them none, 0.994.
/// Seed 21 held one until still people were hidden under any cover
/// (HIDDEN_STILL_SPEED, 2026-12-25), seed 18 before the limbs' robust
/// acceleration prior.
#[test]
fn a_dancer_behind_the_striker_is_found_again_not_doubled() {
    for (seed, switches, refinds) in [(67, 0, true), (7, 0, false), (12, 0, false)] {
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
/// dancer is no longer lost (no refind, no switch, count 0.992), and since
/// the learned prior weighs people from 12 keypoints with their legs seen
/// neither is seed 16's; seed 65 held such a refind (with REFIND_COVER at
/// 0.5 its dancer was not taken back: count 0.942, 2 duplicate
/// person-frames), until the limbs' twists were held more loosely
/// (LIMB_TWIST_PRIOR, 2026-12-24): its dancer is no longer lost. Seed 90
/// then held two refinds (none at 0.5), until every listed track had a
/// second chance (2026-12-25): its dancer is taken back by it. Seed 53
/// makes two refinds from 0.4 on and none at 0.5, so the test holds it to
/// the mechanism and to its outcome.
#[test]
fn a_dancer_come_out_with_arms_out_is_found_again_not_doubled() {
    let (r, stats) = kiosk(53, "");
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

/// Street seed 28 (tuning part): the runner, turning towards the camera
/// behind a nearer person and seen from up to 12 keypoints, was fitted where
/// the track had been (at 9.4 s 11.1 m against the true 7.3) and the fit's
/// own depths gave the track no speed towards the camera (their root 11.6
/// % of depth off). Their size in the image moves their depth (`sizing`):
/// within 0.4 m there, 5.1 %.
#[test]
fn a_runner_closing_in_behind_someone_is_fitted_at_their_size() {
    let (r, _) = run(Scenario::Street(Part::Tune), 28, "");
    let runner = scored(&r, "run");
    assert!(runner.root_err_pct < 8.0, "{r}");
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
/// prior; seed 17's was, twice, until the learned prior weighed people
/// from 12 keypoints with their legs seen; seed 18's was, until every
/// listed track had a second chance (2026-12-25); seed 98's was, until a
/// folded track was gated at its torso's length (GATE_UPRIGHT_SHARE,
/// 2026-12-25); seed 49's is, and with BACK_M and HELD_OUTRUN_TORSOS at 0
/// is not taken back: one switch.)
#[test]
fn a_dancer_lost_in_view_and_seen_again_where_they_stood_keeps_their_id() {
    let (r, stats) = kiosk(49, "");
    assert!(stats.come_back > 0, "{stats:?}");
    assert_eq!((r.id_switches, r.duplicates), (0, 0), "{r}");
}
