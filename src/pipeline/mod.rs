//! The daemon (`mocapd run`): a capture thread feeding the latest-frame
//! slot, a worker running detect -> track -> fit, and one thread per sink
//! behind its own bounded drop-oldest queue; periodic stats; and the
//! daemon loop that stops on SIGTERM/SIGINT (draining the sinks) and
//! rebuilds the pipeline on SIGHUP with the re-read config, keeping the
//! running one when the new config is bad, and the running source when the
//! new config opens the same one.
//!
//! Design: `run` takes its signals as flags (mini-redis style), so tests
//! and the binary drive it the same way. Threads: capture (may block in a
//! read of stdin, so it is never waited for past the stop deadline),
//! worker, sinks.

pub mod capture;
pub mod notify;
pub mod queue;
pub mod slot;
pub mod stats;
pub mod worker;

use crate::config::{Config, Pace};
use crate::detect::{Detector, PersonDetector};
use crate::error::Error;
use crate::sink::{
    can::CanSink, jsonl::JsonlSink, mqtt::MqttSink, Delivery, Kind, Output, Sink, SinkError,
};
use crate::source::{self, v4l2, FrameSource, SourceError};
use crate::stage::Stage;
use capture::{Capture, CaptureEnd, Handover, Numbering, Opener};
use queue::DropQueue;
use slot::{Captured, Policy, Slot, Take};
use stats::Stats;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use worker::Worker;

/// How long `stop` waits for the threads before leaving them behind.
pub const STOP_DEADLINE: Duration = Duration::from_millis(1500);
/// The same on a reload, where the old pipeline's end must be known.
const RELOAD_DEADLINE: Duration = Duration::from_secs(10);

/// What a pipeline is built from; tests inject scripted parts.
pub struct Parts {
    pub source: Box<dyn FrameSource>,
    pub reopen: Opener,
    pub live: bool,
    pub detector: Box<dyn PersonDetector>,
    pub sinks: Vec<Box<dyn Sink>>,
    /// A source kept from the previous pipeline: the offsets its frames
    /// continue with (else they start at the carry's next frame).
    pub resume: Option<(u64, f64)>,
}

/// Where a rebuilt pipeline continues: frame numbers, stream time and
/// track ids keep rising across a SIGHUP.
#[derive(Debug, Clone, Copy, Default)]
pub struct Carry {
    pub next_index: u64,
    pub t_base: f64,
    pub ids_allocated: u32,
}

/// Opens the configured source.
pub fn open_source(cfg: &Config) -> Result<(Box<dyn FrameSource>, bool), SourceError> {
    let s = cfg.source.as_ref().expect("run configs have a [source]");
    if let Some(dev) = s.uri.strip_prefix("v4l2:") {
        let opts = v4l2::V4l2Options {
            device: dev.to_string(),
            format: s.format,
            width: cfg.camera.width,
            height: cfg.camera.height,
            fps: s.fps,
            buffers: s.buffers,
        };
        let src = v4l2::open(&s.uri, &opts)?;
        if !src.mode().exact_size {
            return Err(SourceError::Unsupported {
                uri: s.uri.clone(),
                message: format!(
                    "the camera does not offer {}x{} ([camera] width x height); `mocapd probe` lists its sizes",
                    cfg.camera.width, cfg.camera.height
                ),
            });
        }
        return Ok((Box::new(src), true));
    }
    Ok((source::open(&s.uri, s.fps)?, false))
}

/// Whether `b` opens the same source as `a` (the same device, file or
/// pipe, asked for the same frames), so a reload can keep it running.
pub fn same_source(a: &Config, b: &Config) -> bool {
    let (Some(x), Some(y)) = (&a.source, &b.source) else {
        return false;
    };
    (&x.uri, x.fps, x.format, x.buffers) == (&y.uri, y.fps, y.format, y.buffers)
        && (a.camera.width, a.camera.height) == (b.camera.width, b.camera.height)
}

