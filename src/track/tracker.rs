//! The multi-person tracker: one `step` per frame takes that frame's
//! detections, associates them with the tracked skeletons (paper 4.3, eq. 4),
//! fits every matched skeleton (eq. 1), starts candidates from unassigned
//! detections, starts a drifted track again from the detection over it
//! (both in `starts.rs`) and ends tracks whose detections vanish (the scene
//! update).
//!
//! Design: all per-track state lives in slots allocated at start-up (at most
//! `max_persons`), all per-frame buffers are sized at start-up for
//! `MAX_DETECTIONS`, so a step performs no heap allocation. Detections beyond
//! the buffer are dropped lowest score first and counted.

use super::assign::Assigner;
use super::facing;
use super::heading;
use super::init;
use super::lifecycle::{Event, IdAllocator, Lifecycle, LifecycleParams};
use super::sizing;
use super::stance::{self, Feet};
use super::stature::{self, HeightEstimator};
use crate::body::anthropometry::ADULT_STATURE_SD_M;
use crate::body::skeleton::dof;
use crate::body::{BodyDims, Pose, Skeleton, NUM_DOFS};
use crate::camera::{Camera, Floor};
use crate::coco::{self, MIRROR, NUM_KEYPOINTS};
use crate::config::{Config, FitConfig, TrackingConfig};
use crate::fit::energy::ACCEL_ROBUST_RAD;
use crate::fit::{
    self, Ground, Observation, Posture, PostureMode, Problem, Schedule, Solver, Weights, Workspace,
};
use crate::formats::DetPerson;
use glam::{DMat2, DVec2, DVec3};

#[path = "starts.rs"]
mod starts;

