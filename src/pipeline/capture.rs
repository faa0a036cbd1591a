//! The capture thread: reads frames from the source into the latest-frame
//! slot, paces file sources at their own rate (`pace = "realtime"`) or not
//! at all (`"fast"`), starts a file again at its end (`loop`), and keeps a
//! live camera going: a lost camera is logged, counted and reopened with
//! backoff, never fatal once it has delivered frames.

use super::slot::{Captured, Slot};
use super::stats::Stats;
use crate::config::{Pace, SourceConfig};
use crate::source::{FrameSource, SourceError};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Opens the source anew (after a lost camera, or to loop a file).
pub type Opener = Box<dyn FnMut() -> Result<Box<dyn FrameSource>, SourceError> + Send>;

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

impl Capture {
    /// Runs until the stream ends, `stop` is set or the slot closes; closes
    /// the slot on the way out. A file source's error ends the run with it.
    pub fn run(mut self) -> Result<(), SourceError> {
        let r = self.frames();
        self.slot.close();
        r
    }

    fn frames(&mut self) -> Result<(), SourceError> {
        let mut buf = Captured::default();
        // Loop playback: offsets added to the file's own index and time.
        let (mut index_base, mut t_base) = (self.index_base, self.t_base);
        let (mut last_index, mut last_t) = (None::<u64>, 0.0f64);
        let mut period = 1.0 / self.cfg.fps;
        let mut clock: Option<(Instant, f64)> = None;
        // Skipped frames of the sources replaced so far (reopens, loops).
        let mut skipped_before = 0;
        while !self.stop.load(Ordering::Relaxed) {
            let got = match self.source.next_frame(&mut buf.frame) {
                Ok(got) => got,
                Err(e) if self.live && !self.stop.load(Ordering::Relaxed) => {
                    skipped_before += self.source.skipped_frames();
                    self.lost(&e);
                    // The reopened camera counts from 0: continue the run's
                    // frame numbers and time, as a loop does.
                    if let Some(i) = last_index.take() {
                        index_base = i + 1;
                        t_base = last_t + period;
                    }
                    continue;
                }
                Err(e) => return Err(e),
            };
            if !got {
                if !self.cfg.loop_ || last_index.is_none() {
                    return Ok(());
                }
                // Design: t keeps rising one frame period past the last frame.
                index_base = last_index.map_or(0, |i| i + 1);
                t_base = last_t + period;
                skipped_before += self.source.skipped_frames();
                self.source = (self.reopen)()?;
                last_index = None;
                continue;
            }
            buf.frame.index += index_base;
            buf.frame.t += t_base;
            if let Some(prev) = last_index.filter(|&p| buf.frame.index > p) {
                let dt = (buf.frame.t - last_t) / (buf.frame.index - prev) as f64;
                if dt > 0.0 {
                    period = dt;
                }
            }
            last_index = Some(buf.frame.index);
            last_t = buf.frame.t;
            if self.cfg.pace == Pace::Realtime && !self.live {
                let (start, t0) = *clock.get_or_insert((Instant::now(), buf.frame.t));
                let due = start + Duration::from_secs_f64((buf.frame.t - t0).max(0.0));
                sleep_until(due, &self.stop);
            }
            self.stats.skipped_source.store(
                skipped_before + self.source.skipped_frames(),
                Ordering::Relaxed,
            );
            self.stats.frames_in.fetch_add(1, Ordering::Relaxed);
            match self.slot.put(&mut buf) {
                Ok(true) => {
                    self.stats.dropped_capture.fetch_add(1, Ordering::Relaxed);
                }
                Ok(false) => {}
                Err(_closed) => {
                    // Read while the pipeline stopped: in, never processed.
                    self.stats.dropped_capture.fetch_add(1, Ordering::Relaxed);
                    return Ok(());
                }
            }
        }
        Ok(())
    }

    /// A live camera stopped: log, count, reopen with backoff until it is
    /// back or the daemon stops.
    fn lost(&mut self, e: &SourceError) {
        self.stats.camera_lost.fetch_add(1, Ordering::Relaxed);
        tracing::error!(cause = %e, "camera lost; reopening with backoff");
        let mut wait = BACKOFF.0;
        while !self.stop.load(Ordering::Relaxed) {
            sleep_until(Instant::now() + wait, &self.stop);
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
