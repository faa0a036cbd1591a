//! The daemon's counters: frames in and processed, frames dropped at capture
//! and per sink, cameras lost, capture-to-publish latency (a log-spaced
//! histogram, p50/p99 per interval), per-stage times and the persons in view.
//! Updated lock-free by every thread; `snapshot` turns one interval into the
//! JSON object the log line and the sinks' `stats` publish come from.

use serde::Serialize;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::Relaxed};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Latency buckets: 100 us * RATIO^i, up to about 20 s.
const BUCKETS: usize = 128;
const FIRST_US: f64 = 100.0;
const RATIO: f64 = 1.1;

/// One sink's counters.
#[derive(Debug, Default)]
pub struct SinkCounters {
    pub written: AtomicU64,
    /// Dropped from the sink's queue (the sink fell behind).
    pub dropped: AtomicU64,
    /// Left out by the sink's configured rate or its link's capacity.
    pub rate_limited: AtomicU64,
    /// Not delivered: the peer or device was away.
    pub undelivered: AtomicU64,
    pub errors: AtomicU64,
    /// The sink failed for good and takes nothing more.
    pub stopped: AtomicBool,
}

#[derive(Debug)]
pub struct Stats {
    started: Instant,
    pub frames_in: AtomicU64,
    pub dropped_capture: AtomicU64,
    pub processed: AtomicU64,
    pub camera_lost: AtomicU64,
    /// Attempts to reopen a lost camera (the watchdog counts them as life).
    pub reopen_attempts: AtomicU64,
    /// Frames the source read but could not deliver (damaged camera frames).
    pub skipped_source: AtomicU64,
    pub persons: AtomicU64,
    /// Detector inferences (a frame's full pass and its tiles).
    pub inferences: AtomicU64,
    /// Frames the detector also ran tiles on.
    pub tiled_frames: AtomicU64,
    /// Frames where a pass returned the model's maximum of persons.
    pub detector_saturated: AtomicU64,
    /// Frames with someone not tracked because `tracking.max_persons` were.
    pub over_max_persons: AtomicU64,
    detect_ns: AtomicU64,
    track_ns: AtomicU64,
    latency: [AtomicU64; BUCKETS],
    ids: Mutex<Vec<u32>>,
    sinks: Vec<(String, SinkCounters)>,
    last: Mutex<Last>,
}

/// Totals at the previous snapshot, for rates over the interval.
#[derive(Debug, Clone, Copy)]
struct Last {
    at: Instant,
    frames_in: u64,
    processed: u64,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SinkSnapshot {
    pub name: String,
    pub written: u64,
    pub dropped: u64,
    pub rate_limited: u64,
    pub undelivered: u64,
    pub errors: u64,
    pub stopped: bool,
}

/// One interval of the pipeline, as logged and published.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Snapshot {
    pub uptime_s: f64,
    pub interval_s: f64,
    pub fps_in: f64,
    pub fps_out: f64,
    pub frames_in: u64,
    pub frames_processed: u64,
    pub dropped_capture: u64,
    pub camera_lost: u64,
    pub skipped_source: u64,
    pub persons: u64,
    pub ids: Vec<u32>,
    pub inferences: u64,
    pub tiled_frames: u64,
    pub detector_saturated: u64,
    pub over_max_persons: u64,
    /// Capture to publish, over the interval; null without published frames.
    pub latency_p50_ms: Option<f64>,
    pub latency_p99_ms: Option<f64>,
    /// Mean per processed frame over the interval.
    pub detect_ms: Option<f64>,
    pub track_ms: Option<f64>,
    pub sinks: Vec<SinkSnapshot>,
}

impl Stats {
    /// Counters for a pipeline with the named sinks.
    pub fn new(sinks: &[&str]) -> Stats {
        let now = Instant::now();
        Stats {
            started: now,
            frames_in: AtomicU64::new(0),
            dropped_capture: AtomicU64::new(0),
            processed: AtomicU64::new(0),
            camera_lost: AtomicU64::new(0),
            reopen_attempts: AtomicU64::new(0),
            skipped_source: AtomicU64::new(0),
            persons: AtomicU64::new(0),
            inferences: AtomicU64::new(0),
            tiled_frames: AtomicU64::new(0),
            detector_saturated: AtomicU64::new(0),
            over_max_persons: AtomicU64::new(0),
            detect_ns: AtomicU64::new(0),
            track_ns: AtomicU64::new(0),
            latency: std::array::from_fn(|_| AtomicU64::new(0)),
            ids: Mutex::new(Vec::with_capacity(crate::config::MAX_PERSONS)),
            sinks: sinks
                .iter()
                .map(|s| (s.to_string(), SinkCounters::default()))
                .collect(),
            last: Mutex::new(Last {
                at: now,
                frames_in: 0,
                processed: 0,
            }),
        }
    }