/// Detections considered per frame.
pub const MAX_DETECTIONS: usize = 32;
/// Fewest keypoints for a detection to start a track.
const BIRTH_MIN_KEYPOINTS: usize = 6;
/// The limbs' DOFs: shoulders, elbows, hips, knees.
const LIMB_DOFS: std::ops::RangeInclusive<usize> = dof::L_SHOULDER..=dof::R_KNEE;
/// How much more energy (a quarter of one confident keypoint's robust
/// term) the limbs' refit from the neutral posture may have and still win
/// over the annealed birth fit: within it the image does not tell the two apart.
const LIMB_TIE_ENERGY: f64 = 0.25;
/// Fewest keypoints a detection and a track must share to be compared.
const MIN_SHARED: usize = 3;
/// Weight of the previous velocity in the smoothed velocity that predicts the
/// next frame (0 = the last frame difference alone, the plain constant-
/// velocity model, which feeds every frame's noise into the prediction).
const VELOCITY_SMOOTHING: f64 = 0.6;
/// A coasting track whose projection keeps fewer sites in the image has
/// gone out of view (`coast`).
const MIN_SITES_IN_VIEW: usize = 5;
/// A standing candidate confirmed with its root this close (m) to where a
/// standing track went out of view (`away`, held for `away_s`), or
/// to where one lost in view was unlisted or has coasted to since, is
/// that person come back, and takes the track's id (`whose`). In the
/// street a runner leaving the view at its edge came back 0.1-1.7 m from
/// where they left (tuning seeds 1-24), each time under a new id. Chosen
/// on the tuning part, 48 seeds: street ID switches 188 -> 146, 141, 137,
/// 135 at 1, 1.5, 2 and 3 m, every other figure unchanged; the smaller
/// of the near-equals, as a wider circle takes in more of whoever else
/// enters there.
const BACK_M: f64 = 1.5;
/// A confirmed track that was hidden behind a nearer person and that the
/// gated assignment left unmatched may still take an unassigned detection
/// over its predicted box (half of the smaller box or more) costing up to
/// this many gates: the person coming out from behind the other.
const SECOND_CHANCE_GATES: f64 = 2.5;
/// A track moving faster than this (m/s) is not kept while hidden: a
/// walker's or a runner's path behind someone is not its prediction's (they
/// turn, stop, come out elsewhere), and a kept track would double them.
const HIDDEN_MAX_SPEED: f64 = 1.5;
/// A hidden track whose mean speed (HIDDEN_VELOCITY_S) is below this, m/s,
/// stays hidden while any of its predicted box lies under the nearer
/// person's detection; half of it is needed to become hidden. A still
/// person's cover comes and goes with the box of the one before them: in
/// the cabin with the default config (seed 4) a rear passenger's hidden
/// track, moving 3 cm/s, was no longer hidden once the front passenger's
/// detection covered a little less than half of it, and died at
/// `death_s`, the passenger uncounted for the last 2.7 s. Walkers are left
/// to the half: for every hidden track alike, 24 tuning seeds, street
/// duplicates went 129 -> 199 (a quarter covered) and 228 (any), kept past
/// where the walkers came out. Measured at 0.1 and 0.2 m/s.
const HIDDEN_STILL_SPEED: f64 = 0.2;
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
const HIDDEN_VELOCITY_S: f64 = 1.0;
/// A last fit holding the eyes under this share of stature (standing
/// straight: 0.936) shows someone not upright, whose eye height is no
/// height sample (`refine_height`). The fit's own straight-legged walkers
/// and runners stand at 0.88-0.94. Measured on the tuning part (street and
/// kiosk 48 seeds, moves 24) at 0.82, 0.86, 0.88, 0.90 and 0.92: at 0.86
/// the bends' MPJPE 196.6 -> 177.4 mm, jumps' root 5.34 -> 4.46 %, the
/// sitter's 139.9 -> 134.8 mm, counts, switches and duplicates unchanged;
/// at 0.90 the sitter's 124.9 but street duplicates 87 -> 113.
const UPRIGHT_EYE_SHARE: f64 = 0.86;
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
const COME_OUT_M: f64 = 0.5;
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
const COME_OUT_DEPTH_SHARE: f64 = 0.2;
const COME_OUT_MAX_M: f64 = 1.0;
/// Fastest a root is predicted to move towards or away from the camera,
/// m/s (a jog; people cross the view faster than they close on a camera).
/// Tuned on the bench's tuning part: 2, 3, 4 m/s and uncapped.
const MAX_RADIAL_SPEED: f64 = 3.0;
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
const OVERLAPPED_VELOCITY_KEEP: f64 = 0.95;
/// A track matched this many frames in a row to its detection with left
/// and right swapped (`association_cost`) is started again from the
/// detection as labelled (`restart`), facing where the labels say. The
/// detector's own swaps last a frame; a run of them means the track faces
/// about: in the street a runner turning 200 degrees in 0.8 s was followed
/// part of the way, and past 90 degrees behind, the swapped labels fitted
/// the track better, which then ran facing away for 57 frames (its MPJPE
/// 190 -> 350-480 mm). Tuned on the bench's tuning part: 2, 3, 4, 5.
const FLIP_AFTER_SWAPS: u32 = 4;
/// A track whose predicted nose lies clearly on the other side of the ears
/// than the detection's, this many matches in a row (`face_mirrored`), is
/// started again from the detection (`restart`): it stands turned as far
/// the other way round as the person, the depth mirror of their shoulder
/// line, which projects the body alike but not the face. Tracks fall into
/// it while the face is hidden (a head seen from behind shows no side)
/// and keep it when the face returns: a basketball player turning from
/// facing away to a profile was followed turning the other way, 100-180
/// degrees off for 115 frames. Tuned on the bench's tuning part: 1, 2, 3, 4.
const MIRROR_AFTER: u32 = 2;
/// A nose this share of the 2D torso beside the ears' midpoint is clearly
/// turned to that side (a profile puts it about 0.2 torsos beside them).
/// Measured at 0.05, 0.1 and 0.15.
const MIRROR_NOSE_SHARE: f64 = 0.1;
/// The frame interval the motion priors were tuned at (30 fps). Velocities
/// are per second, and the smoothing and the acceleration weight are scaled
/// from this interval to the actual one, so dropped frames or another frame
/// rate change the precision, not the model.
pub const REF_DT: f64 = 1.0 / 30.0;
/// Frame intervals are clamped to this range: a repeated timestamp still
/// moves time on, and after a long gap the velocity is not extrapolated
/// over more than a second.
const DT_RANGE: (f64, f64) = (1e-3, 1.0);
/// Exponent of the acceleration weight's scaling, (REF_DT / dt)^k: the
/// prediction error of a constant-velocity model grows with the interval,
/// so the prior relaxes where frames were dropped.
const ACCEL_DT_EXPONENT: i32 = 2;
/// The learned pose prior weighs a fit only when at least this many of the
/// 17 keypoints are seen, the knees and ankles among them (`prior_weighs`).
/// Over a person seen in part its modes moved the unseen limbs and the
/// root went with them: the kiosk's half-hidden dancer drifted 1 m away in
/// depth and was born again (9 ID switches over six seeds), and the car's
/// occupants, seen from the chest up, were fitted worse. Those are people
/// whose legs someone nearer or a seat hides; a face turned away (no ears,
/// no eyes) or a wrist behind the body hides nothing the prior moves the
/// root for. Chosen on the tuning part (48 street and kiosk seeds): 16
/// keypoints alone (until 2026-12-24), 14 and 12 alone (runners 153.5 ->
/// 144.3 / 137.9 mm, but benders 155.2 -> 159.4 / 162.2), 12 with the
/// torso or the legs or both seen, 11 or 12 of the 12 body keypoints
/// (README, "Whose legs show: where the learned prior weighs").
const PRIOR_MIN_KEYPOINTS: usize = 12;
/// Fewest keypoints a standing person's detection partly behind someone
/// nearer (`overlapped_now`) must show for its size to count as its own,
/// its depth then fitted with `fit.accel_depth`'s soft weight; with fewer,
/// and for a seated person (seats and the people in front cut their image),
/// the depth keeps the full weight (the kiosk's dancer behind the striker,
/// fitted from a few keypoints, moved in depth and was born again). The
/// full weight at any overlap held a runner's depth to its prediction while
/// they ran behind someone with head and torso in view: in the street the
/// runner is partly behind a nearer person half the time, their root then
/// 11.0 % of depth off (5.5 % in the clear; tuning seeds 1-24; now 8.7 and
/// 4.9 %), trailing the truth by 3-4 frames. Chosen on the tuning part, 48
/// seeds, `fit`/`eval` per seed (street switches / duplicates; kiosk count
/// / switches / duplicates): at any overlap (before) 108 / 198, 0.975 / 2 /
/// 1; never (no rule) 95 / 93, 0.970 / 3 / 2; from 6 keypoints 93 / 93,
/// 0.975 / 2 / 2; 7: 96 / 115, the kiosk the same; 8: 100 / 132; 10: 97 /
/// 176; both shoulders and hips seen: 97 / 173. For seated people too, the
/// in-car cabin lost (its passengers' roots 9.16 -> 9.31 % of depth,
/// switches 4 -> 6).
const SIZED_MIN_KEYPOINTS: usize = 6;

