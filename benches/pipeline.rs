//! The daemon pipeline bench (`cargo bench --bench pipeline`, after
//! scripts/setup.sh): end-to-end throughput, latency and memory of
//! `mocapd run`'s pipeline (capture thread with Y4M to RGB conversion,
//! latest-frame slot, worker running detect -> track -> fit, JSON-lines sink
//! thread) on the real FP32 detector (default `[detector]`: input 256,
//! 2 intra-op threads) with `pace = "fast"`, against the same detector alone
//! on the same frames in the same run.
//!
//! Part 1, memory: one pipeline on the carphone clip with `loop = true`,
//! stopped after MOCAPD_BENCH_FRAMES frames (default 20000; 0 skips this
//! part). VmRSS is sampled from /proc/self/status every 1000 frames; VmHWM
//! is the process's peak RSS. This part runs first, so the peak is that of a
//! process that has run only the pipeline. Target: VmRSS growth from 2000
//! frames (after warm-up) to the end below 2 MB.
//!
//! Part 2, throughput: per clip, rounds of `det-only` then `pipeline` on the
//! same frames (carphone played twice in a row: a Y4M of its frames
//! repeated, written under target/bench-pipeline/, so the stream ends by
//! itself; bikes once). `det-only` is `Detector::detect` over the frames
//! pre-read into memory as RGB (pre-processing, inference, decoding; no Y4M
//! conversion, tracking or sink). `pipeline` is `pipeline::build` (not
//! timed: it loads the model) then `Pipeline::start` until `is_finished()`.
//! Columns: `fps` = frames / wall time (pipeline: from `start` to the end of
//! the stream); `med ms` = the median interval between the starts of
//! consecutive detector calls (pipeline: in its worker, so one full cycle of
//! take, detect, track, fit and hand-off), which steal-time bursts of a
//! shared VM move much less than the wall time; `pipe/det` = pipeline over
//! det-only, `wall` from the fps, `med` from the median intervals. Rows:
//! each round, the `median` of the rounds (ratios: the median of the rounds'
//! ratios, each round's two runs back to back), and the `best` of the rounds
//! for each column (the least disturbed runs). Target: ratio >= 0.95
//! (capture, Y4M conversion, tracking, fitting and the sink hidden behind
//! inference); the verdict lines give it for both ratios' medians, and the
//! pipeline's wall time per frame minus its own mean detect time (what is
//! not hidden). Latency p50/p99 is the pipeline's own capture-to-publish
//! histogram over the whole run (the final `Ended.stats`; `stats_interval_s`
//! is large so no snapshot resets it; log-spaced buckets 10 % wide, upper
//! edges); detect/track ms are its per-frame means. The load average is
//! printed at the start and the end.
//!
//! `[detector] tiles` is the default (auto) unless MOCAPD_BENCH_TILES sets
//! it (off, auto or always; always with the default 2x2 grid and 3
//! inferences a frame); det-only runs the same detector, so the ratio is
//! the pipeline's overhead at that setting.
//!
//! After every pipeline run the counters are checked: frames_in =
//! processed + dropped_capture; nothing dropped at capture (pace = "fast";
//! a run stopped by `stop()` may count the at most 2 frames in flight, one
//! in the slot and one read by capture, as dropped: printed as a `note`),
//! none skipped by the source, none dropped at the sink; sink lines written
//! = processed = the poses file's line count; and, a stream played to its
//! end, every frame of the file read and processed. A mismatch is printed
//! as `CHECK` with the numbers.
//!
//! Progress (frames processed while the pipeline runs) is not readable
//! through `Pipeline`'s public API, so the detector handed to
//! `Pipeline::start` is wrapped in one that counts its calls (one relaxed
//! atomic add per frame).

use mocapd::bench::quantile;
use mocapd::config::Config;
use mocapd::detect::{DetectError, Detector, PersonDetector, Timing};
use mocapd::formats::DetPerson;
use mocapd::pipeline::{self, Carry, Ended, Pipeline};
use mocapd::source::{self, Frame};
use std::collections::HashMap;
use std::io::{BufRead, Write};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

