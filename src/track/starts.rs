//! Starting a skeleton from one detection: a new candidate from a
//! detection no track took (a birth), and a confirmed track found again
//! (`refind`): the person is where the track's predicted box lies, but the
//! track's depth or posture drifted beyond the association gate, so it
//! starts afresh from the detection under its own id rather than a second
//! track being born over the person; and a track started again facing
//! about (`restart`, after a run of left-right swapped matches) or out of
//! the depth mirror of its person (after a run of matches whose nose lies
//! on the other side). All fit the same way (`fresh_pose`). A candidate
//! confirmed where a hidden track stands, beside one missed (whose person
//! outran it), or where a held one (gone out of view, or lost in view)
//! lies, takes that track's id (`life_hit`): its person come out from
//! behind someone, ahead of their track, or back.

use super::*;

/// A track found again keeps its fresh fit only if the fit's depth lies
/// within this factor of its placement's and of the track's own depth:
/// the anchor of a partly seen person can be metres off (a rear passenger's
/// torso half under the front seat placed them at 12 m instead of 1.9), and
/// the track then coasts on as missed.
const REFIND_DEPTH_RATIO: f64 = 2.0;

/// The share of the smaller box by which a detection must overlap a
/// track's predicted box for `refind` to try it. A hidden track's
/// predicted box holds its limbs still, while its person's detection
/// spans their arms: kiosk tuning seed 36, the dancer come out from behind
/// the striker with arms out covered 0.47 of the box, was refused, and a
/// second track was born on them (10 duplicate person-frames). Chosen on
/// the tuning part, 48 seeds: kiosk ID switches and duplicates 7 / 17 at
/// 0.5, 4 / 1 at 0.4, 5 / 1 at 0.3 down to 0.05; at 0.4 every other
/// scene's row identical (the dancers' MPJPE 200.4 -> 200.1 mm). Lower,
/// the street gained (at 0.1 duplicates 198 -> 155) but the cabin lost
/// (0.3: default config 2 -> 3 switches, 0 -> 6 duplicates; 0.1: the
/// in-car config's duplicates 56 -> 174, not traced), and kiosk seed 38's
/// hidden dancer was restarted at 8.5 m from a detection barely over
/// their box (true 5.8 m).
const REFIND_COVER: f64 = 0.4;

/// A track is started again (`refind`) only from a detection with at least
/// REFIND_MIN_KEYPOINTS keypoints of REFIND_KEYPOINT_CONF or more: a fresh
/// pose fitted to a few faint points (the detector's guesses of hidden
/// ones) can stand anywhere in depth. The bar lies inside the guesses'
/// range, not above it: the sim's guesses score 0.1-0.3 (and lie 3 noise
/// widths off), points seen 0.55-0.98, so a detection passes with four
/// points seen or guessed with some confidence; four surely seen (0.3,
/// below) refused a refind the kiosk needed. In kiosk tuning seed 61 the
/// dancer hidden behind the striker was detected from 5-7 guesses
/// (confidence 0.1-0.3) and 0-2 surer points; started again from them,
/// their track went from 4.6 to 6.9 m in a frame (true 4.2, within
/// REFIND_DEPTH_RATIO of both anchors), coasted there as hidden, and the
/// dancer was born again beside it (42 duplicate person-frames, one ID
/// switch, count 0.869). Chosen on the tuning part
/// (`mocapd fit` and `eval` per seed; kiosk seeds 49-96 count / switches /
/// duplicates, none before 0.977 / 6 / 49): 4 at 0.2 0.978 / 5 / 7 (seed
/// 61 0.942 / 0 / 0); 4 at 0.3 0.977 / 6 / 27 (seed 61's dancer was
/// refused once more, later, and born again); 3 at 0.3 the same; 5 at 0.3
/// 0.975 / 10 / 39; 6 at 0.3 or 0.5 and 8 at 0.3 worse still, the kiosk
/// 1-48 too (drifted tracks not found again). At 4 and 0.2 every other
/// scene's counts identical (street and kiosk 1-48, exact keypoints 1-24,
/// moves, cabin in both configs, approach, crossing, crowds; the kiosk's
/// dancers' root 5.42 -> 5.43 % of depth) but street seed 78 (of 49-96:
/// one switch and one duplicate more). Asked of births as well, hidden
/// people went uncounted (kiosk 1-48 count 0.969 -> 0.944). Held-out
/// (README, "Tracks found again"): noisy rows unchanged, kiosk-held with
/// exact keypoints (whose guesses lie on the hidden points) worse.
const REFIND_MIN_KEYPOINTS: usize = 4;
const REFIND_KEYPOINT_CONF: f64 = 0.2;