/// One tracked person.
#[derive(Debug, Clone)]
pub struct Track {
    pub life: Lifecycle,
    pub skel: Skeleton,
    /// Parameters now, and their smoothed velocity per second.
    pub q: [f64; NUM_DOFS],
    vel: [f64; NUM_DOFS],
    /// The root's velocity averaged over about HIDDEN_VELOCITY_S, m/s.
    vel_mean: DVec3,
    /// Stream time of the detection that started the track, seconds.
    pub t_first_seen: f64,
    /// This frame's detection confidence of each COCO-17 keypoint (0: not
    /// seen, the point is posed by the priors alone).
    pub conf: [f64; NUM_KEYPOINTS],
    fitted: u32,
    height: HeightEstimator,
    pub height_m: f64,
    /// Standard uncertainty of `height_m`, m (`HeightEstimator::measure`).
    pub height_sd_m: f64,
    pub score: f64,
    /// Camera-frame COCO-17 sites of `q`.
    pub sites: [DVec3; NUM_KEYPOINTS],
    /// Prediction for the current frame, projected (ideal pixels).
    pred_uv: [DVec2; NUM_KEYPOINTS],
    pred_ok: [bool; NUM_KEYPOINTS],
    pred_size: f64,
    q_pred: [f64; NUM_DOFS],
    active: bool,
    /// Body centre and most points inside the image (see `init::in_view`).
    pub in_view: bool,
    /// The ankles last seen, for foot contact.
    feet: Feet,
    /// Missed while hidden behind a nearer person since its last hit: the
    /// slot of the track it was last hidden behind.
    hidden_by: Option<usize>,
    /// Held, unlisted, while its person may come back (`hold`): gone out
    /// of view (frozen where it went) or lost in view.
    away: bool,
    /// The root where the hold began (`hold`): where a track gone out of
    /// view stays, and where one lost in view was when it was unlisted.
    held_at: DVec3,
    /// Matches in a row to a detection with left and right swapped.
    swap_run: u32,
    /// Matches in a row whose seen nose lies on the other side of the
    /// ears than the track's (`face_mirrored`).
    mirror_run: u32,
    /// The posture its fit holds it to (`fit.posture`).
    posture: Posture,
    /// Matched last frame and not partly behind anyone nearer: its radial
    /// velocity follows its facing (`heading`).
    in_clear: bool,
    /// The smoothed logarithm of how much larger the person shows than
    /// fitted (`sizing`); 0 while their size does not move their depth.
    size_err: f64,
}

/// Counters of the run.
#[derive(Debug, Clone, Copy, Default)]
pub struct TrackerStats {
    pub frames: u64,
    pub dropped_detections: u64,
    pub births_refused_full: u64,
    /// Unassigned detections lying over a confirmed track's (see
    /// `over_a_track`), not started.
    pub births_refused_overlap: u64,
    /// Tracks matched by the second chance (see SECOND_CHANCE_GATES).
    pub second_chances: u64,
    /// Track-frames missed while hidden behind a nearer tracked person.
    pub hidden: u64,
    /// Tracks started again from a detection over their predicted box (see
    /// `refind`).
    pub refound: u64,
    /// Candidates confirmed as a hidden track's person come out from
    /// behind someone (`come_out_radius`), under its id.
    pub come_out: u64,
    /// Candidates confirmed as a held track's person come back (BACK_M),
    /// under its id.
    pub come_back: u64,
    /// Candidates confirmed as the person of a track missed but not
    /// hidden, who outran its prediction (OUTRUN_TORSOS), under its id.
    pub outran: u64,
    /// Track-frames held unlisted (`hold`): gone out of view or lost in
    /// view.
    pub away: u64,
    pub swaps_fixed: u64,
    /// Tracks started again facing about (FLIP_AFTER_SWAPS).
    pub turned_about: u64,
    /// Tracks started again out of their depth mirror (MIRROR_AFTER).
    pub unmirrored: u64,
    /// Persons fitted to a matched detection in the last step (births and
    /// tracks found again, fitted afresh, are not counted).
    pub fitted_last_step: usize,
    /// Candidates started (confirmed or not).
    pub candidates: u64,
    /// Best detection score seen in the run.
    pub best_score: f64,
}

