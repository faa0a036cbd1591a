//! A track without its own detection: hidden behind someone nearer
//! (`hidden`, `occluder`), given a second chance at a detection over its
//! predicted box as its person comes out, or whenever the gated assignment
//! missed it (`second_chance`), coasting at
//! its mean velocity across the line of sight (`coast`, `hide_velocity`),
//! and held, uncounted, once gone out of view or lost in view, in case its
//! person comes back (`hold`); the radius within which a candidate born
//! out from behind someone is the hidden person (`come_out_radius`), and
//! whether a person stays in place (`in_place`).

use super::*;

/// A coasting track whose projection keeps fewer sites in the image has
/// gone out of view (`coast`).
pub(super) const MIN_SITES_IN_VIEW: usize = 5;
/// A confirmed track that the gated assignment left unmatched may still
/// take an unassigned detection over its predicted box (half of the
/// smaller box or more) costing up to this many gates: the person coming
/// out from behind someone nearer, or a dancer, a bender whose pose moved
/// faster than the prediction. Until 2026-12-25 only for a track hidden
/// behind someone: in kiosk tuning seed 192 a track missed by the gate in
/// the open went uncounted and its person was born again (count 0.95, 2
/// switches, 13 duplicate person-frames). For every confirmed track listed
/// (tuning part, count / ID switches / duplicates), with
/// SECOND_CHANCE_SIZE_RATIO: kiosk 1-48 0.982 / 1 / 1 -> 0.982 / 0 / 0,
/// 49-96 0.987 / 1 / 2 -> 0.986 / 1 / 2, 97-192 0.983 / 9 / 27 -> 0.984 /
/// 3 / 8; street 1-48 0.968 / 43 / 45 -> 0.968 / 43 / 46; every other
/// tuning scene within 0.001 (cabin with the default config identical).
pub(super) const SECOND_CHANCE_GATES: f64 = 2.5;
/// A listed track's second chance takes only a detection whose 2D size
/// (`init::person_size_2d`) lies within this factor of the track's
/// predicted torso: one drifted in depth is left to `refind`, which fits
/// it afresh (before, `tracker_tests.rs`' drifted track, put at 9.5 m for
/// 5.0, stayed at 9.2). Measured with the second chance before `refind`
/// (tuning part, count / ID switches / duplicates; kiosk 1-48, 49-96,
/// 97-192): without a bound 0.982 / 0 / 0, 0.988 / 1 / 9, 0.984 / 1 / 9;
/// at 1.3 0.982 / 0 / 0, 0.985 / 2 / 4, 0.984 / 3 / 8; at 1.6 0.982 / 0 /
/// 0, 0.986 / 1 / 2, 0.984 / 3 / 8 (street 1-48 0.968 / 43 / 46 at each);
/// with `refind` first instead 0.982 / 0 / 0, 0.987 / 1 / 2, 0.984 / 7 /
/// 28.
pub(super) const SECOND_CHANCE_SIZE_RATIO: f64 = 1.6;
/// A track moving faster than this (m/s) is not kept while hidden: a
/// walker's or a runner's path behind someone is not its prediction's (they
/// turn, stop, come out elsewhere), and a kept track would double them.
pub(super) const HIDDEN_MAX_SPEED: f64 = 1.5;
/// A person whose root has stayed this close to its mean position, on
/// average over IN_PLACE_S, m, for IN_PLACE_MIN_S or longer, stays in place
/// (`in_place`): they dance, punch, kick or play on the spot, and are
/// hidden behind someone nearer at any speed. Their fits from the few
/// keypoints left to see as they go behind someone give them speeds they do
/// not have (kiosk tuning seed 28: a dancer going behind the striker at
/// 0.8 m/s, fitted at 1.9 from 6-11 keypoints, was not hidden, died at
/// `death_s`, uncounted for 2.3 s and born again with a new id, count
/// 0.80; street seed 39: a basketball player behind the jumper for 3.6 s,
/// fitted at 1.7 m/s, the same, count 0.68). Chosen on the tuning part
/// (48 street and kiosk seeds, kiosk 49-96): street count / ID switches /
/// duplicates 0.961 / 46 / 46, kiosk 0.977 / 2 / 3, kiosk 49-96 0.978 / 4
/// / 1 without; at 0.4 m 0.961 / 46 / 46, 0.981 / 1 / 2, 0.987 / 3 / 2; at
/// 0.5 0.968 / 45 / 46, 0.982 / 1 / 1, 0.987 / 1 / 2; at 0.6 0.968 / 43 /
/// 45, 0.982 / 1 / 1, 0.987 / 1 / 2; at 0.8 street 0.969 / 42 / 52; at 1.0
/// 0.970 / 44 / 75. Any track within 1 m of its mean position instead (its
/// current distance, not the mean one): runners' roots 4.44 -> 4.69 %.
pub(super) const IN_PLACE_ROAM_M: f64 = 0.6;
/// How long a track's mean position must have run before it may count as
/// in place (s): a new track's mean is where it is. At 1 s street
/// duplicates 45 -> 152 (walkers and runners hidden as if in place); 3 s
/// as 2 s but for the kiosk (duplicates 1 -> 2).
pub(super) const IN_PLACE_MIN_S: f64 = 2.0;
/// A track whose mean speed (HIDDEN_VELOCITY_S) is below this, m/s, is
/// hidden while any of its predicted box lies under a nearer person's
/// detection: once hidden, or once its mean velocity has run
/// HIDDEN_VELOCITY_S (a new track's mean is nought); anyone else needs
/// half of it under. A still
/// person's cover comes and goes with the box of the one before them: in
/// the cabin with the default config (seed 4) a rear passenger's hidden
/// track, moving 3 cm/s, was no longer hidden once the front passenger's
/// detection covered a little less than half of it, and died at
/// `death_s`, the passenger uncounted for the last 2.7 s. Walkers are left
/// to the half: for every hidden track alike, 24 tuning seeds, street
/// duplicates went 129 -> 199 (a quarter covered) and 228 (any), kept past
/// where the walkers came out. Measured at 0.1 and 0.2 m/s. Until
/// 2026-12-25 only for a track hidden already: one hit between misses (a
/// rear passenger matched once from a few keypoints) ended that, and the
/// next miss needed half covered (cabin seed 19, default config: the rear
/// passenger, missed in the open under the front one's box, was lost and
/// uncounted for 2.1 s; in-car seed 5 one born again, 15 duplicate
/// person-frames). Tuning part, count / ID switches / duplicates: cabin
/// default config 0.832 / 0 / 0 -> 0.839 / 0 / 0, in-car 0.9895 / 1 / 18
/// -> 0.9895 / 0 / 3, kiosk 49-96 0.9856 / 1 / 2 -> 0.9855 / 1 / 1,
/// approach 0.939 -> 0.940, every other scene within 0.0001 or identical.
/// Without the least age (any track still by its mean), street 1-48
/// duplicates 46 -> 48: a new track's mean velocity is nought.
pub(super) const HIDDEN_STILL_SPEED: f64 = 0.2;
/// A standing candidate confirmed with its root within `come_out_radius`
/// of the predicted root of a standing track hidden behind someone else is
/// that track's person, come out from behind them where the prediction did
/// not go (`starts.rs`' `whose`), and takes the hidden track's id. This is
/// the radius near the camera (m). Found on
/// the held-out kiosk's seed 105 (a dancer who crossed behind the striker
/// and stopped there was predicted on past them, and born again beside the
/// hidden track when they came out); chosen on the tuning part alone, 24
/// seeds: at 0.5, 0.75, 1 and 1.5 m street duplicates 140 -> 129, 129,
/// 116, 111 person-frames, the kiosk's with exact keypoints 42 -> 0 at
/// each; from 0.75 m on, a rear passenger getting into the car (default
/// config, so no seat seen) took the id of the one beside them, hidden
/// behind the driver (cabin seed 18, count 0.73 -> 0.42). Seated people
/// are left out for the same reason.
pub(super) const COME_OUT_M: f64 = 0.5;
/// Farther away the come-out radius is this share of the hidden track's
/// depth, up to COME_OUT_MAX_M: a new track's first fits and a hidden
/// one's prediction both err in proportion to depth (a root error of 3-6 %
/// of depth while seen, more while hidden). In street tuning seed 24 a
/// walker hidden behind two people at 5.3 m came out 0.6 m from the hidden
/// track's prediction and was born again, the hidden track living on for
/// 20 frames beside the others (20 duplicate person-frames). Chosen on the
/// tuning part (street and kiosk 48 seeds, street and kiosk with exact
/// keypoints 24, moves, cabin with the default and the in-car config,
/// approach, crossing, crowds 24; `mocapd fit` and `eval` per seed), street
/// count / ID switches / duplicates: 0.5 m alone 0.958 / 99 / 103 (exact
/// 0.969 / 30 / 70); a share of 0.15: 0.957 / 98 / 82; 0.2 and 0.25: 0.957
/// / 96 / 76 (exact 0.973 / 28 / 29), the same capped at 1 or 1.2 m; 0.3:
/// 0.957 / 98 / 76; the radius growing from 0.5 m at 1 or 2 m/s over the
/// time hidden (up to 0.2 of depth): 98 / 102, 97 / 99. Every other scene
/// identical at each. The cap keeps a far person's radius to what a
/// walker covers in a second of being hidden.
pub(super) const COME_OUT_DEPTH_SHARE: f64 = 0.2;
pub(super) const COME_OUT_MAX_M: f64 = 1.0;