/// A candidate confirmed within this many predicted 2D torso lengths of
/// a track missed but not hidden (`outran`) is that track's person. The
/// street's duplicates were mostly runners' (104 of 114 person-frames
/// over tuning seeds 1-48): faster than HIDDEN_MAX_SPEED, a runner behind
/// someone is not held by prediction; their track coasted, lagging (street
/// seed 22: 5 m/s across the view, the track at 3 m/s and 0.8 m too
/// deep), the runner came out 1.4 m from it and was born again, and the
/// old track stayed listed over the nearer person until `death_s`.
/// Chosen on the tuning part (`mocapd fit` and `eval` per seed, count /
/// ID switches / duplicates): street 1-48 0.955 / 65 / 113 -> 0.956 / 57
/// / 88, 49-96 0.952 / 62 / 180 -> 0.953 / 50 / 152, exact keypoints 1-24
/// 0.968 / 30 / 23 -> 0.970 / 24 / 7; the kiosk (1-96, exact 1-24), the
/// cabin in both configs, moves, approach, crossing and crowd4 identical.
/// A first version, which let held tracks in by the same image distance,
/// had street 1-48 at 49 / 94 (2 torso lengths), 38 / 88 (3), 35 / 88
/// (4); its extra switches saved were held tracks taken back from farther
/// than BACK_M, which a stranger entering where someone left would take
/// too (README, "Back into view"), so tracks held gone out of view keep
/// BACK_M alone; those held lost in view (`lost_in_view`) take a person
/// who outran them too (`whose`).
const OUTRUN_TORSOS: f64 = 3.0;

/// The same bar for a track held lost in view (`lost_in_view`), which has
/// coasted on unseen for `death_s` or longer at its mean velocity: a
/// runner who turned round behind someone comes out where it did not go
/// (street tuning seed 30: missed behind a walker and a basketball player,
/// the runner turned back unseen and came out 0.6 s later, beyond three
/// torso lengths of the coasted track, and was born again). Tuning part, ID
/// switches (street 1-48, 49-96, exact keypoints 1-24, kiosk 97-192): at
/// OUTRUN_TORSOS (3) 38, 37, 19, 2; at 4.5 33 (street 1-48); at 6 31,
/// 34, 18, 1; at 9 31, 33, 17, 1; every count and duplicate and every
/// other scene identical at each. The smaller of the near-equals: a
/// wider circle takes in more of whoever else comes into view there.
const HELD_OUTRUN_TORSOS: f64 = 6.0;

/// The tracks a confirmed candidate may be the person of (`whose`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Kind {
    /// Missed behind someone since their last hit.
    Hidden,
    /// Missed, not hidden, not yet held.
    Missed,
    /// Held (`away`).
    Held,
}