/// Opens the source, the detector and the sinks of `cfg`.
pub fn build(cfg: &Config, append: bool) -> Result<Parts, Error> {
    build_keeping(cfg, append, &mut None)
}

/// `build`, with the source taken from `kept` instead of opened when there
/// is one; it is taken only once everything else is open, so a failed
/// build leaves it for another.
pub fn build_keeping(
    cfg: &Config,
    append: bool,
    kept: &mut Option<Handover>,
) -> Result<Parts, Error> {
    let opened = match kept {
        None => Some(open_source(cfg)?),
        Some(_) => None,
    };
    let c = cfg.clone();
    let reopen: Opener = Box::new(move || open_source(&c).map(|(s, _)| s));
    let detector = Box::new(Detector::new(&cfg.detector)?);
    let mut sinks: Vec<Box<dyn Sink>> = Vec::new();
    if let Some(j) = &cfg.sinks.jsonl {
        sinks.push(Box::new(JsonlSink::open(j, append)?));
    }
    if let Some(m) = &cfg.sinks.mqtt {
        sinks.push(Box::new(MqttSink::open(m)?));
    }
    if let Some(u) = &cfg.sinks.uart {
        let max_persons = cfg.tracking.max_persons;
        sinks.push(Box::new(crate::sink::uart::UartSink::open(u, max_persons)));
    }
    if let Some(c) = &cfg.sinks.can {
        sinks.push(Box::new(CanSink::open(c, append)?));
    }
    let (source, live, resume) = match (opened, kept.take()) {
        (Some((source, live)), _) => (source, live, None),
        (None, Some(h)) => (h.source, h.live, Some((h.index_base, h.t_base))),
        (None, None) => unreachable!("a source is either opened or kept"),
    };
    Ok(Parts {
        source,
        reopen,
        live,
        detector,
        sinks,
        resume,
    })
}

pub struct Pipeline {
    stop: Arc<AtomicBool>,
    slot: Arc<Slot>,
    stats: Arc<Stats>,
    health: Arc<SinkHealth>,
    capture: JoinHandle<CaptureEnd>,
    worker: JoinHandle<Result<WorkerEnd, Error>>,
    sinks: Vec<JoinHandle<()>>,
}

/// What the worker leaves for a rebuilt pipeline.
#[derive(Debug, Clone, Copy)]
struct WorkerEnd {
    /// The frames processed, for where the next pipeline continues.
    numbering: Numbering,
    ids: u32,
}

impl Default for WorkerEnd {
    fn default() -> Self {
        WorkerEnd {
            numbering: Numbering::new(0.0),
            ids: 0,
        }
    }
}

/// How a pipeline ended.
#[derive(Debug)]
pub struct Ended {
    pub carry: Carry,
    pub stats: stats::Snapshot,
    pub result: Result<(), Error>,
    pub source: SourceAfter,
}

/// What became of the source when a pipeline stopped.
#[derive(Debug)]
pub enum SourceAfter {
    /// Stopped mid-stream: a new pipeline can go on with it.
    Kept(Handover),
    /// The stream had ended (or failed).
    Ended,
    /// The capture thread was still blocked in a read at the deadline.
    Busy,
}