    pub fn sink(&self, i: usize) -> &SinkCounters {
        &self.sinks[i].1
    }

    /// A processed frame: its stage times and who is in view.
    pub fn processed(&self, detect: Duration, track: Duration, ids: impl Iterator<Item = u32>) {
        self.processed.fetch_add(1, Relaxed);
        self.detect_ns.fetch_add(detect.as_nanos() as u64, Relaxed);
        self.track_ns.fetch_add(track.as_nanos() as u64, Relaxed);
        let mut v = self.ids.lock().unwrap_or_else(|e| e.into_inner());
        v.clear();
        v.extend(ids);
        self.persons.store(v.len() as u64, Relaxed);
    }

    /// A frame published `latency` after its capture.
    pub fn published(&self, latency: Duration) {
        self.latency[bucket(latency)].fetch_add(1, Relaxed);
    }

    /// The interval since the previous snapshot (its histogram and stage
    /// sums are reset), with running totals.
    pub fn snapshot(&self) -> Snapshot {
        let now = Instant::now();
        let frames_in = self.frames_in.load(Relaxed);
        let processed = self.processed.load(Relaxed);
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        let dt = (now - last.at).as_secs_f64().max(1e-9);
        let counts: Vec<u64> = self.latency.iter().map(|b| b.swap(0, Relaxed)).collect();
        let n_interval = processed - last.processed;
        let per_frame = |sum: &AtomicU64| {
            let s = sum.swap(0, Relaxed);
            (n_interval > 0).then(|| round2(s as f64 / n_interval as f64 / 1e6))
        };
        let snap = Snapshot {
            uptime_s: round2((now - self.started).as_secs_f64()),
            interval_s: round2(dt),
            fps_in: round2((frames_in - last.frames_in) as f64 / dt),
            fps_out: round2(n_interval as f64 / dt),
            frames_in,
            frames_processed: processed,
            dropped_capture: self.dropped_capture.load(Relaxed),
            camera_lost: self.camera_lost.load(Relaxed),
            skipped_source: self.skipped_source.load(Relaxed),
            persons: self.persons.load(Relaxed),
            ids: self.ids.lock().unwrap_or_else(|e| e.into_inner()).clone(),
            inferences: self.inferences.load(Relaxed),
            tiled_frames: self.tiled_frames.load(Relaxed),
            detector_saturated: self.detector_saturated.load(Relaxed),
            over_max_persons: self.over_max_persons.load(Relaxed),
            latency_p50_ms: quantile_ms(&counts, 0.5),
            latency_p99_ms: quantile_ms(&counts, 0.99),
            detect_ms: per_frame(&self.detect_ns),
            track_ms: per_frame(&self.track_ns),
            sinks: self
                .sinks
                .iter()
                .map(|(name, c)| SinkSnapshot {
                    name: name.clone(),
                    written: c.written.load(Relaxed),
                    dropped: c.dropped.load(Relaxed),
                    rate_limited: c.rate_limited.load(Relaxed),
                    undelivered: c.undelivered.load(Relaxed),
                    errors: c.errors.load(Relaxed),
                    stopped: c.stopped.load(Relaxed),
                })
                .collect(),
        };
        *last = Last {
            at: now,
            frames_in,
            processed,
        };
        snap
    }
}

