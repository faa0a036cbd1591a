//! The capture thread: reads frames from the source into the latest-frame
//! slot, paces file sources at their own rate (`pace = "realtime"`) or not
//! at all (`"fast"`), starts a file again at its end (`loop`), and keeps a
//! live camera going: a lost camera is logged, counted and reopened with
//! backoff, never fatal once it has delivered frames. A capture stopped
//! mid-stream hands its source over, so a reload can keep it.

use super::slot::{Captured, Slot};
use super::stats::Stats;
use crate::config::{Pace, SourceConfig};
use crate::source::{FrameSource, SourceError};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Opens the source anew (after a lost camera, or to loop a file).
pub type Opener = Box<dyn FnMut() -> Result<Box<dyn FrameSource>, SourceError> + Send>;

/// The frames this pipeline's sources skipped: those of the sources
/// replaced so far (reopens, loops) plus the current one's, less what a
/// source kept over a reload had skipped before this pipeline.
struct Skipped {
    retired: u64,
    earlier: u64,
}

impl Skipped {
    fn new(source: &dyn FrameSource) -> Skipped {
        Skipped {
            retired: 0,
            earlier: source.skipped_frames(),
        }
    }

    /// `source` is about to be replaced.
    fn retire(&mut self, source: &dyn FrameSource) {
        self.retired += source.skipped_frames() - self.earlier;
        self.earlier = 0;
    }

    fn total(&self, source: &dyn FrameSource) -> u64 {
        self.retired + source.skipped_frames() - self.earlier
    }
}

/// Backoff between reopen attempts of a lost camera.
const BACKOFF: (Duration, Duration) = (Duration::from_millis(250), Duration::from_secs(8));

pub struct Capture {
    pub source: Box<dyn FrameSource>,
    pub reopen: Opener,
    pub cfg: SourceConfig,
    pub live: bool,
    pub slot: Arc<Slot>,
    pub stats: Arc<Stats>,
    pub stop: Arc<AtomicBool>,
    /// Where frame numbers and stream time continue from (a rebuilt pipeline).
    pub index_base: u64,
    pub t_base: f64,
}

/// A source still mid-stream when its capture stopped, with the offsets its
/// frames continue with: a reload that keeps the source goes on from here.
pub struct Handover {
    pub source: Box<dyn FrameSource>,
    pub live: bool,
    pub index_base: u64,
    pub t_base: f64,
}

impl std::fmt::Debug for Handover {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Handover")
            .field("live", &self.live)
            .field("index_base", &self.index_base)
            .field("t_base", &self.t_base)
            .finish_non_exhaustive()
    }
}

/// How a capture ended.
pub struct CaptureEnd {
    pub result: Result<(), SourceError>,
    /// The source, when the capture was stopped before the stream ended.
    pub handover: Option<Handover>,
}

impl Capture {
    /// Runs until the stream ends, `stop` is set or the slot closes; closes
    /// the slot on the way out. A file source's error ends the run with it.
    pub fn run(mut self) -> CaptureEnd {
        let r = self.frames();
        self.slot.close();
        let handover = matches!(r, Ok(true)).then(|| Handover {
            source: self.source,
            live: self.live,
            index_base: self.index_base,
            t_base: self.t_base,
        });
        CaptureEnd {
            result: r.map(|_| ()),
            handover,
        }
    }

