//! Track lifecycle: an I/O-free, allocation-free state machine per track
//! (Candidate -> Confirmed -> Deleted), the run-wide track id allocator, and
//! the `Entered` / `Left` events handed to sinks.
//!
//! Rules:
//! * A track is born as a Candidate from an unassigned detection (which
//!   detections qualify is the tracker's business, not decided here).
//! * A *hit* is a matched detection scoring `>= keep_score`; anything else (no
//!   match, or a match below `keep_score`) is a *miss*.
//! * A Candidate is confirmed after `birth_frames` consecutive hits, the birth
//!   detection counting as hit 1, once one of them scored above `birth_score`
//!   (alpha); it gets its id and emits `Entered` then. A
//!   Candidate that misses once is deleted silently (it was never reported).
//! * A Confirmed track is deleted once it has been missed for `death_s`
//!   seconds of stream time (the misses' frame intervals added up), or, when
//!   `death_frames` is set instead, after that many consecutive misses, and
//!   emits `Left`; a hit resets both. Seconds keep the rule the same at any
//!   frame rate and when the daemon drops frames; frames are the legacy rule.
//! * A confirmed track missed while hidden behind a nearer person (the
//!   tracker tells) lives up to `occlusion_s` of misses instead (never less
//!   than `death_s`); missed and no longer hidden, `death_s` applies again.
//! * A confirmed track the tracker holds (gone out of view, or lost in
//!   view) lives up to `away_s` of misses (never less than `death_s`).
//! * `force_delete` deletes at once (e.g. the track left the image).
//! * A candidate whose confirming hit (`would_confirm`) the tracker finds
//!   to be a hidden confirmed track's person may `take_over` that track:
//!   confirmed under its id, the other deleted, and no event either way.
//! * Deleted is terminal: further calls are no-ops returning no event.
//!
//! Ids are allocated at confirmation, not at birth, so candidates that die
//! never consume an id and the ids seen by sinks are dense: 1, 2, 3, ...

use crate::config::TrackingConfig;

/// Where a track is in its life.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Not yet reported; `hits` consecutive hits so far (0 only between
    /// [`Lifecycle::new_candidate`] and the birth detection's `on_hit`).
    Candidate { hits: u32 },
    /// Reported to sinks under `id`; `misses` consecutive misses so far.
    Confirmed { id: u32, misses: u32 },
    /// Terminal.
    Deleted,
}

/// What sinks are told.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    /// A track was confirmed and is reported from now on.
    Entered { id: u32 },
    /// A confirmed track was deleted.
    Left { id: u32 },
}

/// Lifecycle thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LifecycleParams {
    /// Consecutive hits needed to confirm a candidate (0 behaves as 1).
    pub birth_frames: u32,
    /// Seconds of consecutive misses that delete a confirmed track.
    pub death_s: f64,
    /// If set, consecutive missed frames that delete a confirmed track
    /// instead of `death_s` (0 behaves as 1).
    pub death_frames: Option<u32>,
    /// Seconds of misses a hidden confirmed track survives.
    pub occlusion_s: f64,
    /// Seconds of misses a held confirmed track survives (gone out of
    /// view, or lost in view).
    pub away_s: f64,
    /// A matched detection scoring below this counts as a miss.
    pub keep_score: f64,
    /// A candidate is confirmed only once one of its detections scored above
    /// this (the paper's alpha); until then it waits, tracked but unreported.
    pub birth_score: f64,
}

impl From<&TrackingConfig> for LifecycleParams {
    fn from(t: &TrackingConfig) -> Self {
        LifecycleParams {
            birth_frames: t.birth_frames,
            death_s: t.death_s,
            death_frames: t.death_frames,
            occlusion_s: t.occlusion_s,
            away_s: t.away_s,
            keep_score: t.keep_score,
            birth_score: t.birth_score,
        }
    }
}