impl Snapshot {
    /// The one-line human summary of the log.
    pub fn line(&self) -> String {
        let ms = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.1}"));
        let sinks: Vec<String> = self
            .sinks
            .iter()
            .map(|s| {
                let mut l = format!("{} {} written {} dropped", s.name, s.written, s.dropped);
                if s.rate_limited > 0 {
                    l += &format!(" {} rate-limited", s.rate_limited);
                }
                if s.undelivered > 0 {
                    l += &format!(" {} undelivered", s.undelivered);
                }
                if s.errors > 0 {
                    l += &format!(" {} errors", s.errors);
                }
                if s.stopped {
                    l += " (stopped)";
                }
                l
            })
            .collect();
        format!(
            "in {:.1} fps, out {:.1} fps; persons {} (ids {:?}); latency p50 {} ms p99 {} ms; \
             detect {} ms, track {} ms; frames {} in, {} processed, {} dropped at capture; {}{}",
            self.fps_in,
            self.fps_out,
            self.persons,
            self.ids,
            ms(self.latency_p50_ms),
            ms(self.latency_p99_ms),
            ms(self.detect_ms),
            ms(self.track_ms),
            self.frames_in,
            self.frames_processed,
            self.dropped_capture,
            sinks.join(", "),
            if self.camera_lost + self.skipped_source > 0 {
                format!(
                    "; camera lost {} time(s), {} damaged frame(s) skipped",
                    self.camera_lost, self.skipped_source
                )
            } else {
                String::new()
            }
        ) + &self.crowd_line()
    }

    /// What the count may miss, when anything: saturated detector passes and
    /// people beyond `tracking.max_persons`; and the tiles run.
    fn crowd_line(&self) -> String {
        let mut l = String::new();
        if self.tiled_frames > 0 {
            l += &format!(
                "; tiles on {} frame(s), {} inferences",
                self.tiled_frames, self.inferences
            );
        }
        if self.detector_saturated > 0 {
            l += &format!(
                "; detector saturated on {} frame(s)",
                self.detector_saturated
            );
        }
        if self.over_max_persons > 0 {
            l += &format!(
                "; {} frame(s) with more people than tracking.max_persons",
                self.over_max_persons
            );
        }
        l
    }
}

fn bucket(d: Duration) -> usize {
    let us = d.as_secs_f64() * 1e6;
    if us <= FIRST_US {
        return 0;
    }
    (((us / FIRST_US).ln() / RATIO.ln()).ceil() as usize).min(BUCKETS - 1)
}

/// The upper edge of the bucket holding the `q` quantile, ms.
fn quantile_ms(counts: &[u64], q: f64) -> Option<f64> {
    let n: u64 = counts.iter().sum();
    if n == 0 {
        return None;
    }
    let rank = ((n as f64 * q).ceil() as u64).max(1);
    let mut acc = 0;
    for (i, c) in counts.iter().enumerate() {
        acc += c;
        if acc >= rank {
            return Some(round2(FIRST_US * RATIO.powi(i as i32) / 1000.0));
        }
    }
    None
}

fn round2(v: f64) -> f64 {
    crate::formats::round(v, 1e2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn latency_quantiles_within_a_bucket() {
        let s = Stats::new(&["jsonl"]);
        for ms in 1..=100 {
            s.published(Duration::from_millis(ms));
        }
        let snap = s.snapshot();
        let (p50, p99) = (snap.latency_p50_ms.unwrap(), snap.latency_p99_ms.unwrap());
        assert!((50.0..=55.0).contains(&p50), "p50 {p50}");
        assert!((99.0..=109.0).contains(&p99), "p99 {p99}");
        // The next interval starts empty.
        assert_eq!(s.snapshot().latency_p50_ms, None);
    }

    #[test]
    fn rates_and_stage_means_are_per_interval() {
        let s = Stats::new(&["a", "b"]);
        s.frames_in.fetch_add(10, Relaxed);
        for _ in 0..4 {
            s.processed(
                Duration::from_millis(10),
                Duration::from_millis(2),
                [3, 5].into_iter(),
            );
        }
        s.sink(1).dropped.fetch_add(2, Relaxed);
        let snap = s.snapshot();
        assert_eq!((snap.frames_in, snap.frames_processed), (10, 4));
        assert_eq!((snap.detect_ms, snap.track_ms), (Some(10.0), Some(2.0)));
        assert_eq!((snap.persons, snap.ids.clone()), (2, vec![3, 5]));
        assert_eq!(snap.sinks[1].dropped, 2);
        assert!(
            snap.line().contains("persons 2 (ids [3, 5])"),
            "{}",
            snap.line()
        );
        let next = s.snapshot();
        assert_eq!((next.fps_out, next.detect_ms), (0.0, None));
        let json = serde_json::to_value(&snap).unwrap();
        assert_eq!(json["sinks"][0]["name"], "a");
    }
}