impl Pipeline {
    pub fn start(cfg: &Config, parts: Parts, carry: Carry) -> Pipeline {
        let names: Vec<&str> = parts.sinks.iter().map(|s| s.name()).collect();
        let stats = Arc::new(Stats::new(&names));
        let stop = Arc::new(AtomicBool::new(false));
        let src_cfg = cfg.source.clone().unwrap_or_default();
        let policy = if src_cfg.pace == Pace::Fast && !parts.live {
            Policy::Wait
        } else {
            Policy::Overwrite
        };
        let slot = Arc::new(Slot::new(policy));
        let health = Arc::new(SinkHealth::new(parts.sinks.len()));
        let max_persons = cfg.tracking.max_persons;
        let queues: Vec<Arc<DropQueue<Output>>> = (0..parts.sinks.len())
            .map(|_| {
                Arc::new(DropQueue::new(cfg.pipeline.sink_queue, || {
                    Output::with_capacity(max_persons)
                }))
            })
            .collect();
        let sinks = (parts.sinks.into_iter().zip(&queues).enumerate())
            .map(|(i, (sink, q))| {
                let (q, stats, health) = (q.clone(), stats.clone(), health.clone());
                std::thread::Builder::new()
                    .name(format!("sink-{}", sink.name()))
                    .spawn(move || sink_loop(sink, &q, &stats, i, &health))
                    .expect("spawning a sink thread")
            })
            .collect();
        let cap = Capture {
            source: parts.source,
            reopen: parts.reopen,
            cfg: src_cfg,
            live: parts.live,
            slot: slot.clone(),
            stats: stats.clone(),
            stop: stop.clone(),
            index_base: parts.resume.map_or(carry.next_index, |r| r.0),
            t_base: parts.resume.map_or(carry.t_base, |r| r.1),
        };
        let capture = std::thread::Builder::new()
            .name("capture".into())
            .spawn(move || cap.run())
            .expect("spawning the capture thread");
        let mut stage = Stage::new(cfg);
        stage.tracker_mut().continue_ids(carry.ids_allocated);
        let w = Worker::new(
            parts.detector,
            stage,
            queues,
            stats.clone(),
            (cfg.camera.width, cfg.camera.height),
        );
        let interval = Duration::from_secs_f64(cfg.pipeline.stats_interval_s);
        let (slot2, stop2, health2) = (slot.clone(), stop.clone(), health.clone());
        let worker = std::thread::Builder::new()
            .name("worker".into())
            .spawn(move || worker_loop(w, &slot2, &stop2, &health2, interval))
            .expect("spawning the worker thread");
        Pipeline {
            stop,
            slot,
            stats,
            health,
            capture,
            worker,
            sinks,
        }
    }

    /// The stream ended, or a stage failed: `stop` tells how.
    pub fn is_finished(&self) -> bool {
        self.worker.is_finished()
    }

    /// Stops capture and the worker, drains the sinks, and reports how the
    /// pipeline ended. Threads still blocked after `STOP_DEADLINE` (a read
    /// of stdin) are left behind.
    pub fn stop(self) -> Ended {
        self.stop_within(STOP_DEADLINE)
    }

    /// `stop` with another deadline (a reload can wait longer than a SIGTERM).
    pub fn stop_within(self, wait: Duration) -> Ended {
        self.stop.store(true, Ordering::Relaxed);
        self.slot.close();
        let deadline = Instant::now() + wait;
        let worker = join_by(self.worker, deadline);
        for s in self.sinks {
            let _ = join_by(s, deadline);
        }
        let capture = join_by(self.capture, deadline);
        // A frame left in the slot at a stop was read but never processed.
        if self.slot.discard() {
            self.stats.dropped_capture.fetch_add(1, Ordering::Relaxed);
        }
        let stats = self.stats.snapshot();
        let end = match &worker {
            Some(Ok(end)) => *end,
            _ => WorkerEnd::default(),
        };
        let (next_index, t_base) = end.numbering.next().unwrap_or((0, 0.0));
        let carry = Carry {
            next_index,
            t_base,
            ids_allocated: end.ids,
        };
        let sink_fatal = self.health.all_failed();
        let (capture, source) = match capture {
            Some(c) => (
                Some(c.result),
                c.handover.map_or(SourceAfter::Ended, SourceAfter::Kept),
            ),
            None => (None, SourceAfter::Busy),
        };
        let result = match (capture, worker, sink_fatal) {
            (Some(Err(e)), _, _) => Err(e.into()),
            (_, Some(Err(e)), _) => Err(e),
            (_, _, Some(e)) => Err(Error::io(
                e.to_string(),
                std::io::Error::other("sink failed"),
            )),
            _ => Ok(()),
        };
        Ended {
            carry,
            stats,
            result,
            source,
        }
    }
}