/// Hands out track ids 1, 2, 3, ... never reusing one within a run.
#[derive(Debug, Clone)]
pub struct IdAllocator {
    next: u32,
}

impl Default for IdAllocator {
    fn default() -> Self {
        Self::new()
    }
}

impl IdAllocator {
    /// The first id handed out is 1.
    pub fn new() -> Self {
        IdAllocator { next: 1 }
    }

    /// Continues a run whose ids up to `allocated` were handed out (the
    /// daemon rebuilding its pipeline on SIGHUP), so none is reused.
    pub fn continuing(allocated: u32) -> Self {
        IdAllocator {
            next: allocated.saturating_add(1),
        }
    }

    /// A fresh id, strictly greater than every previous one.
    ///
    /// # Panics
    ///
    /// After `u32::MAX` ids, rather than reusing one.
    pub fn allocate(&mut self) -> u32 {
        let id = self.next;
        self.next = id.checked_add(1).expect("IdAllocator: track ids exhausted");
        id
    }

    /// Number of ids handed out so far.
    pub fn allocated(&self) -> u32 {
        self.next - 1
    }
}

/// The lifecycle of one track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lifecycle {
    phase: Phase,
    frames: u32,
    /// Best detection score seen while a candidate.
    peak: f64,
    /// Stream seconds since the last hit of a confirmed track.
    missed_s: f64,
}

impl Lifecycle {
    /// A fresh Candidate with no hits yet. The tracker must feed the birth
    /// detection to [`Lifecycle::on_hit`] in the birth frame (it counts as
    /// hit 1, so `birth_frames <= 1` confirms right there); the tests'
    /// `Lifecycle::spawn` does both at once.
    pub fn new_candidate() -> Lifecycle {
        Lifecycle {
            phase: Phase::Candidate { hits: 0 },
            frames: 0,
            peak: f64::NEG_INFINITY,
            missed_s: 0.0,
        }
    }