pub struct Tracker {
    cam: Camera,
    track_cfg: TrackingConfig,
    fit_cfg: FitConfig,
    solver: Solver,
    /// `fit.posture`, read once.
    posture: PostureMode,
    life: LifecycleParams,
    ids: IdAllocator,
    tracks: Vec<Track>,
    assigner: Assigner,
    obs: Vec<Observation>,
    scores: Vec<f64>,
    order: Vec<usize>,
    cost: Vec<f64>,
    swapped: Vec<bool>,
    row_match: Vec<Option<usize>>,
    det_taken: Vec<bool>,
    /// Per slot: unmatched this frame and hidden behind the nearer track in
    /// this slot (`hidden`).
    hidden_now: Vec<Option<usize>>,
    /// Per track, this frame: matched, and its predicted box overlaps the
    /// detection of a nearer matched track (`occluder`).
    overlapped_now: Vec<bool>,
    /// Per slot, this frame: the detection it starts again from (`refind`).
    refound: Vec<Option<usize>>,
    /// Slots waiting for a second chance, nearest first.
    waiting: Vec<usize>,
    events: Vec<Event>,
    ws: Workspace,
    /// Stream time of the last step, and the interval to it.
    last_t: Option<f64>,
    dt: f64,
    /// Stream time as the sum of the clamped frame intervals (monotonic).
    clock: f64,
    pub stats: TrackerStats,
}

impl Tracker {
    pub fn new(cfg: &Config) -> Tracker {
        let cam = Camera::from_config(&cfg.camera);
        let t = &cfg.tracking;
        let n = t.max_persons;
        let skel = Skeleton::new(BodyDims::from_stature(t.default_height_m));
        let blank = || Track {
            life: Lifecycle::new_candidate(),
            skel: skel.clone(),
            q: [0.0; NUM_DOFS],
            vel: [0.0; NUM_DOFS],
            vel_mean: DVec3::ZERO,
            t_first_seen: 0.0,
            conf: [0.0; NUM_KEYPOINTS],
            fitted: 0,
            height: HeightEstimator::new(t.height_frames as usize),
            height_m: t.default_height_m,
            height_sd_m: ADULT_STATURE_SD_M,
            score: 0.0,
            sites: [DVec3::ZERO; NUM_KEYPOINTS],
            pred_uv: [DVec2::ZERO; NUM_KEYPOINTS],
            pred_ok: [false; NUM_KEYPOINTS],
            pred_size: 1.0,
            q_pred: [0.0; NUM_DOFS],
            active: false,
            in_view: false,
            feet: Feet::default(),
            hidden_by: None,
            away: false,
            held_at: DVec3::ZERO,
            swap_run: 0,
            in_clear: false,
            size_err: 0.0,
            mirror_run: 0,
            posture: Posture::Standing,
        };
        Tracker {
            solver: if cfg.fit.solver == "gradient" {
                Solver::Gradient
            } else {
                Solver::GaussNewton
            },
            posture: cfg.fit.posture(),
            life: LifecycleParams::from(t),
            ids: IdAllocator::new(),
            // Built one by one: a clone would drop the buffers' capacity.
            tracks: (0..n).map(|_| blank()).collect(),
            assigner: Assigner::new(n.max(MAX_DETECTIONS)),
            obs: vec![Observation::default(); MAX_DETECTIONS],
            scores: vec![0.0; MAX_DETECTIONS],
            order: Vec::with_capacity(MAX_DETECTIONS * 2),
            cost: vec![0.0; n * MAX_DETECTIONS],
            swapped: vec![false; n * MAX_DETECTIONS],
            row_match: vec![None; n],
            det_taken: vec![false; MAX_DETECTIONS],
            hidden_now: vec![None; n],
            overlapped_now: vec![false; n],
            refound: vec![None; n],
            waiting: Vec::with_capacity(n),
            events: Vec::with_capacity(2 * n + 2),
            ws: Workspace::default(),
            last_t: None,
            dt: REF_DT,
            clock: 0.0,
            stats: TrackerStats::default(),
            track_cfg: t.clone(),
            fit_cfg: cfg.fit.clone(),
            cam,
        }
    }

    pub fn camera(&self) -> &Camera {
        &self.cam
    }

    /// Confirmed tracks in view (counted and reported), in slot order.
    pub fn confirmed(&self) -> impl Iterator<Item = &Track> {
        self.tracks
            .iter()
            .filter(|t| t.active && t.life.is_confirmed() && t.in_view)
    }

    /// Continue the ids of an earlier tracker of the same run: the next
    /// confirmed person gets `allocated + 1`.
    pub fn continue_ids(&mut self, allocated: u32) {
        self.ids = IdAllocator::continuing(allocated.max(self.ids.allocated()));
    }

    /// How many ids were handed out so far.
    pub fn ids_allocated(&self) -> u32 {
        self.ids.allocated()
    }

    /// Entered/left events of the last step.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The tracking parameters in force.
    pub fn tracking_config(&self) -> &TrackingConfig {
        &self.track_cfg
    }

