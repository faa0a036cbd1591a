//! The daemon's pipeline with scripted parts (a synthetic source and a
//! detector that sleeps like a slow model): frames dropped at capture and
//! at a slow sink are counted, and the counts add up.

use mocapd::config::Config;
use mocapd::detect::{DetectError, PersonDetector, Timing};
use mocapd::formats::DetPerson;
use mocapd::pipeline::{Carry, Parts, Pipeline};
use mocapd::sim::{generate, Scenario};
use mocapd::sink::{Delivery, Output, Sink, SinkError};
use mocapd::source::{Frame, FrameSource, SourceError};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// `n` grey 32x24 frames at `fps`.
struct Synthetic {
    n: u64,
    fps: f64,
    next: u64,
    size: (u32, u32),
}

impl FrameSource for Synthetic {
    fn next_frame(&mut self, f: &mut Frame) -> Result<bool, SourceError> {
        if self.next == self.n {
            return Ok(false);
        }
        f.index = self.next;
        f.t = self.next as f64 / self.fps;
        (f.width, f.height) = self.size;
        f.rgb.resize((self.size.0 * self.size.1 * 3) as usize, 128);
        self.next += 1;
        Ok(true)
    }
}

/// Finds nobody, taking `delay` per frame.
struct Slow {
    delay: Duration,
}

impl PersonDetector for Slow {
    fn detect(&mut self, _: &Frame, _: &mut Vec<DetPerson>) -> Result<Timing, DetectError> {
        std::thread::sleep(self.delay);
        Ok(Timing::default())
    }
}

/// Replays a simulated scene's detections by frame index.
struct Replay {
    frames: Vec<Vec<DetPerson>>,
}

impl PersonDetector for Replay {
    fn detect(&mut self, f: &Frame, out: &mut Vec<DetPerson>) -> Result<Timing, DetectError> {
        out.extend_from_slice(&self.frames[f.index as usize]);
        Ok(Timing::default())
    }
}

/// Counts what it is given, taking `delay` per frame.
struct Counting {
    delay: Duration,
    frames: Arc<AtomicU64>,
    last_frame: Arc<AtomicU64>,
}

/// Records every event it is given, taking `delay` per frame.
struct Recording {
    delay: Duration,
    events: Arc<Mutex<Vec<(String, u32, u64)>>>,
}

impl Sink for Recording {
    fn name(&self) -> &'static str {
        "recording"
    }
    fn write(&mut self, out: &Output) -> Result<Delivery, SinkError> {
        std::thread::sleep(self.delay);
        let mut v = self.events.lock().unwrap();
        v.extend(
            out.events
                .iter()
                .map(|e| (e.event.to_string(), e.id, e.frame)),
        );
        Ok(Delivery::Sent)
    }
}

impl Sink for Counting {
    fn name(&self) -> &'static str {
        "counting"
    }
    fn write(&mut self, out: &Output) -> Result<Delivery, SinkError> {
        std::thread::sleep(self.delay);
        self.frames.fetch_add(1, Ordering::SeqCst);
        self.last_frame.store(out.poses.frame, Ordering::SeqCst);
        Ok(Delivery::Sent)
    }
}

fn config(pace: &str, queue: usize) -> Config {
    let text = format!(
        "[camera]\nwidth = 32\nheight = 24\nhfov_deg = 60\n\
         [source]\nuri = \"y4m:unused\"\npace = \"{pace}\"\n\
         [pipeline]\nstats_interval_s = 3600\nsink_queue = {queue}\n\
         [sinks.jsonl]\npath = \"-\"\n"
    );
    Config::from_toml(&text, "test.toml").unwrap()
}

/// Runs `n` frames at `fps` through the pipeline; returns the final stats
/// and what the sink saw.
fn run(
    cfg: &Config,
    n: u64,
    fps: f64,
    detect: Duration,
    sink: Duration,
) -> (mocapd::pipeline::stats::Snapshot, u64, u64) {
    let frames = Arc::new(AtomicU64::new(0));
    let last = Arc::new(AtomicU64::new(0));
    let parts = Parts {
        source: Box::new(Synthetic {
            n,
            fps,
            next: 0,
            size: (32, 24),
        }),
        reopen: Box::new(|| {
            Err(SourceError::BadData {
                uri: "synthetic".into(),
                message: "no reopen".into(),
            })
        }),
        live: false,
        detector: Box::new(Slow { delay: detect }),
        sinks: vec![Box::new(Counting {
            delay: sink,
            frames: frames.clone(),
            last_frame: last.clone(),
        })],
        resume: None,
    };
    let p = Pipeline::start(cfg, parts, Carry::default());
    let start = Instant::now();
    while !p.is_finished() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "pipeline did not finish"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let ended = p.stop();
    ended.result.expect("a clean end of stream");
    (
        ended.stats,
        frames.load(Ordering::SeqCst),
        last.load(Ordering::SeqCst),
    )
}