const OUT_DIR: &str = "target/bench-pipeline";
const CARPHONE: &str = "target/clips/carphone_pristine.y4m";
const BIKES: &str = "target/clips/bikes.y4m";
/// Clips of part 2 and how many times each is played in a row.
const CLIPS: [(&str, &str, usize); 2] = [("carphone", CARPHONE, 2), ("bikes", BIKES, 1)];
const ROUNDS: usize = 7;
const RSS_EVERY: u64 = 1000;
const RSS_WARM: u64 = 2000;
const RSS_MAX_GROWTH_MB: f64 = 2.0;
const TARGET_RATIO: f64 = 0.95;

/// The real detector, counting the frames it is given.
struct Counted {
    inner: Box<dyn PersonDetector>,
    frames: Arc<AtomicU64>,
    /// When each call started (throughput runs; allocated beforehand).
    starts: Option<Arc<Mutex<Vec<Instant>>>>,
}

impl PersonDetector for Counted {
    fn detect(&mut self, frame: &Frame, out: &mut Vec<DetPerson>) -> Result<Timing, DetectError> {
        if let Some(s) = &self.starts {
            s.lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(Instant::now());
        }
        let r = self.inner.detect(frame, out);
        self.frames.fetch_add(1, Ordering::Relaxed);
        r
    }
}

/// CPU time of this process's threads so far: tid -> (name, ns on a CPU),
/// from /proc/self/task/*/schedstat.
fn thread_cpu() -> HashMap<u64, (String, u64)> {
    let mut m = HashMap::new();
    let Ok(dir) = std::fs::read_dir("/proc/self/task") else {
        return m;
    };
    for e in dir.flatten() {
        let Some(tid) = e.file_name().to_str().and_then(|t| t.parse().ok()) else {
            continue;
        };
        let read = |f: &str| std::fs::read_to_string(e.path().join(f)).unwrap_or_default();
        let ns = read("schedstat")
            .split_whitespace()
            .next()
            .and_then(|v| v.parse().ok());
        if let Some(ns) = ns {
            m.insert(tid, (read("comm").trim().to_string(), ns));
        }
    }
    m
}

/// Threads a pipeline started (those not in `before`), their latest CPU
/// time; call it while they run (an exited thread's time is gone).
fn track_threads(before: &HashMap<u64, (String, u64)>, seen: &mut HashMap<u64, (String, u64)>) {
    for (tid, v) in thread_cpu() {
        if !before.contains_key(&tid) {
            seen.insert(tid, v);
        }
    }
}

/// CPU ms per frame of the pipeline's capture and sink threads, and of
/// the rest (worker and ONNX Runtime's pool threads).
#[derive(Clone, Copy, Default)]
struct ThreadCpu {
    capture: f64,
    sink: f64,
    rest: f64,
}

fn per_frame(seen: &HashMap<u64, (String, u64)>, frames: u64) -> ThreadCpu {
    let mut t = ThreadCpu::default();
    let f = frames.max(1) as f64;
    for (name, ns) in seen.values() {
        let ms = *ns as f64 / 1e6 / f;
        match name.as_str() {
            "capture" => t.capture += ms,
            n if n.starts_with("sink-") => t.sink += ms,
            _ => t.rest += ms,
        }
    }
    t
}