    /// `new_candidate` followed by `on_hit(score, ..)` for the birth
    /// detection (the tracker goes through its own `life_hit` instead).
    #[cfg(test)]
    pub fn spawn(
        score: f64,
        p: &LifecycleParams,
        ids: &mut IdAllocator,
    ) -> (Lifecycle, Option<Event>) {
        let mut lc = Lifecycle::new_candidate();
        let ev = lc.on_hit(score, 0.0, p, ids);
        (lc, ev)
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The id, only while Confirmed (candidates have none; a deleted track's
    /// id was carried by its `Left` event).
    pub fn id(&self) -> Option<u32> {
        match self.phase {
            Phase::Confirmed { id, .. } => Some(id),
            _ => None,
        }
    }

    pub fn is_candidate(&self) -> bool {
        matches!(self.phase, Phase::Candidate { .. })
    }

    pub fn is_confirmed(&self) -> bool {
        matches!(self.phase, Phase::Confirmed { .. })
    }

    pub fn is_deleted(&self) -> bool {
        self.phase == Phase::Deleted
    }

    /// Frame steps (`on_hit` / `on_miss`) applied since creation, the birth
    /// frame's included and the deleting step included; frozen once deleted.
    pub fn frames_since_birth(&self) -> u32 {
        self.frames
    }

    /// This frame the track was matched to a detection scoring `score`. A
    /// score below `keep_score` (or NaN) is handled exactly as [`Lifecycle::on_miss`].
    /// Returns `Entered` on confirmation, `Left` if the low score deleted a
    /// confirmed track.
    /// `dt` is the stream time since the previous frame, seconds.
    pub fn on_hit(
        &mut self,
        score: f64,
        dt: f64,
        p: &LifecycleParams,
        ids: &mut IdAllocator,
    ) -> Option<Event> {
        if score.is_nan() || score < p.keep_score {
            return self.on_miss(dt, p);
        }
        if self.is_deleted() {
            return None;
        }
        let confirm = self.would_confirm(score, p);
        self.frames = self.frames.saturating_add(1);
        match self.phase {
            Phase::Deleted => None,
            Phase::Candidate { hits } => {
                let hits = hits.saturating_add(1);
                self.peak = self.peak.max(score);
                if confirm {
                    let id = ids.allocate();
                    self.phase = Phase::Confirmed { id, misses: 0 };
                    Some(Event::Entered { id })
                } else {
                    self.phase = Phase::Candidate { hits };
                    None
                }
            }
            Phase::Confirmed { id, .. } => {
                self.phase = Phase::Confirmed { id, misses: 0 };
                self.missed_s = 0.0;
                None
            }
        }
    }

    /// Seconds missed since the last hit.
    pub fn missed_s(&self) -> f64 {
        self.missed_s
    }

    /// Whether a hit scoring `score` would confirm this candidate: the
    /// rule `on_hit` confirms by, without doing it.
    pub fn would_confirm(&self, score: f64, p: &LifecycleParams) -> bool {
        let Phase::Candidate { hits } = self.phase else {
            return false;
        };
        score >= p.keep_score
            && hits.saturating_add(1) >= p.birth_frames.max(1)
            && self.peak.max(score) > p.birth_score
    }

    /// The hit that confirms this candidate (`would_confirm`) taken as the
    /// person of confirmed track `from` found again: this one is confirmed
    /// under `from`'s id and `from` is deleted silently, so no id is
    /// allocated and no event emitted (the person never left). Nothing
    /// happens unless this is a candidate and `from` is confirmed.
    pub fn take_over(&mut self, from: &mut Lifecycle) {
        let (Phase::Candidate { .. }, Some(id)) = (self.phase, from.id()) else {
            return;
        };
        self.frames = self.frames.saturating_add(1);
        self.phase = Phase::Confirmed { id, misses: 0 };
        self.missed_s = 0.0;
        from.phase = Phase::Deleted;
    }

    /// This frame (`dt` seconds after the previous one) the track got no
    /// matched detection. Deletes a candidate silently; returns `Left` when a
    /// confirmed track has been missed for `death_s` (or `death_frames`).
    pub fn on_miss(&mut self, dt: f64, p: &LifecycleParams) -> Option<Event> {
        self.miss(dt, p, None)
    }

    /// A miss while hidden behind a nearer person: as [`Lifecycle::on_miss`]
    /// but a confirmed track lives `occlusion_s` (at least `death_s`).
    pub fn on_hidden(&mut self, dt: f64, p: &LifecycleParams) -> Option<Event> {
        self.miss(dt, p, Some(p.occlusion_s))
    }

    /// A miss while held (gone out of view, or lost in view): as
    /// [`Lifecycle::on_miss`] but a confirmed track lives `away_s` (at
    /// least `death_s`).
    pub fn on_away(&mut self, dt: f64, p: &LifecycleParams) -> Option<Event> {
        self.miss(dt, p, Some(p.away_s))
    }

    /// A miss; a confirmed track lives `life_s` of misses (at least
    /// `death_s`) if given, else `death_s` (or `death_frames`).
    fn miss(&mut self, dt: f64, p: &LifecycleParams, life_s: Option<f64>) -> Option<Event> {
        if self.is_deleted() {
            return None;
        }
        self.frames = self.frames.saturating_add(1);
        match self.phase {
            Phase::Deleted => None,
            Phase::Candidate { .. } => {
                self.phase = Phase::Deleted;
                None
            }
            Phase::Confirmed { id, misses } => {
                let misses = misses.saturating_add(1);
                self.missed_s += dt;
                let dead = match (life_s, p.death_frames) {
                    (Some(s), _) => self.missed_s >= s.max(p.death_s) - 1e-9,
                    (None, Some(n)) => misses >= n.max(1),
                    // A hair of slack: 8 frames at 30 fps are 0.2666.. s.
                    (None, None) => self.missed_s >= p.death_s - 1e-9,
                };
                if dead {
                    self.phase = Phase::Deleted;
                    Some(Event::Left { id })
                } else {
                    self.phase = Phase::Confirmed { id, misses };
                    None
                }
            }
        }
    }

    /// Deletes now: `Left` for a confirmed track, nothing for a candidate or
    /// an already deleted track. Does not count as a frame step.
    pub fn force_delete(&mut self) -> Option<Event> {
        let ev = match self.phase {
            Phase::Confirmed { id, .. } => Some(Event::Left { id }),
            _ => None,
        };
        self.phase = Phase::Deleted;
        ev
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1.0 / 30.0;

    fn params(birth: u32, death: u32) -> LifecycleParams {
        LifecycleParams {
            birth_frames: birth,
            death_s: 0.0,
            death_frames: Some(death),
            occlusion_s: 0.0,
            away_s: 0.0,
            keep_score: 0.3,
            birth_score: 0.25,
        }
    }

    /// `params(1, 1)` with death in seconds (`death_s` 0.25) and the given
    /// lives of hidden and held tracks.
    fn in_seconds(occlusion_s: f64, away_s: f64) -> LifecycleParams {
        LifecycleParams {
            death_s: 0.25,
            death_frames: None,
            occlusion_s,
            away_s,
            ..params(1, 1)
        }
    }

    #[test]
    fn a_hidden_track_lives_occlusion_s_and_dies_at_death_s_once_unhidden() {
        let p = in_seconds(1.0, 0.0);
        let mut ids = IdAllocator::new();
        let (mut lc, _) = Lifecycle::spawn(0.9, &p, &mut ids);
        // 29 hidden misses (0.97 s) keep it; the 30th deletes it.
        for _ in 0..29 {
            assert_eq!(lc.on_hidden(DT, &p), None);
        }
        assert_eq!(lc.on_hidden(DT, &p), Some(Event::Left { id: 1 }));
        // Hidden for 0.5 s, then missed in plain view: past death_s, gone.
        let (mut lc, _) = Lifecycle::spawn(0.9, &p, &mut ids);
        for _ in 0..15 {
            assert_eq!(lc.on_hidden(DT, &p), None);
        }
        assert_eq!(lc.on_miss(DT, &p), Some(Event::Left { id: 2 }));
        // A hit resets the clock; occlusion_s below death_s is death_s.
        let (mut lc, _) = Lifecycle::spawn(0.9, &p, &mut ids);
        for _ in 0..20 {
            lc.on_hidden(DT, &p);
        }
        lc.on_hit(0.9, DT, &p, &mut ids);
        assert_eq!(lc.on_miss(DT, &p), None);
        let short = LifecycleParams {
            occlusion_s: 0.1,
            ..p
        };
        let (mut lc, _) = Lifecycle::spawn(0.9, &short, &mut ids);
        for _ in 0..7 {
            assert_eq!(lc.on_hidden(DT, &short), None, "death_s still holds");
        }
    }

    #[test]
    fn a_held_track_lives_away_s_hidden_ones_occlusion_s() {
        let p = in_seconds(1.0, 2.0);
        let mut ids = IdAllocator::new();
        let (mut lc, _) = Lifecycle::spawn(0.9, &p, &mut ids);
        // Missed 0.5 s in view, then held: away_s counts from the last hit.
        for _ in 0..7 {
            assert_eq!(lc.on_miss(DT, &p), None);
        }
        for _ in 7..59 {
            assert_eq!(lc.on_away(DT, &p), None, "held past occlusion_s");
        }
        assert_eq!(lc.on_away(DT, &p), Some(Event::Left { id: 1 }));
        // away_s below death_s is death_s.
        let short = LifecycleParams { away_s: 0.0, ..p };
        let (mut lc, _) = Lifecycle::spawn(0.9, &short, &mut ids);
        for _ in 0..7 {
            assert_eq!(lc.on_away(DT, &short), None, "death_s still holds");
        }
        assert_eq!(lc.on_away(DT, &short), Some(Event::Left { id: 2 }));
    }

    #[test]
    fn confirmation_waits_for_a_detection_above_alpha() {
        let p = LifecycleParams {
            birth_score: 0.5,
            ..params(2, 3)
        };
        let mut ids = IdAllocator::new();
        let mut lc = Lifecycle::new_candidate();
        for _ in 0..5 {
            assert_eq!(
                lc.on_hit(0.4, DT, &p, &mut ids),
                None,
                "tracked, not confirmed"
            );
            assert!(lc.is_candidate());
        }
        assert_eq!(
            lc.on_hit(0.6, DT, &p, &mut ids),
            Some(Event::Entered { id: 1 })
        );
        // Once confirmed, hits above keep_score keep it alive whatever alpha is.
        assert_eq!(lc.on_hit(0.35, DT, &p, &mut ids), None);
        assert!(lc.is_confirmed());
    }

    #[test]
    fn would_confirm_says_what_on_hit_does() {
        let p = LifecycleParams {
            birth_score: 0.5,
            ..params(3, 3)
        };
        let mut ids = IdAllocator::new();
        for scores in [
            [0.9, 0.9, 0.9],
            [0.4, 0.4, 0.4],
            [0.4, 0.4, 0.6],
            [0.9, 0.9, 0.2],
        ] {
            let mut lc = Lifecycle::new_candidate();
            for s in scores {
                let would = lc.would_confirm(s, &p);
                let ev = lc.on_hit(s, DT, &p, &mut ids);
                assert_eq!(
                    would,
                    matches!(ev, Some(Event::Entered { .. })),
                    "{scores:?}"
                );
            }
        }
        let (lc, _) = confirmed(&mut ids);
        assert!(!lc.would_confirm(0.9, &p), "confirmed already");
        assert!(!Lifecycle::new_candidate().would_confirm(f64::NAN, &params(1, 1)));
    }

    #[test]
    fn a_candidate_taking_over_a_confirmed_track_keeps_its_id_silently() {
        let p = params(2, 3);
        let mut ids = IdAllocator::new();
        let (mut hidden, id) = confirmed(&mut ids);
        let mut cand = Lifecycle::new_candidate();
        assert_eq!(cand.on_hit(0.9, DT, &p, &mut ids), None);
        cand.take_over(&mut hidden);
        assert_eq!(cand.phase(), Phase::Confirmed { id, misses: 0 });
        assert!(hidden.is_deleted());
        assert_eq!(ids.allocated(), 1, "no id spent");
        assert_eq!(cand.frames_since_birth(), 2);
        // It lives on as any confirmed track; the deleted one stays silent.
        assert_eq!(cand.on_miss(DT, &p), None);
        assert_eq!(hidden.force_delete(), None);
        // Only a candidate takes over, and only a confirmed track's id.
        let (mut a, a_id) = confirmed(&mut ids);
        let (mut b, _) = confirmed(&mut ids);
        a.take_over(&mut b);
        assert_eq!((a.id(), b.is_confirmed()), (Some(a_id), true));
        let mut c = Lifecycle::new_candidate();
        let mut d = Lifecycle::new_candidate();
        c.take_over(&mut d);
        assert!(c.is_candidate() && d.is_candidate());
    }

    /// A freshly confirmed track and its id.
    fn confirmed(ids: &mut IdAllocator) -> (Lifecycle, u32) {
        let (lc, ev) = Lifecycle::spawn(0.9, &params(1, 1), ids);
        let Some(Event::Entered { id }) = ev else {
            panic!("expected Entered, got {ev:?}");
        };
        (lc, id)
    }

    #[test]
    fn birth_after_exactly_n_hits() {
        for n in 1..=6 {
            let p = params(n, 5);
            let mut ids = IdAllocator::new();
            let mut lc = Lifecycle::new_candidate();
            assert_eq!(lc.phase(), Phase::Candidate { hits: 0 });
            for k in 1..n {
                assert_eq!(lc.on_hit(0.8, DT, &p, &mut ids), None);
                assert_eq!(lc.phase(), Phase::Candidate { hits: k });
                assert_eq!(lc.id(), None);
                assert!(lc.is_candidate() && !lc.is_confirmed());
            }
            assert_eq!(
                lc.on_hit(0.3, DT, &p, &mut ids),
                Some(Event::Entered { id: 1 })
            );
            assert_eq!(lc.phase(), Phase::Confirmed { id: 1, misses: 0 });
            assert_eq!(lc.id(), Some(1));
            assert_eq!(lc.frames_since_birth(), n);
        }
    }

    #[test]
    fn birth_frames_one_confirms_on_spawn() {
        let mut ids = IdAllocator::new();
        let (lc, ev) = Lifecycle::spawn(0.9, &params(1, 3), &mut ids);
        assert_eq!(ev, Some(Event::Entered { id: 1 }));
        assert!(lc.is_confirmed());
        let (lc, ev) = Lifecycle::spawn(0.9, &params(0, 3), &mut ids);
        assert_eq!(ev, Some(Event::Entered { id: 2 }));
        assert!(lc.is_confirmed());
    }

    #[test]
    fn candidate_miss_deletes_silently_without_id() {
        let p = params(3, 5);
        let mut ids = IdAllocator::new();
        let (mut lc, ev) = Lifecycle::spawn(0.9, &p, &mut ids);
        assert_eq!(ev, None);
        assert_eq!(lc.on_hit(0.9, DT, &p, &mut ids), None);
        assert_eq!(lc.on_miss(DT, &p), None);
        assert!(lc.is_deleted());
        assert_eq!(ids.allocated(), 0);
        assert_eq!(lc.frames_since_birth(), 3);
    }

    #[test]
    fn low_score_hit_counts_as_miss() {
        let p = params(2, 2);
        let mut ids = IdAllocator::new();
        let (mut cand, _) = Lifecycle::spawn(0.9, &p, &mut ids);
        assert_eq!(cand.on_hit(0.29, DT, &p, &mut ids), None);
        assert!(cand.is_deleted());
        let (mut cand, _) = Lifecycle::spawn(0.9, &p, &mut ids);
        assert_eq!(cand.on_hit(f64::NAN, DT, &p, &mut ids), None);
        assert!(cand.is_deleted());
        // A low-score birth detection kills the candidate at once.
        let (cand, ev) = Lifecycle::spawn(0.1, &p, &mut ids);
        assert_eq!((cand.is_deleted(), ev), (true, None));

        let (mut lc, id) = confirmed(&mut ids);
        assert_eq!(lc.on_hit(0.1, DT, &p, &mut ids), None);
        assert_eq!(lc.phase(), Phase::Confirmed { id, misses: 1 });
        assert_eq!(lc.on_hit(0.1, DT, &p, &mut ids), Some(Event::Left { id }));
        assert!(lc.is_deleted());
    }

    #[test]
    fn death_after_exactly_m_misses_and_hit_resets() {
        for m in 1..=6 {
            let p = params(1, m);
            let mut ids = IdAllocator::new();
            let (mut lc, id) = confirmed(&mut ids);
            // Almost dying, then a hit resets the count.
            for k in 1..m {
                assert_eq!(lc.on_miss(DT, &p), None);
                assert_eq!(lc.phase(), Phase::Confirmed { id, misses: k });
            }
            assert_eq!(lc.on_hit(0.5, DT, &p, &mut ids), None);
            assert_eq!(lc.phase(), Phase::Confirmed { id, misses: 0 });
            for _ in 1..m {
                assert_eq!(lc.on_miss(DT, &p), None);
                assert!(lc.is_confirmed());
            }
            assert_eq!(lc.on_miss(DT, &p), Some(Event::Left { id }));
            assert!(lc.is_deleted());
            assert_eq!(lc.id(), None);
            assert_eq!(lc.frames_since_birth(), 2 * m + 1);
        }
    }

    #[test]
    fn force_delete() {
        let p = params(3, 4);
        let mut ids = IdAllocator::new();
        let (mut cand, _) = Lifecycle::spawn(0.9, &p, &mut ids);
        assert_eq!(cand.force_delete(), None);
        assert!(cand.is_deleted());
        let (mut lc, id) = confirmed(&mut ids);
        lc.on_miss(DT, &p);
        assert_eq!(lc.force_delete(), Some(Event::Left { id }));
        assert!(lc.is_deleted());
        assert_eq!(lc.force_delete(), None);
    }

    #[test]
    fn deleted_is_terminal() {
        let p = params(1, 1);
        let mut ids = IdAllocator::new();
        let (mut lc, id) = confirmed(&mut ids);
        assert_eq!(lc.on_miss(DT, &p), Some(Event::Left { id }));
        let frozen = lc;
        for _ in 0..5 {
            assert_eq!(lc.on_hit(0.9, DT, &p, &mut ids), None);
            assert_eq!(lc.on_hit(0.0, DT, &p, &mut ids), None);
            assert_eq!(lc.on_miss(DT, &p), None);
            assert_eq!(lc.force_delete(), None);
        }
        assert_eq!(lc, frozen);
        assert_eq!(lc.phase(), Phase::Deleted);
        assert_eq!(ids.allocated(), 1, "a deleted track must not take ids");
    }

    #[test]
    fn ids_strictly_increase_never_reused() {
        let p = params(2, 1);
        let mut ids = IdAllocator::new();
        let mut last = 0u32;
        let mut entered = 0u32;
        for t in 0..1000u32 {
            let (mut lc, ev) = Lifecycle::spawn(0.9, &p, &mut ids);
            assert_eq!(ev, None);
            if t % 3 == 0 {
                // Dies as a candidate: consumes no id.
                assert_eq!(lc.on_miss(DT, &p), None);
                continue;
            }
            let Some(Event::Entered { id }) = lc.on_hit(0.9, DT, &p, &mut ids) else {
                panic!("expected confirmation");
            };
            assert!(id > last, "id {id} after {last}");
            last = id;
            entered += 1;
            assert_eq!(lc.on_miss(DT, &p), Some(Event::Left { id }));
        }
        assert_eq!(last, entered);
        assert_eq!(ids.allocated(), entered);
        assert_eq!(IdAllocator::default().allocate(), 1);
    }

    #[test]
    fn death_in_seconds_is_the_same_at_any_frame_rate() {
        let p = in_seconds(0.0, 0.0);
        // Frames to deletion at 30, 15 and 10 fps, and at 30 fps with every
        // other frame dropped (intervals of 2/30 s).
        for (dt, misses) in [(1.0 / 30.0, 8), (1.0 / 15.0, 4), (0.1, 3), (2.0 / 30.0, 4)] {
            let mut ids = IdAllocator::new();
            let (mut lc, id) = confirmed(&mut ids);
            for _ in 1..misses {
                assert_eq!(lc.on_miss(dt, &p), None, "dt {dt}");
            }
            assert_eq!(lc.on_miss(dt, &p), Some(Event::Left { id }), "dt {dt}");
        }
        // A hit resets the time missed.
        let mut ids = IdAllocator::new();
        let (mut lc, _) = confirmed(&mut ids);
        assert_eq!(lc.on_miss(0.2, &p), None);
        assert_eq!(lc.on_hit(0.9, 0.04, &p, &mut ids), None);
        assert_eq!(lc.on_miss(0.2, &p), None);
        assert!(lc.is_confirmed());
    }
}