fn join_by<T>(h: JoinHandle<T>, deadline: Instant) -> Option<T> {
    while !h.is_finished() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(5));
    }
    if h.is_finished() {
        h.join().ok()
    } else {
        None
    }
}

fn worker_loop(
    mut w: Worker,
    slot: &Slot,
    stop: &AtomicBool,
    health: &SinkHealth,
    interval: Duration,
) -> Result<WorkerEnd, Error> {
    let mut cur = Captured::default();
    let mut end = WorkerEnd::default();
    let mut next_stats = Instant::now() + interval;
    let r = loop {
        if stop.load(Ordering::Relaxed) {
            break Ok(());
        }
        match slot.take(&mut cur, Duration::from_millis(50)) {
            Take::Frame => {
                if let Err(e) = w.process(&cur) {
                    slot.close();
                    break Err(e);
                }
                end.numbering.observe(cur.frame.index, cur.frame.t);
            }
            Take::Empty => {}
            Take::Closed => break Ok(()),
        }
        if Instant::now() >= next_stats {
            next_stats += interval;
            let snap = w.stats.snapshot();
            tracing::info!("stats: {}", snap.line());
            w.publish_stats(&snap);
        }
        if health.all_failed().is_some() {
            slot.close();
            break Ok(());
        }
    };
    for q in &w.queues {
        q.close();
    }
    end.ids = w.stage.tracker().ids_allocated();
    if let Some(why) = w.stage.nobody_counted_reason() {
        tracing::warn!("{why}");
    }
    r.map(|()| end)
}

fn sink_loop(
    mut sink: Box<dyn Sink>,
    q: &DropQueue<Output>,
    stats: &Stats,
    i: usize,
    health: &SinkHealth,
) {
    let counters = stats.sink(i);
    loop {
        let Some(out) = q.pop(Duration::from_millis(100)) else {
            if q.is_drained() {
                break;
            }
            continue;
        };
        let r = match out.kind {
            Kind::Poses => sink.write(&out),
            Kind::Stats => out
                .stats
                .as_ref()
                .map_or(Ok(()), |s| sink.stats(s))
                .map(|()| Delivery::Sent),
        };
        match r {
            Ok(Delivery::Sent) if out.kind == Kind::Poses => {
                counters.written.fetch_add(1, Ordering::Relaxed);
                stats.published(out.captured.elapsed());
            }
            Ok(Delivery::RateLimited) => {
                counters.rate_limited.fetch_add(1, Ordering::Relaxed);
            }
            Ok(Delivery::Undelivered) => {
                counters.undelivered.fetch_add(1, Ordering::Relaxed);
            }
            Ok(Delivery::Sent) => {}
            Err(e) => {
                counters.errors.fetch_add(1, Ordering::Relaxed);
                if e.fatal {
                    // This sink is done; the others go on (its queue is
                    // closed, so nothing piles up for it).
                    q.close();
                    recycle(q, out);
                    counters.stopped.store(true, Ordering::Relaxed);
                    health.failed(e);
                    break;
                }
                tracing::error!("{e}");
            }
        }
        recycle(q, out);
    }
    if let Err(e) = sink.finish() {
        tracing::error!("{e}");
    }
}

/// Which sinks still run. A sink that fails for good stops alone, logged;
/// the pipeline stops only when every sink has failed.
struct SinkHealth {
    alive: Mutex<(usize, Option<SinkError>)>,
}

impl SinkHealth {
    fn new(n: usize) -> SinkHealth {
        SinkHealth {
            alive: Mutex::new((n, None)),
        }
    }

    fn failed(&self, e: SinkError) {
        let mut a = self.alive.lock().unwrap_or_else(|e| e.into_inner());
        a.0 = a.0.saturating_sub(1);
        if a.0 > 0 {
            tracing::error!(
                "{e}; this sink is stopped, the {} other(s) keep running",
                a.0
            );
        } else {
            tracing::error!("{e}; that was the last sink, so the pipeline stops");
            a.1 = Some(e);
        }
    }