impl Tracker {
    /// Gives each confirmed track the gated assignment left unmatched, hidden
    /// behind someone since its last hit (`hidden`) or else listed, the
    /// unassigned detection over its predicted box that costs least, if
    /// within SECOND_CHANCE_GATES gates (and for a listed track within
    /// SECOND_CHANCE_SIZE_RATIO of its predicted size); the nearest tracks
    /// choose first.
    pub(super) fn second_chance(&mut self, nd: usize, hidden: bool) {
        let gate = SECOND_CHANCE_GATES * self.track_cfg.gate;
        let mut waiting = std::mem::take(&mut self.waiting);
        waiting.clear();
        waiting.extend((0..self.tracks.len()).filter(|&i| {
            let t = &self.tracks[i];
            let which = if hidden {
                t.hidden_by.is_some()
            } else {
                t.hidden_by.is_none() && !t.away
            };
            t.active && t.life.is_confirmed() && which && self.row_match[i].is_none()
        }));
        waiting
            .sort_unstable_by(|&a, &b| depth(&self.tracks[a]).total_cmp(&depth(&self.tracks[b])));
        for &i in &waiting {
            let Some(pred) = predicted_box(&self.tracks[i]) else {
                continue;
            };
            let size = self.tracks[i].pred_size;
            let sized = |j: usize| {
                hidden || {
                    let r = init::person_size_2d(&self.obs[j]) / size;
                    (1.0 / SECOND_CHANCE_SIZE_RATIO..SECOND_CHANCE_SIZE_RATIO).contains(&r)
                }
            };
            let best = (0..nd)
                .filter(|&j| !self.det_taken[j] && self.covers(j, pred, 0.5) && sized(j))
                .map(|j| (j, self.cost[i * nd + j]))
                .filter(|&(_, c)| c <= gate)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((j, _)) = best {
                self.row_match[i] = Some(j);
                self.det_taken[j] = true;
                self.stats.second_chances += 1;
            }
        }
        self.waiting = waiting;
    }