    /// Processes the detections (raw pixels) of the frame at stream time
    /// `t` seconds (non-decreasing; the interval to the previous step drives
    /// prediction, the acceleration prior and the lifecycle).
    pub fn step(&mut self, t: f64, persons: &[DetPerson]) {
        self.events.clear();
        self.stats.frames += 1;
        self.stats.fitted_last_step = 0;
        self.dt = match self.last_t {
            Some(prev) if t.is_finite() => (t - prev).clamp(DT_RANGE.0, DT_RANGE.1),
            _ => REF_DT,
        };
        if t.is_finite() {
            self.last_t = Some(t);
        }
        let dt = self.dt;
        self.clock += dt;
        let nd = self.load_detections(persons);
        for tr in self.tracks.iter_mut().filter(|t| t.active) {
            predict(&self.cam, tr, dt, &mut self.ws.pose);
        }
        let nt = self.tracks.len();
        for i in 0..nt {
            for j in 0..nd {
                // A held track (`hold`) comes back only as a new
                // candidate's person (`whose`): fitted afresh, since
                // they may have turned round unseen.
                let (c, sw) = if self.tracks[i].active && !self.tracks[i].away {
                    association_cost(&self.tracks[i], &self.obs[j])
                } else {
                    (f64::INFINITY, false)
                };
                self.cost[i * nd + j] = c;
                self.swapped[i * nd + j] = sw;
            }
        }
        let rows = self
            .assigner
            .solve(&self.cost[..nt * nd], nt, nd, self.track_cfg.gate);
        self.row_match.copy_from_slice(rows);
        for (j, taken) in self.det_taken[..nd].iter_mut().enumerate() {
            *taken = self.assigner.col_assignment()[j].is_some();
        }
        self.second_chance(nd);
        self.refind(nd);
        // Before any track is updated: every depth is last frame's.
        for i in 0..nt {
            self.hidden_now[i] = match self.row_match[i] {
                None => self.hidden(i),
                Some(_) => None,
            };
            self.overlapped_now[i] = self.row_match[i].is_some()
                && predicted_box(&self.tracks[i])
                    .is_some_and(|b| self.occluder(i, b, 0.0).is_some());
        }
        for i in 0..nt {
            if !self.tracks[i].active {
                continue;
            }
            let ev = match (self.row_match[i], self.refound[i]) {
                (None, Some(j)) => self.take_back(i, j),
                (Some(j), _) => self.hit(i, j, self.swapped[i * nd + j]),
                (None, None) => self.coast(i, self.hidden_now[i]),
            };
            self.events.extend(ev);
            if self.tracks[i].life.is_deleted() {
                self.tracks[i].active = false;
            }
        }
        for j in 0..nd {
            if !self.det_taken[j] {
                self.birth(j, nd);
            }
        }
    }