    /// The last sink's error once every sink has failed.
    fn all_failed(&self) -> Option<SinkError> {
        self.alive
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .1
            .clone()
    }
}

/// Gives an entry back to its queue with no events (the worker appends).
fn recycle(q: &DropQueue<Output>, mut out: Output) {
    out.events.clear();
    q.recycle(out);
}

/// The signals the daemon reacts to, as flags.
#[derive(Debug, Clone, Default)]
pub struct Signals {
    /// SIGTERM / SIGINT: drain and exit.
    pub term: Arc<AtomicBool>,
    /// SIGHUP: re-read the config and rebuild.
    pub hup: Arc<AtomicBool>,
}

/// The daemon: runs the pipeline of `cfg` (read from `path`) until the
/// stream ends or `term` is set; on `hup` re-reads `path` and rebuilds,
/// keeping the running pipeline when the new config is bad.
pub fn run(path: &Path, cfg: Config, signals: &Signals) -> Result<(), Error> {
    let mut cfg = cfg;
    let mut p = Pipeline::start(&cfg, build(&cfg, false)?, Carry::default());
    tracing::info!(config = %path.display(), "mocapd running");
    let mut systemd = notify::Notifier::from_env();
    loop {
        std::thread::sleep(Duration::from_millis(20));
        systemd.tick(&p.stats);
        if signals.term.load(Ordering::Relaxed) {
            tracing::info!("stopping (signal)");
            systemd.stopping();
            return finish(p.stop());
        }
        if signals.hup.swap(false, Ordering::Relaxed) {
            let new = match Config::load_for_run(path) {
                Ok(new) => new,
                Err(e) => {
                    tracing::error!("reload refused, the running config stays: {e}");
                    continue;
                }
            };
            let keep = same_source(&cfg, &new);
            let stdin = cfg.source.as_ref().is_some_and(|s| s.uri == "y4m:-");
            if stdin && !keep {
                tracing::error!(
                    "reload refused, the running config stays: it changes the source (uri, fps, \
                     format, buffers or the [camera] size), and stdin (y4m:-) cannot be opened \
                     again mid-stream; restart mocapd for that"
                );
                continue;
            }
            systemd.reloading();
            let ended = p.stop_within(RELOAD_DEADLINE);
            log_final(&ended);
            ended.result?;
            let mut kept = match ended.source {
                SourceAfter::Kept(h) if keep => Some(h),
                SourceAfter::Ended if keep => {
                    tracing::info!("stream ended");
                    systemd.stopping();
                    return Ok(());
                }
                SourceAfter::Busy if stdin => {
                    return Err(Error::io(
                        "reload: the source y4m:- was still blocked in a read after 10 s and \
                         cannot be opened again",
                        std::io::Error::from(std::io::ErrorKind::TimedOut),
                    ));
                }
                _ => None,
            };
            let reused = kept.is_some();
            let parts = match build_keeping(&new, true, &mut kept) {
                Ok(parts) => {
                    crate::logging::reloaded(&cfg.log, &new.log);
                    cfg = new;
                    parts
                }
                Err(e) => {
                    tracing::error!("reload failed, restarting with the old config: {e}");
                    build_keeping(&cfg, true, &mut kept)?
                }
            };
            p = Pipeline::start(&cfg, parts, ended.carry);
            tracing::info!(
                config = %path.display(),
                next_frame = ended.carry.next_index,
                source = if reused { "kept" } else { "reopened" },
                "config reloaded, pipeline rebuilt"
            );
        }
        if p.is_finished() {
            systemd.stopping();
            let ended = p.stop();
            if ended.result.is_ok() {
                tracing::info!("stream ended");
            }
            return finish(ended);
        }
    }
}

fn log_final(e: &Ended) {
    tracing::info!("stats: {}", e.stats.line());
}

fn finish(e: Ended) -> Result<(), Error> {
    log_final(&e);
    e.result
}