    /// Whether detection `j`'s seen box and `area` overlap by `share` of
    /// the smaller one or more (0: at all).
    pub(super) fn covers(&self, j: usize, area: (DVec2, DVec2), share: f64) -> bool {
        init::seen_box(&self.obs[j]).is_some_and(|b| coco::boxes_overlap(area, b, share))
    }

    /// The track confirmed track `i` is hidden behind, if it is: its
    /// predicted box lies half or more under the detection of that nearer
    /// track matched this frame (any of it, for a still track:
    /// HIDDEN_STILL_SPEED), and it moves slowly enough
    /// (HIDDEN_MAX_SPEED) or stays in place (`in_place`) for its prediction
    /// to hold while hidden. Never with `occlusion_s = 0`.
    pub(super) fn hidden(&self, i: usize) -> Option<usize> {
        let me = &self.tracks[i];
        if !(me.active && me.life.is_confirmed() && !me.away) || self.track_cfg.occlusion_s <= 0.0 {
            return None;
        }
        let speed = root(&me.vel).length();
        predicted_box(me)
            .filter(|_| speed < HIDDEN_MAX_SPEED || in_place(me))
            .and_then(|pred| {
                // A still person is hidden while any of them is covered
                // (HIDDEN_STILL_SPEED), once their mean velocity tells.
                let still = me.vel_mean.length() < HIDDEN_STILL_SPEED
                    && (me.hidden_by.is_some() || me.home_s >= HIDDEN_VELOCITY_S);
                self.occluder(i, pred, if still { 0.0 } else { 0.5 })
            })
    }

    /// A track nearer than track `i`, matched this frame, whose detection
    /// covers `area` by `share` (`covers`).
    pub(super) fn occluder(&self, i: usize, area: (DVec2, DVec2), share: f64) -> Option<usize> {
        let me = &self.tracks[i];
        (0..self.tracks.len()).find(|&k| {
            let (o, Some(j)) = (&self.tracks[k], self.row_match[k]) else {
                return false;
            };
            k != i && o.active && depth(o) < depth(me) && self.covers(j, area, share)
        })
    }