impl Tracker {
    /// Gives each confirmed track still unmatched (second chances included)
    /// the unassigned detection that lies over its predicted box
    /// (REFIND_COVER of the smaller box or more), costs at most
    /// SECOND_CHANCE_GATES gates, could start a track (`may_start`) and
    /// shows more than a few faint points (REFIND_MIN_KEYPOINTS);
    /// the pair that costs least first, so a detection over two tracks'
    /// boxes goes to the likelier one.
    /// Seen in the kiosk: a half-hidden dancer's track, matched from a few
    /// keypoints, drifted 2 m too far in 1 s; the gate then refused the
    /// dancer's detections and a second track was born on them.
    pub(super) fn refind(&mut self, nd: usize) {
        self.refound.fill(None);
        let gate = SECOND_CHANCE_GATES * self.track_cfg.gate;
        loop {
            let best = (0..self.tracks.len())
                .filter(|&i| {
                    let t = &self.tracks[i];
                    t.active
                        && t.life.is_confirmed()
                        && self.row_match[i].is_none()
                        && self.refound[i].is_none()
                })
                .filter_map(|i| predicted_box(&self.tracks[i]).map(|b| (i, b)))
                .flat_map(|(i, b)| (0..nd).map(move |j| (i, b, j)))
                .filter(|&(_, b, j)| !self.det_taken[j] && self.covers(j, b, REFIND_COVER))
                .filter(|&(_, _, j)| {
                    init::seen_from(&self.obs[j], REFIND_KEYPOINT_CONF) >= REFIND_MIN_KEYPOINTS
                })
                .map(|(i, _, j)| (i, j, self.cost[i * nd + j]))
                .filter(|&(_, j, c)| c <= gate && self.may_start(j, nd))
                .min_by(|a, b| a.2.total_cmp(&b.2));
            let Some((i, j, _)) = best else {
                break;
            };
            self.refound[i] = Some(j);
            self.det_taken[j] = true;
        }
    }

    /// Starts track `i` again from detection `j`, which `refind` gave it; coasts
    /// it instead when the fresh fit's depth is not believable
    /// (REFIND_DEPTH_RATIO), from its old pose and then at rest (the
    /// velocity that carried the drift is dropped: it coasts as a new
    /// track, whose first commit starts at rest).
    pub(super) fn take_back(&mut self, i: usize, j: usize) -> Option<Event> {
        if !self.restart(i, j) {
            // Kept as new when refused (measured: with its fit count kept
            // and its velocity zeroed instead, kiosk tuning seeds 1-96
            // 0.982 / 1 / 1, 0.987 / 1 / 2 -> 0.982 / 2 / 3, 0.986 / 3 / 4).
            self.tracks[i].fitted = 0;
            return self.coast(i, self.hidden_now[i]);
        }
        self.stats.refound += 1;
        self.life_hit(i, self.scores[j])
    }

    /// Track `i`'s hit, scoring `score`, for its lifecycle. A candidate it
    /// would confirm where a hidden track stands is that track's person
    /// come out from behind someone where its prediction did not go; one
    /// beside a track missed but not hidden is its person, who outran it;
    /// one confirmed where a held track lies is its person come back
    /// (`whose`). In each case it takes the track's id and first sighting,
    /// and that track ends without a `Left` (the person never left).
    pub(super) fn life_hit(&mut self, i: usize, score: f64) -> Option<Event> {
        let confirms = self.tracks[i].life.would_confirm(score, &self.life);
        let found = if confirms { self.whose(i) } else { None };
        if let Some((k, kind)) = found {
            let mut from = self.tracks[k].life;
            self.tracks[i].life.take_over(&mut from);
            self.tracks[i].t_first_seen = self.tracks[k].t_first_seen;
            self.tracks[k].life = from;
            self.tracks[k].active = false;
            match kind {
                Kind::Hidden => self.stats.come_out += 1,
                Kind::Missed => self.stats.outran += 1,
                Kind::Held => self.stats.come_back += 1,
            }
            return None;
        }
        (self.tracks[i].life).on_hit(score, self.dt, &self.life, &mut self.ids)
    }