    /// True when stopped with the stream still going, false at its end.
    fn frames(&mut self) -> Result<bool, SourceError> {
        let mut buf = Captured::default();
        // Offsets added to the source's own index and time (loops, reopens,
        // a source kept over a reload) are `index_base` and `t_base`.
        let mut numbering = Numbering::new(1.0 / self.cfg.fps);
        let mut clock: Option<(Instant, f64)> = None;
        let mut skipped = Skipped::new(&*self.source);
        while !self.stop.load(Ordering::Relaxed) {
            let got = match self.source.next_frame(&mut buf.frame) {
                Ok(got) => got,
                Err(e) if self.live && !self.stop.load(Ordering::Relaxed) => {
                    skipped.retire(&*self.source);
                    self.lost(&e);
                    // The reopened camera counts from 0: continue the run's
                    // frame numbers and time, as a loop does.
                    if let Some((i, t)) = numbering.restart() {
                        (self.index_base, self.t_base) = (i, t);
                    }
                    continue;
                }
                Err(e) => return Err(e),
            };
            if !got {
                if !self.cfg.loop_ {
                    return Ok(false);
                }
                let Some((i, t)) = numbering.restart() else {
                    return Ok(false);
                };
                (self.index_base, self.t_base) = (i, t);
                skipped.retire(&*self.source);
                self.source = (self.reopen)()?;
                continue;
            }
            buf.frame.index += self.index_base;
            buf.frame.t += self.t_base;
            numbering.observe(buf.frame.index, buf.frame.t);
            if self.cfg.pace == Pace::Realtime && !self.live {
                let (start, t0) = *clock.get_or_insert((Instant::now(), buf.frame.t));
                let due = start + Duration::from_secs_f64((buf.frame.t - t0).max(0.0));
                sleep_until(due, &self.stop);
            }
            self.stats
                .skipped_source
                .store(skipped.total(&*self.source), Ordering::Relaxed);
            self.stats.frames_in.fetch_add(1, Ordering::Relaxed);
            match self.slot.put(&mut buf) {
                Ok(true) => {
                    self.stats.dropped_capture.fetch_add(1, Ordering::Relaxed);
                }
                Ok(false) => {}
                Err(_closed) => {
                    // Read while the pipeline stopped: in, never processed.
                    self.stats.dropped_capture.fetch_add(1, Ordering::Relaxed);
                    return Ok(true);
                }
            }
        }
        Ok(true)
    }

    /// A live camera stopped: log, count, reopen with backoff until it is
    /// back or the daemon stops.
    fn lost(&mut self, e: &SourceError) {
        self.stats.camera_lost.fetch_add(1, Ordering::Relaxed);
        tracing::error!(cause = %e, "camera lost; reopening with backoff");
        let mut wait = BACKOFF.0;
        while !self.stop.load(Ordering::Relaxed) {
            sleep_until(Instant::now() + wait, &self.stop);
            self.stats.reopen_attempts.fetch_add(1, Ordering::Relaxed);
            match (self.reopen)() {
                Ok(s) => {
                    tracing::warn!("camera back");
                    self.source = s;
                    return;
                }
                Err(e) => {
                    tracing::warn!(cause = %e, retry_in_s = wait.as_secs_f64(), "camera still lost");
                    wait = (wait * 2).min(BACKOFF.1);
                }
            }
        }
    }
}

/// Where a stream continues when it starts again (a loop, a reopened
/// camera, a rebuilt pipeline): the frame after the last one seen, one frame
/// period later, the period taken from the last two frames.
#[derive(Debug, Clone, Copy)]
pub struct Numbering {
    last: Option<(u64, f64)>,
    period: f64,
}

impl Numbering {
    /// `period`: the frame period assumed until two frames were seen.
    pub fn new(period: f64) -> Numbering {
        Numbering { last: None, period }
    }

    pub fn observe(&mut self, index: u64, t: f64) {
        if let Some((prev, prev_t)) = self.last.filter(|&(p, _)| index > p) {
            let dt = (t - prev_t) / (index - prev) as f64;
            if dt > 0.0 {
                self.period = dt;
            }
        }
        self.last = Some((index, t));
    }

    /// The frame number and time to continue from; None before any frame.
    pub fn next(&self) -> Option<(u64, f64)> {
        self.last.map(|(i, t)| (i + 1, t + self.period))
    }

    /// `next`, and forgets the last frame (the new stream counts from 0).
    pub fn restart(&mut self) -> Option<(u64, f64)> {
        let next = self.next();
        self.last = None;
        next
    }
}

/// Sleeps until `due`, waking early when `stop` is set.
fn sleep_until(due: Instant, stop: &AtomicBool) {
    const STEP: Duration = Duration::from_millis(50);
    loop {
        let left = due.saturating_duration_since(Instant::now());
        if left.is_zero() || stop.load(Ordering::Relaxed) {
            return;
        }
        std::thread::sleep(left.min(STEP));
    }
}