#[test]
fn a_slow_sink_drops_its_oldest_and_the_counts_add_up() {
    // pace = fast: every frame is processed; the sink (20 ms a frame, queue
    // of 2) cannot keep up with the worker (1 ms a frame).
    let n = 100;
    let (s, seen, last) = run(
        &config("fast", 2),
        n,
        30.0,
        Duration::from_millis(1),
        Duration::from_millis(20),
    );
    assert_eq!(
        (s.frames_in, s.frames_processed, s.dropped_capture),
        (n, n, 0)
    );
    let sink = &s.sinks[0];
    assert_eq!(sink.written, seen);
    assert!(sink.dropped > 0, "the slow sink dropped nothing: {s:?}");
    assert_eq!(sink.written + sink.dropped, n, "{s:?}");
    assert_eq!(
        last,
        n - 1,
        "the newest frame reaches the sink (drained at the end)"
    );
}

#[test]
fn a_slow_detector_drops_at_capture_keeping_the_newest() {
    // A 200 fps source played in real time against a 10 ms detector.
    let n = 200;
    let (s, seen, last) = run(
        &config("realtime", 16),
        n,
        200.0,
        Duration::from_millis(10),
        Duration::ZERO,
    );
    assert_eq!(s.frames_in, n);
    assert!(s.dropped_capture > 0, "{s:?}");
    assert_eq!(s.frames_processed + s.dropped_capture, s.frames_in, "{s:?}");
    assert_eq!(s.sinks[0].written, s.frames_processed);
    assert_eq!(seen, s.frames_processed);
    assert!(
        last >= n - 3,
        "the last frames are processed, not stale ones: {last}"
    );
}

#[test]
fn a_slow_sink_drops_frames_but_never_their_events() {
    // The walk scene: five people entering and leaving. One sink keeps up,
    // the other (15 ms a frame, queue of 2) drops most frames; both must
    // see the same entered/left events, in the same order.
    let scene = generate(Scenario::Walk, 1, 1.0);
    let text = format!(
        "{}[source]\nuri = \"y4m:unused\"\npace = \"fast\"\n\
         [pipeline]\nstats_interval_s = 3600\nsink_queue = 2\n[sinks.jsonl]\npath = \"-\"\n",
        scene.camera_toml
    );
    let cfg = Config::from_toml(&text, "test.toml").unwrap();
    let n = scene.detections.len() as u64;
    let (fast, slow) = (Arc::new(Mutex::new(vec![])), Arc::new(Mutex::new(vec![])));
    let parts = Parts {
        source: Box::new(Synthetic {
            n,
            fps: scene.fps,
            next: 0,
            size: (640, 480),
        }),
        reopen: Box::new(|| {
            Err(SourceError::BadData {
                uri: "synthetic".into(),
                message: "no reopen".into(),
            })
        }),
        live: false,
        detector: Box::new(Replay {
            frames: scene.detections.iter().map(|d| d.persons.clone()).collect(),
        }),
        sinks: vec![
            Box::new(Recording {
                delay: Duration::ZERO,
                events: fast.clone(),
            }),
            Box::new(Recording {
                delay: Duration::from_millis(15),
                events: slow.clone(),
            }),
        ],
        resume: None,
    };
    let p = Pipeline::start(&cfg, parts, Carry::default());
    let start = Instant::now();
    while !p.is_finished() {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "pipeline did not finish"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let ended = p.stop();
    ended.result.expect("a clean end of stream");
    let (fast, slow) = (fast.lock().unwrap().clone(), slow.lock().unwrap().clone());
    assert!(
        ended.stats.sinks[1].dropped > n / 4,
        "{:?}",
        ended.stats.sinks
    );
    // The fast sink may drop a few too on a loaded machine (CI: 60 of 600
    // with the aarch64 build running); what matters is the events.
    assert!(
        ended.stats.sinks[0].dropped < ended.stats.sinks[1].dropped,
        "{:?}",
        ended.stats.sinks
    );
    assert!(
        fast.iter().filter(|e| e.0 == "entered").count() >= 4,
        "{fast:?}"
    );
    assert_eq!(slow, fast);
}