/// A /proc/self/status field given in kB, as MB.
fn status_mb(key: &str) -> f64 {
    let text = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    text.lines()
        .find_map(|l| l.strip_prefix(key)?.strip_prefix(':'))
        .and_then(|v| v.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

/// The Y4M header's frame size.
fn y4m_size(path: &str) -> Result<(u32, u32), String> {
    let f = std::fs::File::open(path).map_err(|e| format!("{path}: {e} (run scripts/setup.sh)"))?;
    let mut line = String::new();
    std::io::BufReader::new(f)
        .read_line(&mut line)
        .map_err(|e| format!("{path}: {e}"))?;
    let field = |p: char| {
        line.split_whitespace()
            .find_map(|w| w.strip_prefix(p)?.parse::<u32>().ok())
            .ok_or_else(|| format!("{path}: no {p} in the Y4M header {line:?}"))
    };
    Ok((field('W')?, field('H')?))
}

/// Writes `dst`: the header of `src` and its frames `times` times over.
fn repeat_y4m(src: &str, times: usize, dst: &str) -> Result<(), String> {
    let bytes = std::fs::read(src).map_err(|e| format!("{src}: {e}"))?;
    let split = bytes
        .iter()
        .position(|&b| b == b'\n')
        .ok_or_else(|| format!("{src}: no Y4M header"))?
        + 1;
    let (header, body) = bytes.split_at(split);
    if std::fs::metadata(dst).is_ok_and(|m| m.len() as usize == header.len() + body.len() * times) {
        return Ok(());
    }
    let mut out = std::io::BufWriter::new(
        std::fs::File::create(dst).map_err(|e| format!("cannot create {dst}: {e}"))?,
    );
    out.write_all(header).map_err(|e| format!("{dst}: {e}"))?;
    for _ in 0..times {
        out.write_all(body).map_err(|e| format!("{dst}: {e}"))?;
    }
    out.flush().map_err(|e| format!("{dst}: {e}"))
}

fn read_frames(path: &str) -> Result<Vec<Frame>, String> {
    let mut src = source::open(&format!("y4m:{path}"), 30.0).map_err(|e| e.to_string())?;
    let mut frames = Vec::new();
    let mut f = Frame::default();
    while src.next_frame(&mut f).map_err(|e| e.to_string())? {
        frames.push(f.clone());
    }
    Ok(frames)
}

/// MOCAPD_BENCH_TILES, or the default.
fn tiles() -> String {
    std::env::var("MOCAPD_BENCH_TILES").unwrap_or_else(|_| "auto".into())
}

fn config(clip: &str, looped: bool, poses: &str) -> Result<Config, String> {
    let (w, h) = y4m_size(clip)?;
    let text = format!(
        "[camera]\nwidth = {w}\nheight = {h}\nhfov_deg = 55\n\
         [detector]\ntiles = \"{}\"\n\
         [source]\nuri = \"y4m:{clip}\"\npace = \"fast\"\nloop = {looped}\n\
         [pipeline]\nstats_interval_s = 86400\n\
         [sinks.jsonl]\npath = \"{poses}\"\n",
        tiles()
    );
    Config::from_toml(&text, "<bench config>").map_err(|e| e.to_string())
}

/// A pipeline run: how it ended, frames counted at the detector, wall time
/// from `start` to the end of the stream (or to `stop_after` frames), and
/// when each detector call started (if recorded).
struct Run {
    ended: Ended,
    counted: u64,
    wall_s: f64,
    stop_s: f64,
    starts: Vec<Instant>,
    /// Threads started by `build` and `start`, sampled every 50 ms.
    threads: HashMap<u64, (String, u64)>,
}

/// Builds and starts the pipeline of `cfg`, calls `progress(frames)` as
/// frames pass, and stops it at the end of the stream or once `stop_after`
/// frames went through the detector. `record`: room for the start times of
/// that many detector calls (none in the memory run: they would grow it).
fn run_pipeline(
    cfg: &Config,
    stop_after: Option<u64>,
    record: Option<usize>,
    mut progress: impl FnMut(u64, Instant),
) -> Result<Run, String> {
    let before = thread_cpu();
    let mut parts = pipeline::build(cfg, false).map_err(|e| e.to_string())?;
    let frames = Arc::new(AtomicU64::new(0));
    let starts = record.map(|n| Arc::new(Mutex::new(Vec::with_capacity(n))));
    parts.detector = Box::new(Counted {
        inner: parts.detector,
        frames: frames.clone(),
        starts: starts.clone(),
    });
    let t0 = Instant::now();
    let p = Pipeline::start(cfg, parts, Carry::default());
    let mut seen = 0;
    let mut threads = HashMap::new();
    let mut sampled = t0;
    loop {
        let n = frames.load(Ordering::Relaxed);
        if n != seen {
            seen = n;
            progress(n, t0);
        }
        if sampled.elapsed() >= Duration::from_millis(50) {
            sampled = Instant::now();
            track_threads(&before, &mut threads);
        }
        if p.is_finished() || stop_after.is_some_and(|max| n >= max) {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let wall_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let ended = p.stop();
    let stop_s = t1.elapsed().as_secs_f64();
    let starts = starts.map_or_else(Vec::new, |s| {
        std::mem::take(&mut *s.lock().unwrap_or_else(|e| e.into_inner()))
    });
    Ok(Run {
        ended,
        counted: frames.load(Ordering::Relaxed),
        wall_s,
        stop_s,
        starts,
        threads,
    })
}

fn lines_in(path: &str) -> u64 {
    std::fs::read(path).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count() as u64)
}

/// Frames a stopped run may leave in flight and count as dropped at the
/// stop: one in the slot, one read by capture and waiting to be put.
const IN_FLIGHT: u64 = 2;

/// Checks the counters of an ended run (`stopped`: by `stop()` before the
/// end of the stream; `expected`: frames in the stream); prints and
/// returns the problems.
fn check(label: &str, run: &Run, poses: &str, stopped: bool, expected: Option<u64>) -> Vec<String> {
    let s = &run.ended.stats;
    let mut p = Vec::new();
    if let Err(e) = &run.ended.result {
        p.push(format!("the pipeline ended with an error: {e}"));
    }
    let accounted = s.frames_processed + s.dropped_capture;
    if s.frames_in != accounted {
        p.push(format!(
            "frames_in {} != processed {} + dropped_capture {} (= {}): {} frame(s) read but neither processed nor counted as dropped",
            s.frames_in,
            s.frames_processed,
            s.dropped_capture,
            accounted,
            s.frames_in as i64 - accounted as i64
        ));
    }
    let allowed = if stopped { IN_FLIGHT } else { 0 };
    if s.dropped_capture > allowed {
        p.push(format!(
            "dropped_capture = {} with pace = \"fast\" (at most {allowed} expected: the frames in flight at a stop)",
            s.dropped_capture
        ));
    } else if s.dropped_capture > 0 {
        println!(
            "  note {label}: dropped_capture = {}: the frame(s) in flight when stop() was called",
            s.dropped_capture
        );
    }
    if s.skipped_source != 0 {
        p.push(format!("skipped_source = {} on a file", s.skipped_source));
    }
    if run.counted != s.frames_processed {
        p.push(format!(
            "the detector ran {} times but frames_processed = {}",
            run.counted, s.frames_processed
        ));
    }
    for k in &s.sinks {
        if k.dropped != 0 || k.errors != 0 {
            p.push(format!(
                "sink {}: {} dropped, {} errors",
                k.name, k.dropped, k.errors
            ));
        }
        if k.written != s.frames_processed {
            p.push(format!(
                "sink {}: {} written != {} processed",
                k.name, k.written, s.frames_processed
            ));
        }
    }
    let lines = lines_in(poses);
    if lines != s.frames_processed {
        p.push(format!(
            "{poses}: {lines} lines != {} processed",
            s.frames_processed
        ));
    }
    if let Some(n) = expected {
        if s.frames_processed != n || s.frames_in != n {
            p.push(format!(
                "the stream has {n} frames: {} read, {} processed",
                s.frames_in, s.frames_processed
            ));
        }
    }
    for m in &p {
        println!("  CHECK {label}: {m}");
    }
    p
}

fn ms(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.2}"))
}

/// Part 1: RSS over a long looped run.
fn rss(frames: u64) -> Result<Vec<String>, String> {
    let every = RSS_EVERY.min((frames / 10).max(1));
    let warm = RSS_WARM.min(2 * every);
    println!(
        "== memory: carphone (176x144) with loop = true, pace = \"fast\", stopped after {frames} frames (MOCAPD_BENCH_FRAMES); VmRSS every {every} frames"
    );
    let rss0 = status_mb("VmRSS");
    let poses = format!("{OUT_DIR}/rss.poses.jsonl");
    let cfg = config(CARPHONE, true, &poses)?;
    println!(
        "{:>8} {:>9} {:>9} {:>11} {:>8}",
        "frames", "VmRSS MB", "VmHWM MB", "fps (step)", "s"
    );
    println!(
        "{:>8} {:>9.1} {:>9.1} {:>11} {:>8}",
        "start",
        rss0,
        status_mb("VmHWM"),
        "-",
        "-"
    );
    let mut samples: Vec<(u64, f64)> = Vec::new();
    let mut next = every;
    let mut last = (0u64, 0.0f64);
    let run = run_pipeline(&cfg, Some(frames), None, |n, t0| {
        if n >= next {
            next += every;
            let (rss, hwm, t) = (
                status_mb("VmRSS"),
                status_mb("VmHWM"),
                t0.elapsed().as_secs_f64(),
            );
            let fps = (n - last.0) as f64 / (t - last.1);
            last = (n, t);
            samples.push((n, rss));
            println!("{n:>8} {rss:>9.1} {hwm:>9.1} {fps:>11.1} {t:>8.1}");
        }
    })?;
    let s = &run.ended.stats;
    let hwm = status_mb("VmHWM");
    let at_warm = samples.iter().find(|(n, _)| *n >= warm).map(|s| s.1);
    let at_end = samples.last().map(|s| s.1);
    println!(
        "processed {} frames in {:.1} s ({:.1} fps), stop() took {:.3} s; latency p50 {} p99 {} ms; detect {} track {} ms",
        s.frames_processed,
        run.wall_s,
        s.frames_processed as f64 / run.wall_s,
        run.stop_s,
        ms(s.latency_p50_ms),
        ms(s.latency_p99_ms),
        ms(s.detect_ms),
        ms(s.track_ms)
    );
    println!(
        "counters: frames_in {}, processed {}, dropped_capture {}, sink written {}, sink dropped {}, poses lines {}",
        s.frames_in,
        s.frames_processed,
        s.dropped_capture,
        s.sinks.first().map_or(0, |k| k.written),
        s.sinks.first().map_or(0, |k| k.dropped),
        lines_in(&poses)
    );
    let cpu = per_frame(&run.threads, s.frames_processed);
    println!(
        "CPU ms/frame: capture thread {:.2}, sink thread {:.2}, worker + ONNX Runtime pool {:.2}",
        cpu.capture, cpu.sink, cpu.rest
    );
    let problems = check("memory run", &run, &poses, true, None);
    match (at_warm, at_end) {
        (Some(a), Some(b)) => {
            let growth = b - a;
            println!(
                "peak RSS (VmHWM) {hwm:.1} MB; VmRSS before build {rss0:.1} MB, at {warm} frames {a:.1} MB, at {} frames {b:.1} MB; growth {growth:+.2} MB (target < {RSS_MAX_GROWTH_MB} MB): {}",
                samples.last().map_or(0, |s| s.0),
                if growth < RSS_MAX_GROWTH_MB { "ok" } else { "FAIL" }
            );
        }
        _ => println!("too few samples for the growth (MOCAPD_BENCH_FRAMES too small?)"),
    }
    println!();
    Ok(problems)
}

/// The median interval between consecutive instants, ms.
fn median_interval_ms(starts: &[Instant]) -> f64 {
    let d: Vec<f64> = starts
        .windows(2)
        .map(|w| (w[1] - w[0]).as_secs_f64() * 1e3)
        .collect();
    quantile(&d, 0.5)
}

/// CPU time of all this process's threads, ns.
fn process_cpu_ns() -> u64 {
    thread_cpu().values().map(|v| v.1).sum()
}

/// One det-only run over `times` passes over `frames`: frames per second
/// (wall), the median frame interval and the process's CPU time per frame,
/// ms.
fn det_only(det: &mut Detector, frames: &[Frame], times: usize) -> Result<(f64, f64, f64), String> {
    let mut persons = Vec::new();
    let cpu0 = process_cpu_ns();
    let mut starts = Vec::with_capacity(frames.len() * times + 1);
    let t0 = Instant::now();
    for _ in 0..times {
        for f in frames {
            starts.push(Instant::now());
            persons.clear();
            det.detect(f, &mut persons).map_err(|e| e.to_string())?;
        }
    }
    starts.push(Instant::now());
    let n = (frames.len() * times) as f64;
    let fps = n / t0.elapsed().as_secs_f64();
    let cpu = (process_cpu_ns() - cpu0) as f64 / 1e6 / n;
    Ok((fps, median_interval_ms(&starts), cpu))
}

#[derive(Clone, Copy)]
struct Row {
    det_fps: f64,
    det_med: f64,
    det_cpu: Option<f64>,
    pipe_fps: f64,
    pipe_med: f64,
    /// pipeline / det-only: wall fps, and fps from the median intervals.
    ratio_wall: f64,
    ratio_med: f64,
    p50: Option<f64>,
    p99: Option<f64>,
    detect: Option<f64>,
    track: Option<f64>,
    cpu: Option<ThreadCpu>,
}

fn print_header() {
    println!(
        "{:<18} {:>6} | {:>21} | {:>14} | {:>13} | {:>15} | {:>13} | {:>20}",
        "clip",
        "frames",
        "det-only",
        "pipeline",
        "pipe/det",
        "latency ms",
        "pipeline ms",
        "CPU ms/frame"
    );
    println!(
        "{:<18} {:>6} | {:>6} {:>7} {:>6} | {:>6} {:>7} | {:>6} {:>6} | {:>7} {:>7} | {:>6} {:>6} | {:>6} {:>6} {:>6}",
        "", "", "fps", "med ms", "cpu", "fps", "med ms", "wall", "med", "p50", "p99", "detect", "track", "captur", "sink", "rest"
    );
}

fn print_row(name: &str, frames: u64, r: &Row) {
    println!(
        "{name:<18} {frames:>6} | {:>6.1} {:>7.2} {:>6} | {:>6.1} {:>7.2} | {:>6.3} {:>6.3} | {:>7} {:>7} | {:>6} {:>6} | {:>6} {:>6} {:>6}",
        r.det_fps,
        r.det_med,
        ms(r.det_cpu),
        r.pipe_fps,
        r.pipe_med,
        r.ratio_wall,
        r.ratio_med,
        ms(r.p50),
        ms(r.p99),
        ms(r.detect),
        ms(r.track),
        ms(r.cpu.map(|c| c.capture)),
        ms(r.cpu.map(|c| c.sink)),
        ms(r.cpu.map(|c| c.rest))
    );
}

fn verdict(ratio: f64) -> &'static str {
    if ratio >= TARGET_RATIO {
        "ok"
    } else {
        "FAIL"
    }
}

/// Part 2: pipeline fps against det-only fps, per clip.
fn throughput() -> Result<Vec<String>, String> {
    println!(
        "== throughput: pace = \"fast\", FP32 model, input 256, 2 threads, tiles {}; {ROUNDS} rounds of det-only then pipeline per clip",
        tiles()
    );
    print_header();
    let mut problems = Vec::new();
    let mut verdicts = Vec::new();
    for (name, clip, times) in CLIPS {
        let frames = read_frames(clip)?;
        let n = (frames.len() * times) as u64;
        let played = if times == 1 {
            clip.to_string()
        } else {
            let repeated = format!("{OUT_DIR}/{name}_x{times}.y4m");
            repeat_y4m(clip, times, &repeated)?;
            repeated
        };
        let poses = format!("{OUT_DIR}/{name}.poses.jsonl");
        let cfg = config(&played, false, &poses)?;
        let mut det = Detector::new(&cfg.detector).map_err(|e| e.to_string())?;
        let label = format!("{name} x{times}");
        let mut rows: Vec<Row> = Vec::new();
        for round in 1..=ROUNDS {
            let (det_fps, det_med, det_cpu) = det_only(&mut det, &frames, times)?;
            let run = run_pipeline(&cfg, None, Some(n as usize + 8), |_, _| {})?;
            let s = &run.ended.stats;
            let pipe_fps = s.frames_processed as f64 / run.wall_s;
            let pipe_med = median_interval_ms(&run.starts);
            let row = Row {
                det_fps,
                det_med,
                det_cpu: Some(det_cpu),
                pipe_fps,
                pipe_med,
                ratio_wall: pipe_fps / det_fps,
                ratio_med: det_med / pipe_med,
                p50: s.latency_p50_ms,
                p99: s.latency_p99_ms,
                detect: s.detect_ms,
                track: s.track_ms,
                cpu: Some(per_frame(&run.threads, s.frames_processed)),
            };
            print_row(&format!("{label} #{round}"), s.frames_processed, &row);
            problems.extend(
                check(&format!("{label} #{round}"), &run, &poses, false, Some(n))
                    .into_iter()
                    .map(|m| format!("{label} #{round}: {m}")),
            );
            rows.push(row);
        }
        let med = |f: &dyn Fn(&Row) -> Option<f64>| {
            let v: Vec<f64> = rows.iter().filter_map(f).collect();
            (!v.is_empty()).then(|| quantile(&v, 0.5))
        };
        let m = Row {
            det_fps: med(&|r| Some(r.det_fps)).unwrap_or(f64::NAN),
            det_med: med(&|r| Some(r.det_med)).unwrap_or(f64::NAN),
            det_cpu: med(&|r| r.det_cpu),
            pipe_fps: med(&|r| Some(r.pipe_fps)).unwrap_or(f64::NAN),
            pipe_med: med(&|r| Some(r.pipe_med)).unwrap_or(f64::NAN),
            ratio_wall: med(&|r| Some(r.ratio_wall)).unwrap_or(f64::NAN),
            ratio_med: med(&|r| Some(r.ratio_med)).unwrap_or(f64::NAN),
            p50: med(&|r| r.p50),
            p99: med(&|r| r.p99),
            detect: med(&|r| r.detect),
            track: med(&|r| r.track),
            cpu: Some(ThreadCpu {
                capture: med(&|r| r.cpu.map(|c| c.capture)).unwrap_or(f64::NAN),
                sink: med(&|r| r.cpu.map(|c| c.sink)).unwrap_or(f64::NAN),
                rest: med(&|r| r.cpu.map(|c| c.rest)).unwrap_or(f64::NAN),
            }),
        };
        print_row(&format!("{name} median"), n, &m);
        let max = |f: fn(&Row) -> f64| rows.iter().map(f).fold(f64::NAN, f64::max);
        let min = |f: fn(&Row) -> f64| rows.iter().map(f).fold(f64::NAN, f64::min);
        let (det_fps, pipe_fps) = (max(|r| r.det_fps), max(|r| r.pipe_fps));
        let (det_med, pipe_med) = (min(|r| r.det_med), min(|r| r.pipe_med));
        let b = Row {
            det_fps,
            det_med,
            det_cpu: None,
            pipe_fps,
            pipe_med,
            ratio_wall: pipe_fps / det_fps,
            ratio_med: det_med / pipe_med,
            p50: None,
            p99: None,
            detect: None,
            track: None,
            cpu: None,
        };
        print_row(&format!("{name} best"), n, &b);
        verdicts.push(format!(
            "{name}: pipeline / det-only (target >= {TARGET_RATIO}): wall fps {:.3} {} (best {:.3}), median frame interval {:.3} {} (best {:.3}); pipeline overhead over its own detect: {:.2} ms/frame; latency p50 = {:.1} frame intervals",
            m.ratio_wall,
            verdict(m.ratio_wall),
            b.ratio_wall,
            m.ratio_med,
            verdict(m.ratio_med),
            b.ratio_med,
            med(&|r| r.detect.map(|d| 1e3 / r.pipe_fps - d)).unwrap_or(f64::NAN),
            m.p50.unwrap_or(f64::NAN) / m.pipe_med
        ));
    }
    for v in verdicts {
        println!("{v}");
    }
    Ok(problems)
}

fn main() {
    std::env::set_current_dir(env!("CARGO_MANIFEST_DIR")).expect("project root");
    std::fs::create_dir_all(OUT_DIR).expect("creating target/bench-pipeline");
    let frames: u64 = match std::env::var("MOCAPD_BENCH_FRAMES") {
        Ok(v) => v
            .parse()
            .expect("MOCAPD_BENCH_FRAMES must be a frame count"),
        Err(_) => 20_000,
    };
    println!("load average at start: {}", loadavg());
    let mut problems = Vec::new();
    if frames == 0 {
        println!("== memory: skipped (MOCAPD_BENCH_FRAMES=0)\n");
    } else {
        match rss(frames) {
            Ok(p) => problems.extend(p.into_iter().map(|m| format!("memory run: {m}"))),
            Err(e) => println!("memory run failed: {e}"),
        }
    }
    match throughput() {
        Ok(p) => problems.extend(p),
        Err(e) => println!("throughput failed: {e}"),
    }
    println!("load average at end: {}", loadavg());
    if problems.is_empty() {
        println!("counter checks: all consistent");
    } else {
        println!(
            "counter checks: {} problem(s), listed as CHECK above",
            problems.len()
        );
    }
}