    /// No detection for track `i`: it moves on at its root's velocity (a
    /// person walking out of view leaves it), or `hidden` behind someone
    /// nearer at its mean velocity across the line of sight
    /// (`hide_velocity`), limbs held; it ends once it left the image.
    pub(super) fn coast(&mut self, i: usize, hidden: Option<usize>) -> Option<Event> {
        let t = &mut self.tracks[i];
        t.in_clear = false;
        if hidden.is_some() {
            hide_velocity(t, self.dt);
        }
        let mut q = t.q;
        q[dof::TX..=dof::TZ].copy_from_slice(&t.q_pred[dof::TX..=dof::TZ]);
        t.skel.forward(&q, &mut self.ws.pose);
        commit(&self.cam, t, q, &self.ws.pose, self.dt);
        t.conf = [0.0; NUM_KEYPOINTS];
        let hold =
            t.life.is_confirmed() && t.posture == Posture::Standing && self.track_cfg.away_s > 0.0;
        let gone = !init::sites_in_image(&self.cam, &t.sites, MIN_SITES_IN_VIEW);
        if gone || t.away {
            // Gone out of view, or held already: a standing confirmed
            // person is held (frozen where they went, if gone), uncounted,
            // in case they come back (`whose`); anyone else has left.
            if !hold {
                return t.life.force_delete();
            }
            if gone {
                t.vel = [0.0; NUM_DOFS];
                t.vel_mean = DVec3::ZERO;
                t.lost_in_view = false;
            }
            return self.hold(i);
        }
        if hidden.is_some() {
            self.stats.hidden += 1;
            t.hidden_by = hidden;
            return t.life.on_hidden(self.dt, &self.life);
        }
        let mut probe = t.life;
        let ev = probe.on_miss(self.dt, &self.life);
        if ev.is_some() && hold {
            // Lost in view past `death_s`: held the same way (`hold`),
            // coasting on at its mean velocity, limbs still.
            let v = t.vel_mean;
            t.vel = [0.0; NUM_DOFS];
            t.vel[dof::TX..=dof::TZ].copy_from_slice(&v.to_array());
            t.lost_in_view = true;
            return self.hold(i);
        }
        t.life = probe;
        ev
    }

    /// Holds track `i`, unlisted and uncounted, until `away_s` after its
    /// last hit in case its person comes back (`whose`): one gone out of
    /// view, and one missed in view for `death_s` while not hidden behind
    /// anyone (a runner too fast to count as hidden, a detector's lapse),
    /// which was deleted there before. That second case, 48 tuning seeds:
    /// street ID switches 141 -> 130 (exact keypoints 113 -> 107), kiosk
    /// 10 -> 7 (8 -> 5), every other figure identical (both held for
    /// `occlusion_s`, 1.5 s, then). Held for 1.5, 2, 3, 4 and 6 s instead
    /// (48 tuning seeds): street ID switches 130, 120, 108, 102, 95, every
    /// count and duplicate identical (a held track is never listed); the
    /// longer, the later a `left` event, so the default is 3 s.
    pub(super) fn hold(&mut self, i: usize) -> Option<Event> {
        let t = &mut self.tracks[i];
        if !t.away {
            t.held_at = root(&t.q);
        }
        t.away = true;
        t.in_view = false;
        t.hidden_by = None;
        self.stats.away += 1;
        t.life.on_away(self.dt, &self.life)
    }
}

/// How far from hidden track `t`'s predicted root a person who comes out
/// from behind someone may be confirmed and still be them (COME_OUT_M,
/// COME_OUT_DEPTH_SHARE, COME_OUT_MAX_M), m.
pub(super) fn come_out_radius(t: &Track) -> f64 {
    (COME_OUT_DEPTH_SHARE * depth(t)).clamp(COME_OUT_M, COME_OUT_MAX_M)
}

/// A hidden track moves on at its mean velocity (HIDDEN_VELOCITY_S) without
/// the part along its line of sight; so does its prediction `dt` on.
pub(super) fn hide_velocity(t: &mut Track, dt: f64) {
    let at = root(&t.q);
    let ray = at.normalize_or_zero();
    t.vel_mean -= ray * t.vel_mean.dot(ray);
    for (a, v) in t.vel_mean.to_array().into_iter().enumerate() {
        t.vel[dof::TX + a] = v;
        t.q_pred[dof::TX + a] = at[a] + v * dt;
    }
}

/// Whether track `t`'s person stays in place: its root has stayed within
/// IN_PLACE_ROAM_M of its mean position, on average, for IN_PLACE_MIN_S or
/// longer.
pub(super) fn in_place(t: &Track) -> bool {
    t.home_s >= IN_PLACE_MIN_S && t.roam < IN_PLACE_ROAM_M
}