    /// Gives each hidden confirmed track the gated assignment left unmatched the
    /// unassigned detection over its predicted box that costs least, if
    /// within SECOND_CHANCE_GATES gates; the nearest tracks choose first.
    fn second_chance(&mut self, nd: usize) {
        let gate = SECOND_CHANCE_GATES * self.track_cfg.gate;
        let mut waiting = std::mem::take(&mut self.waiting);
        waiting.clear();
        waiting.extend((0..self.tracks.len()).filter(|&i| {
            let t = &self.tracks[i];
            t.active
                && t.life.is_confirmed()
                && t.hidden_by.is_some()
                && self.row_match[i].is_none()
        }));
        waiting
            .sort_unstable_by(|&a, &b| depth(&self.tracks[a]).total_cmp(&depth(&self.tracks[b])));
        for &i in &waiting {
            let Some(pred) = predicted_box(&self.tracks[i]) else {
                continue;
            };
            let best = (0..nd)
                .filter(|&j| !self.det_taken[j] && self.covers(j, pred, 0.5))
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
    fn covers(&self, j: usize, area: (DVec2, DVec2), share: f64) -> bool {
        init::seen_box(&self.obs[j]).is_some_and(|b| coco::boxes_overlap(area, b, share))
    }

    /// The track confirmed track `i` is hidden behind, if it is: its
    /// predicted box lies half or more under the detection of that nearer
    /// track matched this frame (any of it, for a still track hidden
    /// already: HIDDEN_STILL_SPEED), and it moves slowly enough
    /// (HIDDEN_MAX_SPEED) for its prediction to hold while hidden. Never
    /// with `occlusion_s = 0`.
    fn hidden(&self, i: usize) -> Option<usize> {
        let me = &self.tracks[i];
        if !(me.active && me.life.is_confirmed() && !me.away) || self.track_cfg.occlusion_s <= 0.0 {
            return None;
        }
        let speed = root(&me.vel).length();
        predicted_box(me)
            .filter(|_| speed < HIDDEN_MAX_SPEED)
            .and_then(|pred| {
                // Once hidden, a still person stays hidden while any of
                // them is covered (HIDDEN_STILL_SPEED).
                let still = me.hidden_by.is_some() && me.vel_mean.length() < HIDDEN_STILL_SPEED;
                self.occluder(i, pred, if still { 0.0 } else { 0.5 })
            })
    }

    /// A track nearer than track `i`, matched this frame, whose detection
    /// covers `area` by `share` (`covers`).
    fn occluder(&self, i: usize, area: (DVec2, DVec2), share: f64) -> Option<usize> {
        let me = &self.tracks[i];
        (0..self.tracks.len()).find(|&k| {
            let (o, Some(j)) = (&self.tracks[k], self.row_match[k]) else {
                return false;
            };
            k != i && o.active && depth(o) < depth(me) && self.covers(j, area, share)
        })
    }

    /// Undistorts the detections into `self.obs`, best score first.
    fn load_detections(&mut self, persons: &[DetPerson]) -> usize {
        self.order.clear();
        self.order
            .extend(0..persons.len().min(self.order.capacity()));
        if persons.len() > self.order.len() {
            self.stats.dropped_detections += (persons.len() - self.order.len()) as u64;
        }
        self.order
            .sort_unstable_by(|&a, &b| persons[b].score.total_cmp(&persons[a].score));
        let mut n = 0;
        for &p in &self.order {
            let det = &persons[p];
            if det.score < self.track_cfg.keep_score || det.keypoints.len() != NUM_KEYPOINTS {
                continue;
            }
            if n == MAX_DETECTIONS {
                self.stats.dropped_detections += 1;
                continue;
            }
            let o = &mut self.obs[n];
            for (k, [u, v, c]) in det.keypoints.iter().copied().enumerate() {
                let ok = c >= self.track_cfg.min_keypoint_conf && c > 0.0;
                (o.conf[k], o.uv[k], o.to_raw[k]) = if ok {
                    let ideal = self.cam.undistort(DVec2::new(u, v));
                    (c, ideal, self.cam.distort_jacobian(ideal))
                } else {
                    (0.0, DVec2::ZERO, DMat2::IDENTITY)
                };
            }
            self.scores[n] = det.score;
            self.stats.best_score = self.stats.best_score.max(det.score);
            n += 1;
        }
        n
    }

    /// Track `i` matched detection `j`, `swapped` if with left and right
    /// swapped: fitted to it, or started again from it as labelled after
    /// FLIP_AFTER_SWAPS swaps in a row or MIRROR_AFTER matches with the
    /// nose on the other side (`face_mirrored`).
    fn hit(&mut self, i: usize, j: usize, swapped: bool) -> Option<Event> {
        let t = &mut self.tracks[i];
        t.swap_run = if swapped { t.swap_run + 1 } else { 0 };
        let mirror = !swapped && face_mirrored(t, &self.obs[j]);
        t.mirror_run = if mirror { t.mirror_run + 1 } else { 0 };
        let (swaps, mirrors) = (t.swap_run, t.mirror_run);
        if swaps >= FLIP_AFTER_SWAPS && self.restart(i, j) {
            self.stats.turned_about += 1;
        } else if mirrors >= MIRROR_AFTER && self.restart(i, j) {
            self.stats.unmirrored += 1;
        } else {
            let mut obs = self.obs[j];
            if swapped {
                obs = mirrored(&obs);
                self.stats.swaps_fixed += 1;
            }
            self.update(i, &obs, self.scores[j]);
        }
        self.life_hit(i, self.scores[j])
    }

    /// Fits track `i` to its matched observation and refines its height.
    fn update(&mut self, i: usize, obs: &Observation, score: f64) {
        let t = &mut self.tracks[i];
        t.posture = self.posture.posture(obs, t.posture);
        let mut w = weights(
            &self.fit_cfg,
            t.pred_size * obs.raw_scale(),
            self.dt,
            t.posture,
        );
        let seen = init::seen(obs);
        if !prior_weighs(obs, seen) {
            w.w_prior = 0.0;
        }
        let sized = t.posture == Posture::Standing && seen >= SIZED_MIN_KEYPOINTS;
        if self.overlapped_now[i] && !sized {
            // Partly behind someone nearer and barely seen (or seated), its
            // size is not its own: the depth keeps the full acceleration
            // weight.
            w.accel_depth = w.accel_depth.max(1.0);
        }
        let iterations = self.fit_cfg.iterations;
        self.stats.fitted_last_step += 1;
        let t = &mut self.tracks[i];
        t.score = score;
        t.conf = obs.conf;
        t.hidden_by = None;
        let contact = t.feet.update(self.clock, obs, t.pred_size);
        // Both feet seen swinging: in flight, nothing stands on the floor.
        let flight = contact.iter().all(|c| !c.may_touch());
        let touch = [!flight; 2];
        refine_height(&self.cam, &self.track_cfg, t, obs, touch);
        let mut q = t.q_pred;
        let prob = Problem {
            skel: &t.skel,
            cam: &self.cam,
            obs,
            q_pred: &t.q_pred,
            use_accel: t.fitted >= 2,
            w,
            floor: ground(&self.cam, &t.skel, touch, obs),
        };
        let schedule = Schedule {
            iterations,
            anneal: self.fit_cfg.anneal,
        };
        fit::fit(&prob, &mut q, schedule, self.solver, &mut self.ws);
        // A mover partly behind someone nearer, or with no foot on the
        // floor: their size moves their depth (`sizing`).
        let floored = stature::standing_ankle(obs, touch).is_some();
        let ratio = (t.posture == Posture::Standing
            && (self.overlapped_now[i] || !floored)
            && t.vel_mean.length() >= sizing::MOVING_SPEED)
            .then(|| sizing::log_size_ratio(&self.cam, &t.skel, &self.ws.pose, obs))
            .flatten();
        match ratio {
            Some(r) => {
                let k = sizing::along_ray(&mut t.size_err, r, self.dt);
                q[dof::TX..=dof::TZ].iter_mut().for_each(|x| *x *= k);
                t.skel.forward(&q, &mut self.ws.pose);
            }
            None => t.size_err = 0.0,
        }
        commit(&self.cam, t, q, &self.ws.pose, self.dt);
        t.in_clear = !self.overlapped_now[i];
        if self.overlapped_now[i] {
            let keep = OVERLAPPED_VELOCITY_KEEP.powf(self.dt / REF_DT);
            t.vel[dof::TX..=dof::TZ].iter_mut().for_each(|v| *v *= keep);
        }
        // Seen face and shoulders are in view, even when the fit puts a
        // shoulder a pixel past the image's edge (a person cut at the chest
        // by the bottom edge would flicker out of the count).
        t.in_view |= init::upper_seen(obs);
    }

    /// No detection for track `i`: it moves on at its root's velocity (a
    /// person walking out of view leaves it), or `hidden` behind someone
    /// nearer at its mean velocity across the line of sight
    /// (`hide_velocity`), limbs held; it ends once it left the image.
    fn coast(&mut self, i: usize, hidden: Option<usize>) -> Option<Event> {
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
    fn hold(&mut self, i: usize) -> Option<Event> {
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

/// The fit's weights for a person of `size_px` raw pixels, `dt` seconds
/// after the previous frame, held to `posture`.
fn weights(f: &FitConfig, size_px: f64, dt: f64, posture: Posture) -> Weights {
    Weights {
        sigma_px: (f.sigma * size_px).max(f.sigma_min_px),
        w_limits: f.w_limits,
        w_accel: f.w_accel * (REF_DT / dt).powi(ACCEL_DT_EXPONENT),
        accel_depth: f.accel_depth,
        // A given angular acceleration deviates from the constant-velocity
        // prediction by a * dt^2 (the weight's exponent is a separate choice).
        accel_robust_rad: Some(ACCEL_ROBUST_RAD * (dt / REF_DT).powi(2)),
        w_pose: f.w_pose,
        w_floor: f.w_floor,
        w_prior: f.w_prior,
        posture,
    }
}

/// Rebuilds a track's skeleton for a new stature, keeping its floor alignment.
fn set_stature(t: &mut Track, cam: &Camera, h: f64) {
    t.skel = Skeleton::new(BodyDims::from_stature(h));
    if let Some(f) = cam.floor {
        t.skel.base = Skeleton::base_for_up(f.up);
    }
    t.height_m = h;
}

/// Adds this frame's height sample while the estimate is not frozen. The
/// sample takes the eyes for standing straight: a person whose last fit
/// held them clearly lower (under UPRIGHT_EYE_SHARE of stature: seated,
/// crouched, bent, sitting down) or who is seen seated gives no sample,
/// and the frame does not count towards the freeze, so a person first seen
/// seated is measured once they stand.
fn refine_height(
    cam: &Camera,
    cfg: &TrackingConfig,
    t: &mut Track,
    obs: &Observation,
    touch: [bool; 2],
) {
    if !cfg.personalize_skeleton || t.height.is_frozen() || t.posture == Posture::Seated {
        return;
    }
    let floor = cam.floor.as_ref();
    let low = |f: &Floor| {
        stature::eye_share(f, &t.sites, t.skel.dims.ankle_height, t.height_m) < UPRIGHT_EYE_SHARE
    };
    if t.fitted > 0 && floor.is_some_and(low) {
        return;
    }
    // Feet on the floor, else the hips and eyes of someone whose legs the
    // image's lower edge cuts off.
    let sample = floor.and_then(|f| {
        stature::height_sample(cam, f, obs, t.skel.dims.ankle_height, touch).or_else(|| {
            if !stature::legs_below_image(cam, obs) {
                return None;
            }
            // Where the last fit held the face off the hips' vertical.
            let ahead = match t.fitted {
                0 => DVec3::ZERO,
                _ => stature::eyes_ahead(f, &t.sites),
            };
            stature::upper_height_sample(cam, f, obs, ahead)
        })
    });
    t.height.add(sample);
    let (stature, sd) = t.height.measure(cfg.min_height_m, cfg.max_height_m);
    t.height_sd_m = sd;
    if let Some(h) = stature {
        if (h - t.height_m).abs() > 1e-3 {
            set_stature(t, cam, h);
        }
    }
}

/// Whether the detection's face, seen surely, turns to the other side of
/// its ears in the image than the track's predicted face does, each by a
/// clear share of the torso: the track stands in the depth mirror of the
/// person (a head turned left seen as one turned right; shoulders, hips
/// and limbs project alike, the face does not).
fn face_mirrored(t: &Track, obs: &Observation) -> bool {
    let (nose, l, r) = (coco::NOSE, coco::LEFT_EAR, coco::RIGHT_EAR);
    if !facing::face_seen(obs) || obs.conf[l] <= 0.0 || obs.conf[r] <= 0.0 {
        return false;
    }
    if !(t.pred_ok[nose] && t.pred_ok[l] && t.pred_ok[r]) {
        return false;
    }
    let seen = facing::nose_aside(obs.uv[nose], obs.uv[l], obs.uv[r]);
    let pred = facing::nose_aside(t.pred_uv[nose], t.pred_uv[l], t.pred_uv[r]);
    let clear = MIRROR_NOSE_SHARE * t.pred_size;
    seen * pred < 0.0 && seen.abs() > clear && pred.abs() > clear
}

/// The box of a track's predicted keypoints (ideal pixels).
fn predicted_box(t: &Track) -> Option<(DVec2, DVec2)> {
    let seen = (t.pred_uv.iter().zip(&t.pred_ok)).filter(|(_, ok)| **ok);
    coco::bounds(seen.map(|(p, _)| *p))
}

/// A track's depth: its mid-hip's distance along the optical axis, m.
fn depth(t: &Track) -> f64 {
    coco::mid_hip(&t.sites).z
}

/// The floor contact of a fit to `obs`: the floor, the person's ankle
/// height, which feet may touch it and which are out of view; None
/// without a floor.
fn ground(cam: &Camera, skel: &Skeleton, touch: [bool; 2], obs: &Observation) -> Option<Ground> {
    cam.floor.map(|floor| Ground {
        floor,
        ankle_height: skel.dims.ankle_height,
        touch,
        hidden: stance::out_of_view(obs),
    })
}

/// Whether the learned pose prior weighs a fit to `obs`, of which `seen`
/// keypoints are seen: PRIOR_MIN_KEYPOINTS or more, both knees and both
/// ankles among them.
fn prior_weighs(obs: &Observation, seen: usize) -> bool {
    seen >= PRIOR_MIN_KEYPOINTS && coco::KNEES_AND_ANKLES.iter().all(|&k| obs.conf[k] > 0.0)
}

/// The root's three translation parameters of `q` (or of their velocity),
/// camera frame.
fn root(q: &[f64; NUM_DOFS]) -> DVec3 {
    DVec3::from_slice(&q[dof::TX..=dof::TZ])
}

/// How far from hidden track `t`'s predicted root a person who comes out
/// from behind someone may be confirmed and still be them (COME_OUT_M,
/// COME_OUT_DEPTH_SHARE, COME_OUT_MAX_M), m.
pub(super) fn come_out_radius(t: &Track) -> f64 {
    (COME_OUT_DEPTH_SHARE * depth(t)).clamp(COME_OUT_M, COME_OUT_MAX_M)
}

/// A hidden track moves on at its mean velocity (HIDDEN_VELOCITY_S) without
/// the part along its line of sight; so does its prediction `dt` on.
fn hide_velocity(t: &mut Track, dt: f64) {
    let at = root(&t.q);
    let ray = at.normalize_or_zero();
    t.vel_mean -= ray * t.vel_mean.dot(ray);
    for (a, v) in t.vel_mean.to_array().into_iter().enumerate() {
        t.vel[dof::TX + a] = v;
        t.q_pred[dof::TX + a] = at[a] + v * dt;
    }
}

/// Stores a fitted pose, `dt` seconds after the previous one, and updates
/// the smoothed velocity (its time constant is the same at any frame rate).
fn commit(cam: &Camera, t: &mut Track, q: [f64; NUM_DOFS], pose: &Pose, dt: f64) {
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
fn cap_radial_speed(vel: &mut [f64; NUM_DOFS], q: &[f64; NUM_DOFS]) {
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
fn predict(cam: &Camera, t: &mut Track, dt: f64, pose: &mut Pose) {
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
    for k in 0..NUM_KEYPOINTS {
        let p = t.skel.site(pose, k);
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
}

/// Paper eq. 4, normalised: the confidence-weighted mean distance between the
/// track's predicted keypoints and the detection's, over the track's 2D torso
/// length; also for the left/right mirrored detection. Returns the smaller
/// cost and whether it was the mirrored one.
fn association_cost(t: &Track, obs: &Observation) -> (f64, bool) {
    let cost = |mirror: bool| {
        let (mut sum, mut wsum, mut n) = (0.0, 0.0, 0);
        for k in 0..NUM_KEYPOINTS {
            let src = if mirror { MIRROR[k] } else { k };
            let c = obs.conf[src];
            if c <= 0.0 || !t.pred_ok[k] {
                continue;
            }
            sum += c * t.pred_uv[k].distance(obs.uv[src]);
            wsum += c;
            n += 1;
        }
        if n < MIN_SHARED {
            f64::INFINITY
        } else {
            sum / wsum / t.pred_size
        }
    };
    let (plain, mirrored) = (cost(false), cost(true));
    // Prefer the detection as given unless mirroring is clearly better.
    if mirrored < 0.7 * plain {
        (mirrored, true)
    } else {
        (plain, false)
    }
}

fn mirrored(o: &Observation) -> Observation {
    let mut m = *o;
    for k in 0..NUM_KEYPOINTS {
        m.uv[k] = o.uv[MIRROR[k]];
        m.conf[k] = o.conf[MIRROR[k]];
        m.to_raw[k] = o.to_raw[MIRROR[k]];
    }
    m
}

#[cfg(test)]
#[path = "tracker_tests.rs"]
mod tests;

#[cfg(test)]
#[path = "occlusion_tests.rs"]
mod occlusion_tests;