    /// The confirmed track whose person standing track `i` is, if any, and
    /// of which kind. Of the standing tracks not matched this frame: the
    /// nearest of those missed behind someone since their last hit, lastly
    /// (this frame, if hidden now) behind someone other than `i`, with
    /// their predicted root within `come_out_radius` of `i`'s (a person who
    /// hides another as they pass is not the one hidden); else the nearest
    /// in the image of those missed but not hidden (`outran`); else the
    /// nearest of those held (`away`: gone out of view, or lost in view)
    /// whose root, or where their hold began, lies within BACK_M of it (a
    /// person lost in view may have moved on, as the held track coasts, or
    /// stayed: kiosk tuning seeds 28 and 43, a dancer lost behind the
    /// striker for 2.3 s and seen again 1.4 m from where the hold began,
    /// while their track had coasted 2 m on, got a new id; 48 tuning
    /// seeds: kiosk ID switches 4 -> 2, street with exact keypoints 87 ->
    /// 86, every other figure identical), or, for one lost in view, whose
    /// prediction they `outran` by up to HELD_OUTRUN_TORSOS (street tuning
    /// seed 48: a runner lost behind a walker, too fast to count as
    /// hidden, their track 3 m too deep, came out 4.7 m from where the hold
    /// began but within three torso lengths of the track in the image: a
    /// new id; 2026-12-25, tuning part, ID switches at three torso
    /// lengths: street 1-48 43 -> 38, 49-96 45 -> 37, exact keypoints 23 ->
    /// 19, kiosk 97-192 3 -> 2, every count, duplicate and other scene
    /// identical).
    pub(super) fn whose(&self, i: usize) -> Option<(usize, Kind)> {
        let me = &self.tracks[i];
        if me.posture != Posture::Standing {
            return None;
        }
        let at = root(&me.q);
        let nearest = |kind: Kind| {
            (0..self.tracks.len())
                .filter(|&k| {
                    let t = &self.tracks[k];
                    let of_kind = match kind {
                        Kind::Hidden => {
                            t.hidden_by.is_some() && self.hidden_now[k].or(t.hidden_by) != Some(i)
                        }
                        Kind::Missed => !t.away && t.hidden_by.is_none() && t.life.missed_s() > 0.0,
                        Kind::Held => t.away,
                    };
                    k != i
                        && t.active
                        && t.life.is_confirmed()
                        && of_kind
                        && t.posture == Posture::Standing
                        && self.row_match[k].is_none()
                        && self.refound[k].is_none()
                })
                .filter_map(|k| {
                    let t = &self.tracks[k];
                    let d = match kind {
                        Kind::Hidden => {
                            let d = root(&t.q_pred).distance(at);
                            let r = come_out_radius(t);
                            (d <= r || across(t, at).is_some_and(|a| a <= r)).then_some(d)
                        }
                        Kind::Missed => self.outran(t, at, OUTRUN_TORSOS),
                        Kind::Held => Some(root(&t.q).distance(at).min(t.held_at.distance(at)))
                            .filter(|&d| {
                                d <= BACK_M
                                    || (t.lost_in_view
                                        && self.outran(t, at, HELD_OUTRUN_TORSOS).is_some())
                            }),
                    };
                    d.map(|d| (k, d))
                })
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(k, _)| (k, kind))
        };
        (nearest(Kind::Hidden))
            .or_else(|| nearest(Kind::Missed))
            .or_else(|| nearest(Kind::Held))
    }

    /// How far, in its predicted 2D torso lengths, track `t` is predicted
    /// from a new track's root at `at`, if within `torsos` (OUTRUN_TORSOS
    /// for a track missed, HELD_OUTRUN_TORSOS for one held lost in view) at
    /// a depth within REFIND_DEPTH_RATIO of it: the person of a track
    /// missed but not hidden who outran its prediction (a runner faster
    /// than HIDDEN_MAX_SPEED behind someone, whose track coasts and lags)
    /// and was born again beside it.
    fn outran(&self, t: &Track, at: DVec3, torsos: f64) -> Option<f64> {
        let pred = root(&t.q_pred);
        let px = self.cam.project(at).distance(self.cam.project(pred)) / t.gate_size;
        (believable(at.z, pred.z) && px <= torsos).then_some(px)
    }

    /// Fits track `i` afresh to detection `j` (`fresh_pose`) and stores the
    /// fit if its depth is believable (REFIND_DEPTH_RATIO); returns whether
    /// it did. Serves a track found again, one facing about
    /// (FLIP_AFTER_SWAPS) and one in its person's depth mirror
    /// (MIRROR_AFTER). A refused restart keeps the track's fit count, so
    /// its next fit has the acceleration prior: fitted as new, nothing
    /// held its root (kiosk tuning seed 189: a dancer's refused restart,
    /// then fitted from 12 keypoints to 1 km away).
    pub(super) fn restart(&mut self, i: usize, j: usize) -> bool {
        let (obs, score) = (self.obs[j], self.scores[j]);
        let (was, fitted) = (self.tracks[i].q[dof::TZ], self.tracks[i].fitted);
        match self.fresh_pose(i, &obs) {
            Some((q, z0)) if believable(q[dof::TZ], z0) && believable(q[dof::TZ], was) => {
                self.settle(i, q, &obs, score);
                true
            }
            _ => {
                self.tracks[i].fitted = fitted;
                false
            }
        }
    }

    /// Whether unassigned detection `j` (of `nd`) may start a track
    /// (`startable`) and is not over a confirmed track's (`over_a_track`).
    fn may_start(&self, j: usize, nd: usize) -> bool {
        self.startable(j) && !self.over_a_track(j, nd)
    }

    /// Whether detection `j` has the score, the keypoints and an anchor to
    /// place a skeleton by.
    fn startable(&self, j: usize) -> bool {
        let obs = &self.obs[j];
        self.scores[j] >= self.track_cfg.keep_score
            && init::seen(obs) >= BIRTH_MIN_KEYPOINTS
            && init::anchor(obs).is_some()
    }

    /// Whether unassigned detection `j` lies over one a confirmed track took
    /// this frame (half its box or more): the same person seen twice (a
    /// detector's repeat), or someone hidden behind them, either way no
    /// second track; unless the two show faces apart (a rear passenger's
    /// over the front one's shoulder: `init::distinct_faces`).
    fn over_a_track(&self, j: usize, nd: usize) -> bool {
        // row_match, not the assigner's columns: second chances took some.
        (0..self.tracks.len()).any(|i| {
            self.row_match[i].is_some_and(|k| {
                k < nd
                    && self.tracks[i].life.is_confirmed()
                    && init::overlapping(&self.obs[j], &self.obs[k])
                    && !init::distinct_faces(&self.obs[j], &self.obs[k])
            })
        })
    }

    /// Starts a candidate from unassigned detection `j` (of `nd`) if it
    /// qualifies.
    pub(super) fn birth(&mut self, j: usize, nd: usize) {
        // Design: candidates start from any kept detection, so a person
        // entering the image is already tracked when their score passes
        // alpha; the lifecycle confirms (counts) them only after that.
        if !self.startable(j) {
            return;
        }
        if self.over_a_track(j, nd) {
            self.stats.births_refused_overlap += 1;
            return;
        }
        // A free slot, else the one held (`away`) longest.
        let free = self.tracks.iter().position(|t| !t.active).or_else(|| {
            (0..self.tracks.len())
                .filter(|&k| self.tracks[k].away)
                .max_by(|&a, &b| {
                    self.tracks[a]
                        .life
                        .missed_s()
                        .total_cmp(&self.tracks[b].life.missed_s())
                })
        });
        let Some(i) = free else {
            self.stats.births_refused_full += 1;
            return;
        };
        if self.tracks[i].active {
            let ev = self.tracks[i].life.force_delete();
            self.events.extend(ev);
            self.tracks[i].active = false;
        }
        let (obs, score) = (self.obs[j], self.scores[j]);
        let t = &mut self.tracks[i];
        t.height.reset();
        t.height_m = self.track_cfg.default_height_m;
        t.height_sd_m = ADULT_STATURE_SD_M;
        t.posture = Posture::Standing;
        set_stature(t, &self.cam, t.height_m);
        let Some((q, _)) = self.fresh_pose(i, &obs) else {
            return;
        };
        self.settle(i, q, &obs, score);
        let t = &mut self.tracks[i];
        t.t_first_seen = self.last_t.unwrap_or(0.0);
        t.active = true;
        self.stats.candidates += 1;
        t.life = Lifecycle::new_candidate();
        let ev = self.life_hit(i, score);
        self.events.extend(ev);
    }

    /// Fits track `i`'s skeleton afresh to `obs` (None without an anchor):
    /// placed by the anchor, fitted from each quarter turn, its limbs again
    /// from the neutral posture; no velocity, feet unknown, a height sample
    /// taken. Returns the pose, not yet stored (`settle`), and the
    /// placement's depth.
    fn fresh_pose(&mut self, i: usize, obs: &Observation) -> Option<([f64; NUM_DOFS], f64)> {
        let anchor = init::anchor(obs)?;
        let cfg = &self.track_cfg;
        let t = &mut self.tracks[i];
        t.fitted = 0;
        t.hidden_by = None;
        t.away = false;
        t.lowered = lowered::Lowered::default();
        t.feet.reset();
        let torso = init::person_size_2d(obs);
        let size = torso * obs.raw_scale();
        // Too soon to tell a foot's contact: either may touch.
        t.feet.update(self.clock, obs, torso);
        t.posture = self.posture.posture(obs, t.posture);
        refine_height(&self.cam, cfg, t, obs, [true; 2]);
        let placed = Some(anchor).filter(|_| cfg.localize_init);
        let posture = t.posture;
        let q0 = init::initial_pose(&self.cam, &t.skel, obs, placed, posture);
        let prob = Problem {
            skel: &t.skel,
            cam: &self.cam,
            obs,
            q_pred: &q0,
            use_accel: false,
            // The birth fit without the learned prior: its modes hold arms
            // forward, and from a raised arm's start the annealed fit then
            // settled in the arm's depth mirror (the distorted scene's
            // waving person, 0.47 m off); the prior works from the next
            // frame on.
            w: Weights {
                w_prior: 0.0,
                ..weights(&self.fit_cfg, size, self.dt, posture)
            },
            floor: ground(&self.cam, &t.skel, [true; 2], obs),
        };
        // Design: shoulder order tells facing towards or away from the
        // camera, but not a profile; a fit from each quarter turn, keeping
        // the lowest energy, avoids the mirrored local minimum.
        let mut best = (f64::INFINITY, q0);
        for turn in [0.0, 0.5, -0.5, 1.0] {
            let mut q = q0;
            q[dof::YAW] += turn * std::f64::consts::PI;
            let schedule = Schedule {
                iterations: self.fit_cfg.birth_iterations,
                anneal: self.fit_cfg.birth_anneal,
            };
            let st = fit::fit(&prob, &mut q, schedule, self.solver, &mut self.ws);
            if st.energy_after < best.0 {
                best = (st.energy_after, q);
            }
        }
        // Design: a limb seen along the line of sight has two depth
        // solutions with the same image (elbow or knee nearer or farther).
        // The annealed fit above can jump into either; the limbs are fitted
        // again from the neutral posture with the nominal kernel, which
        // reaches the solution nearest to it (the smallest articulation that
        // explains the image), kept unless the data clearly prefer the first.
        let mut q = best.1;
        for d in LIMB_DOFS {
            q[d] = posture.neutral(d);
        }
        let schedule = Schedule {
            iterations: self.fit_cfg.birth_iterations,
            anneal: 1.0,
        };
        let st = fit::fit(&prob, &mut q, schedule, self.solver, &mut self.ws);
        if st.energy_after > best.0 + LIMB_TIE_ENERGY {
            q = best.1;
        }
        Some((q, q0[dof::TZ]))
    }

    /// Stores a fresh pose `q` of track `i` fitted to `obs` (scored `score`).
    fn settle(&mut self, i: usize, q: [f64; NUM_DOFS], obs: &Observation, score: f64) {
        let t = &mut self.tracks[i];
        t.skel.forward(&q, &mut self.ws.pose);
        commit(&self.cam, t, q, &self.ws.pose, self.dt);
        t.score = score;
        t.conf = obs.conf;
        t.swap_run = 0;
        t.mirror_run = 0;
        t.in_clear = false;
    }
}

/// Whether depth `z` lies within REFIND_DEPTH_RATIO of depth `z0`.
fn believable(z: f64, z0: f64) -> bool {
    (z0 / REFIND_DEPTH_RATIO..=z0 * REFIND_DEPTH_RATIO).contains(&z)
}

/// How far a new track's root at `at` lies from hidden track `t`'s
/// prediction across its line of sight (taken along its own ray to the
/// prediction's depth), m, if their depths are `believable`: a track
/// whose depth drifted behind someone is still beside its person come
/// out (street tuning seed 36: the runner's hidden track at 9.5 m, the
/// runner come out at 6.6 m, 0.8 m from it across the line of sight, was
/// born again and the hidden track stayed listed for a second).
fn across(t: &Track, at: DVec3) -> Option<f64> {
    let pred = root(&t.q_pred);
    believable(at.z, pred.z).then(|| (at * (pred.z / at.z)).distance(pred))
}
