//! The multi-person tracker: one `step` per frame takes that frame's
//! detections, associates them with the tracked skeletons (paper 4.3, eq. 4),
//! fits every matched skeleton (eq. 1), starts candidates from unassigned
//! detections, starts a drifted track again from the detection over it
//! (both in `starts.rs`), keeps tracks hidden behind someone nearer or gone
//! out of view (`hiding.rs`) and ends tracks whose detections vanish (the
//! scene update); the prediction between fits is in `motion.rs`.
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
use crate::camera::Camera;
use crate::coco::{self, MIRROR, NUM_KEYPOINTS};
use crate::config::{Config, FitConfig, TrackingConfig};
use crate::fit::energy::ACCEL_ROBUST_RAD;
use crate::fit::{
    self, Ground, Observation, Posture, PostureMode, Problem, Schedule, Solver, Weights, Workspace,
};
use crate::formats::DetPerson;
use glam::{DMat2, DVec2, DVec3};

#[path = "hiding.rs"]
mod hiding;
#[path = "lowered.rs"]
mod lowered;
#[path = "motion.rs"]
mod motion;
#[path = "starts.rs"]
mod starts;

use hiding::*;
pub use motion::REF_DT;
use motion::*;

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
/// A last fit holding the eyes under this share of stature (standing
/// straight: 0.936) shows someone not upright, whose eye height is no
/// height sample (`refine_height`). The fit's own straight-legged walkers
/// and runners stand at 0.88-0.94. Measured on the tuning part (street and
/// kiosk 48 seeds, moves 24) at 0.82, 0.86, 0.88, 0.90 and 0.92: at 0.86
/// the bends' MPJPE 196.6 -> 177.4 mm, jumps' root 5.34 -> 4.46 %, the
/// sitter's 139.9 -> 134.8 mm, counts, switches and duplicates unchanged;
/// at 0.90 the sitter's 124.9 but street duplicates 87 -> 113.
const UPRIGHT_EYE_SHARE: f64 = 0.86;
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
/// The share of `fit.w_pose` (the pull towards the neutral posture) that
/// weighs a fit the learned prior weighs (`prior_weighs`: seen from 12
/// keypoints or more, the knees and ankles among them). Over someone seen
/// whole the image tells the pose, and the full pull held a bender's
/// trunk and knees, a striker's arms and a sitter's thighs nearer
/// standing straight than the image showed; over someone seen in part it
/// holds what the image does not show, and a weaker pull everywhere lost
/// the kiosk's dancer half hidden behind the striker (tuning seed 51: the
/// fit drifted 1.2 m away in depth and was lost, count 0.994 -> 0.564 at
/// w_pose 1.5). Chosen on the tuning part (street and kiosk 48 seeds,
/// kiosk 49-96, moves, then every other tuning scene; `mocapd fit` and
/// `eval` per seed) at 1 (before), 0.67, 0.5 and 0.33: at 0.5 benders
/// 147.4 -> 133.1 mm (kiosk 49-96: 146.1 -> 129.4), strikers 107.5 ->
/// 101.2, the sitter 108.6 -> 92.9, kicks 90.1 -> 82.3, runners 149.2 ->
/// 145.8, jumpers 106.4 -> 103.2, walkers 86.1 -> 84.8; street 0.960 / 49
/// / 50 -> 0.961 / 46 / 46, kiosk 49-96 0.977 / 5 / 2 -> 0.978 / 4 / 1;
/// the scripted walk 52.1 -> 52.4, the turn 37.6 -> 39.0. At 0.33 kiosk
/// 49-96 duplicates 6, at 0.67 20.
const POSE_SHARE_SEEN_WHOLE: f64 = 0.5;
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
    /// Where the root has been over about IN_PLACE_S (its mean position),
    /// how far from it on average (m), and for how long those means have
    /// run (s): whether the person stays in place (`in_place`).
    home: DVec3,
    roam: f64,
    home_s: f64,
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
    /// `pred_size`, or GATE_UPRIGHT_SHARE of the torso's length at its
    /// depth if larger: the unit of the gates in torso lengths.
    gate_size: f64,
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
    /// Held after it was lost in view, not gone out of view: its person may
    /// have outrun the coasting track (`whose`).
    lost_in_view: bool,
    /// Matches in a row to a detection with left and right swapped.
    swap_run: u32,
    /// Matches in a row whose seen nose lies on the other side of the
    /// ears than the track's (`face_mirrored`).
    mirror_run: u32,
    /// The posture its fit holds it to (`fit.posture`).
    posture: Posture,
    /// Its legs unseen and its fitted hips low or its upright stance
    /// short: the posture the prior holds it to (`lowered`).
    lowered: lowered::Lowered,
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
    /// Track-frames fitted crouched by their low hips (`lowered`), the
    /// image showing no seat.
    pub lowered: u64,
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
            home: DVec3::ZERO,
            roam: 0.0,
            home_s: 0.0,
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
            gate_size: 1.0,
            q_pred: [0.0; NUM_DOFS],
            active: false,
            in_view: false,
            feet: Feet::default(),
            hidden_by: None,
            away: false,
            held_at: DVec3::ZERO,
            lost_in_view: false,
            swap_run: 0,
            in_clear: false,
            size_err: 0.0,
            mirror_run: 0,
            posture: Posture::Standing,
            lowered: lowered::Lowered::default(),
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
        self.second_chance(nd, true);
        self.second_chance(nd, false);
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
        let prior_height = self.track_cfg.default_height_m;
        let prior_posture = lowered::prior_posture(
            self.posture,
            &self.cam,
            prior_height,
            t,
            obs,
            self.overlapped_now[i],
        );
        self.stats.lowered += u64::from(prior_posture != t.posture);
        let mut w = weights(
            &self.fit_cfg,
            t.pred_size * obs.raw_scale(),
            self.dt,
            prior_posture,
        );
        let seen = init::seen(obs);
        if prior_weighs(obs, seen) {
            w.w_pose *= POSE_SHARE_SEEN_WHOLE;
        } else {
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

/// Adds this frame's height sample while the estimate is not frozen. A
/// person whose last fit held the eyes clearly low (under
/// UPRIGHT_EYE_SHARE of stature: seated, crouched, bent, sitting down) or
/// who is seen seated gives no sample, and the frame does not count
/// towards the freeze, so a person first seen seated is measured once
/// they stand.
///
/// The sample takes the eyes at the share of stature the last fit held
/// them at (from UPRIGHT_EYE_SHARE up to standing straight's 0.936; the
/// first fit's sample takes them straight). Taken for straight throughout
/// (until 2026-12-24), people who walk, run and stand on bent knees (the
/// clips' performers hold their eyes at 0.83-0.90 of stature) were
/// measured short (street tuning seeds 1-48: walkers 7.1 % short), which
/// the fit made up for by placing them nearer. Measured on the tuning
/// part (street and kiosk 48 seeds, then every other tuning scene):
/// street walkers' roots 2.71 -> 2.23 % of depth, basketball 2.55 ->
/// 2.23, jumpers 5.15 -> 4.68, walkers 7.1 -> 5.0 % short; kiosk count
/// 0.977 -> 0.976. A straight-legged fit of someone on bent knees still
/// measures them short.
///
/// Where no foot is on the floor the sample is the hips' and eyes' of an
/// upright stance: the image's edge cutting off the legs
/// (`stature::upper_height_sample`), or furniture hiding them while the
/// prior holds the track standing (`lowered::upright_sample`).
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
    let ankle_height = t.skel.dims.ankle_height;
    // Where the last fit held the eyes: the sample takes them there.
    let share = floor
        .filter(|_| t.fitted > 0)
        .map(|f| stature::eye_share(f, &t.sites, ankle_height, t.height_m));
    if share.is_some_and(|s| s < UPRIGHT_EYE_SHARE) {
        return;
    }
    // Feet on the floor, else the hips and eyes of someone whose legs the
    // image's lower edge cuts off, or furniture hides (`lowered`).
    let sample = floor.and_then(|f| {
        stature::height_sample(cam, f, obs, ankle_height, touch, share).or_else(|| {
            // Where the last fit held the face off the hips' vertical.
            let ahead = match t.fitted {
                0 => DVec3::ZERO,
                _ => stature::eyes_ahead(f, &t.sites),
            };
            if stature::legs_below_image(cam, obs) {
                stature::upper_height_sample(cam, f, obs, ahead)
            } else {
                lowered::upright_sample(cam, f, cfg.default_height_m, t, obs, ahead)
            }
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

/// Paper eq. 4, normalised: the confidence-weighted mean distance between the
/// track's predicted keypoints and the detection's, over the track's 2D torso
/// length (`gate_size`); also for the left/right mirrored detection. Returns the smaller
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
            sum / wsum / t.gate_size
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
