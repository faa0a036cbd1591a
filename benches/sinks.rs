//! The sinks bench (`cargo bench --bench sinks`, after scripts/setup.sh:
//! needs the model, the carphone clip, Mosquitto, mosquitto-clients and
//! socat): what each sink costs per frame, and whether a stalled peer slows
//! the pipeline.
//!
//! Part 1, encode cost (no I/O): realistic `PoseFrame`s of 1 and 6 persons
//! (the tracker's output on `Crowd(1)` and `Crowd(6)`, seed 1, noise 1,
//! frames where exactly that many are tracked) through each sink's encoder:
//! `serde_json::to_vec` (what the MQTT sink publishes on `poses`; the jsonl
//! sink writes the same text), the UART binary encoder (COBS + CRC), UART
//! NDJSON (`to_writer` into a reused line, as the sink does), CAN classic
//! and CAN FD (one cycle with joints, `State::Running`). Each row: the
//! median over BATCHES batches of ns per frame (each batch ~ENCODES frames),
//! the fastest and slowest batch, and the bytes (CAN: frames and payload
//! bytes) one frame makes.
//!
//! Part 2, stalled peer against healthy, same run: the real detector (default
//! `[detector]`) on carphone played five times in a row (a repeated Y4M under
//! target/bench-sinks/, 600 frames, 176x144), `pace = "fast"`, a jsonl sink
//! in every run. Per round (MOCAPD_BENCH_ROUNDS, default 3), in order:
//! `jsonl only` (the baseline); `mqtt healthy` (plus the MQTT sink to a
//! Mosquitto of this bench, `poses_max_hz = 1000` so every frame publishes);
//! `mqtt stalled` (the same broker SIGSTOPped once mocapd is connected: the
//! TCP connection stays open, nothing is read; SIGCONT after `stop()`);
//! `mqtt absent` (a free port with nothing listening); `uart healthy` (the
//! UART sink, binary at 921600 baud, `max_hz` the most the line carries at
//! `max_persons`, on one end of a fresh socat pty pair whose other end a
//! thread reads and discards); `uart full` (a fresh pair nobody reads, its
//! buffers filled by the bench before the sink opens, so the line is full
//! from the first frame instead of after minutes). The MQTT sink connects in
//! the background: each mqtt run waits (untimed, after `build`) until
//! `mosquitto_sub` sees its retained `status` = online. `fps` = frames /
//! wall time from `Pipeline::start` to the end of the stream
//! (`is_finished`); `/base` = over the baseline of the same round; the sink
//! counters are the peer sink's from `Ended.stats.sinks`. A stall the run
//! never felt (nothing undelivered) is flagged: its verdict proves nothing.
//! Verdicts: the median over rounds of stalled/healthy and stalled/baseline
//! per peer, target >= 0.95 (the pipeline is not slowed). The load average
//! is printed at the start and the end. The processes started here
//! (Mosquitto, socat) are stopped by their pid, also on panic (Drop).

use mocapd::bench::{quantile, scene_config};
use mocapd::config::{Config, UartMode};
use mocapd::formats::PoseFrame;
use mocapd::pipeline::{self, stats::SinkSnapshot, Carry, Pipeline};
use mocapd::sim::{generate, Scenario};
use mocapd::sink::can::frames as can;
use mocapd::sink::uart::{frame as uart, rate};
use mocapd::stage::Stage;
use std::hint::black_box;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const OUT_DIR: &str = "target/bench-sinks";
const CARPHONE: &str = "target/clips/carphone_pristine.y4m";
const TIMES: usize = 5;
const ROUNDS: usize = 3;
const BATCHES: usize = 7;
const ENCODES: usize = 10_000;
const BAUD: u32 = 921_600;
const TARGET_RATIO: f64 = 0.95;

// ---------------------------------------------------------------- part 1

/// The tracker's frames of `Crowd(n)` with exactly `n` persons.
fn pose_frames(n: u8) -> Vec<PoseFrame> {
    let scene = generate(Scenario::Crowd(n), 1, 1.0);
    let mut stage = Stage::new(&scene_config(&scene, ""));
    let mut out = Vec::new();
    for f in &scene.detections {
        let p = stage.process(f.frame, f.t, &f.persons);
        if p.persons.len() == usize::from(n) {
            out.push(p.clone());
        }
    }
    out
}

/// Median, min and max ns per frame over the batches; `enc` returns the
/// frame's size (kept alive through black_box).
fn time_encoder(frames: &[PoseFrame], mut enc: impl FnMut(&PoseFrame) -> usize) -> [f64; 3] {
    let passes = ENCODES.div_ceil(frames.len());
    let per_batch = (passes * frames.len()) as f64;
    let mut ns = Vec::with_capacity(BATCHES);
    for _ in 0..=BATCHES {
        let t = Instant::now();
        let mut total = 0usize;
        for _ in 0..passes {
            for f in frames {
                total += enc(black_box(f));
            }
        }
        black_box(total);
        ns.push(t.elapsed().as_nanos() as f64 / per_batch);
    }
    ns.remove(0); // warm-up batch
    let min = ns.iter().copied().fold(f64::INFINITY, f64::min);
    let max = ns.iter().copied().fold(0.0, f64::max);
    [quantile(&ns, 0.5), min, max]
}

fn encode_costs() {
    println!("== encode cost per frame (no I/O): {BATCHES} batches of ~{ENCODES} frames, median");
    println!(
        "{:>7} {:<14} {:>7} {:>10} {:>10} {:>10} {:>18}",
        "persons", "encoder", "frames", "med ns", "min ns", "max ns", "out per frame"
    );
    for n in [1u8, 6] {
        let frames = pose_frames(n);
        let mut bin = uart::Encoder::new(8);
        let mut line = Vec::with_capacity(rate::worst_frame_bytes(UartMode::Ndjson, 8));
        let mut classic = can::Encoder::new(0x300, false, true);
        let mut fd = can::Encoder::new(0x300, true, true);
        let can_out = |enc: &mut can::Encoder| {
            let fr = enc.encode(&frames[0], can::State::Running);
            let bytes: usize = fr.iter().map(|f| f.payload().len()).sum();
            format!("{} fr / {bytes} B", fr.len())
        };
        let sizes = [
            format!("{} B", serde_json::to_vec(&frames[0]).unwrap().len()),
            format!("{} B", bin.poses(0, &frames[0]).len()),
            format!("{} B", serde_json::to_string(&frames[0]).unwrap().len() + 1),
            can_out(&mut classic),
            can_out(&mut fd),
        ];
        let rows: [(&str, [f64; 3]); 5] = [
            (
                "json to_vec",
                time_encoder(&frames, |f| serde_json::to_vec(f).unwrap().len()),
            ),
            (
                "uart binary",
                time_encoder(&frames, |f| bin.poses(7, f).len()),
            ),
            (
                "uart ndjson",
                time_encoder(&frames, |f| {
                    line.clear();
                    serde_json::to_writer(&mut line, f).unwrap();
                    line.push(b'\n');
                    line.len()
                }),
            ),
            (
                "can classic",
                time_encoder(&frames, |f| classic.encode(f, can::State::Running).len()),
            ),
            (
                "can fd",
                time_encoder(&frames, |f| fd.encode(f, can::State::Running).len()),
            ),
        ];
        for ((name, [med, min, max]), size) in rows.iter().zip(&sizes) {
            println!(
                "{n:>7} {name:<14} {:>7} {med:>10.0} {min:>10.0} {max:>10.0} {size:>18}",
                frames.len()
            );
        }
    }
    println!();
}

// ---------------------------------------------------------------- part 2

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("a free loopback port");
    l.local_addr().expect("its address").port()
}

fn wait_for(what: &str, secs: u64, mut ok: impl FnMut() -> bool) -> Result<(), String> {
    let end = Instant::now() + Duration::from_secs(secs);
    while !ok() {
        if Instant::now() > end {
            return Err(format!("{what}: not within {secs} s"));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    Ok(())
}

/// A process this bench started; resumed (if stopped), killed and reaped
/// by its pid when dropped.
struct Proc(Child);

impl Proc {
    fn spawn(cmd: &mut Command) -> Result<Proc, String> {
        cmd.stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .map(Proc)
            .map_err(|e| format!("{cmd:?}: {e} (run scripts/setup.sh)"))
    }

    fn signal(&self, sig: libc::c_int) {
        // SAFETY: kill(2) on the pid of our own child, not yet reaped.
        unsafe { libc::kill(self.0.id() as libc::pid_t, sig) };
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        self.signal(libc::SIGCONT);
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn start_broker() -> Result<(Proc, u16), String> {
    let port = free_port();
    let conf = format!("{OUT_DIR}/mosquitto.conf");
    std::fs::write(
        &conf,
        format!("listener {port} 127.0.0.1\npersistence false\nallow_anonymous true\n"),
    )
    .map_err(|e| format!("{conf}: {e}"))?;
    let p = Proc::spawn(Command::new("/usr/sbin/mosquitto").args(["-c", &conf]))?;
    wait_for("mosquitto listening", 10, || {
        TcpStream::connect(("127.0.0.1", port)).is_ok()
    })?;
    Ok((p, port))
}

/// Waits until the broker holds `status` = online for `device`.
fn wait_online(port: u16, device: &str) -> Result<(), String> {
    let topic = format!("bench/{device}/status");
    wait_for(&format!("mqtt {device} online"), 10, || {
        Command::new("mosquitto_sub")
            .args(["-h", "127.0.0.1", "-p", &port.to_string(), "-t", &topic])
            .args(["-C", "1", "-W", "1"])
            .output()
            .is_ok_and(|o| o.stdout.starts_with(b"online"))
    })
}

/// A fresh socat pty pair: (process, mocapd's end, the peer's end).
fn socat(tag: &str) -> Result<(Proc, String, String), String> {
    let (a, b) = (
        format!("{OUT_DIR}/{tag}-mocapd-tty"),
        format!("{OUT_DIR}/{tag}-peer-tty"),
    );
    let _ = (std::fs::remove_file(&a), std::fs::remove_file(&b));
    let link = |p: &str| format!("pty,raw,echo=0,link={p}");
    let p = Proc::spawn(Command::new("socat").args(["-d", "-d", &link(&a), &link(&b)]))?;
    wait_for("socat links", 5, || {
        Path::new(&a).exists() && Path::new(&b).exists()
    })?;
    Ok((p, a, b))
}

/// Reads and discards `path` until it fails (socat gone).
fn drain(path: String) {
    std::thread::spawn(move || {
        let Ok(mut f) = std::fs::File::open(&path) else {
            return;
        };
        let mut buf = [0u8; 4096];
        while matches!(f.read(&mut buf), Ok(n) if n > 0) {}
    });
}

/// Writes zeros (the binary resync byte) into `path` until nothing more
/// goes for 300 ms; returns the open end (keep it until the sink opened
/// the tty: socat ends when the last one closes) and the bytes taken.
fn fill(path: &str) -> Result<(std::fs::File, usize), String> {
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY)
        .open(path)
        .map_err(|e| format!("{path}: {e}"))?;
    let (chunk, mut total, mut last) = ([0u8; 1024], 0, Instant::now());
    while last.elapsed() < Duration::from_millis(300) && total < 64 << 20 {
        match f.write(&chunk) {
            Ok(n) if n > 0 => (total, last) = (total + n, Instant::now()),
            _ => std::thread::sleep(Duration::from_millis(5)),
        }
    }
    Ok((f, total))
}

#[derive(Clone, Copy, PartialEq)]
enum Peer {
    None,
    Mqtt(u16),
    Uart,
}

fn config(clip: &str, poses: &str, peer: Peer, device: &str, tty: &str) -> Result<Config, String> {
    let hz = rate::carried_hz(UartMode::Binary, 8, BAUD, 1.0);
    let sink = match peer {
        Peer::None => String::new(),
        Peer::Mqtt(port) => format!(
            "[sinks.mqtt]\nurl = \"mqtt://127.0.0.1:{port}\"\nprefix = \"bench\"\n\
             device_id = \"{device}\"\nposes_max_hz = 1000\n"
        ),
        Peer::Uart => format!(
            "[sinks.uart]\nport = \"{tty}\"\nbaud = {BAUD}\nmode = \"binary\"\nmax_hz = {:.1}\n",
            (hz * 10.0).floor() / 10.0
        ),
    };
    let text = format!(
        "[camera]\nwidth = 176\nheight = 144\nhfov_deg = 55\n\
         [source]\nuri = \"y4m:{clip}\"\npace = \"fast\"\nloop = false\n\
         [pipeline]\nstats_interval_s = 86400\n\
         [sinks.jsonl]\npath = \"{poses}\"\n{sink}"
    );
    Config::from_toml(&text, "<bench config>").map_err(|e| e.to_string())
}

/// One timed run.
struct Run {
    fps: f64,
    frames: u64,
    peer: Option<SinkSnapshot>,
    problems: Vec<String>,
}

/// Builds (untimed; opens the sinks), calls `ready` (connect, stall,
/// fill), times `start` to the end of the stream, stops, calls `done`.
fn run(
    cfg: &Config,
    ready: impl FnOnce() -> Result<(), String>,
    done: impl FnOnce(),
) -> Result<Run, String> {
    let parts = pipeline::build(cfg, false).map_err(|e| e.to_string())?;
    ready()?;
    let t0 = Instant::now();
    let p = Pipeline::start(cfg, parts, Carry::default());
    while !p.is_finished() {
        std::thread::sleep(Duration::from_millis(1));
    }
    let wall = t0.elapsed().as_secs_f64();
    let ended = p.stop();
    done();
    let s = &ended.stats;
    let mut problems = Vec::new();
    if let Err(e) = &ended.result {
        problems.push(format!("ended with an error: {e}"));
    }
    let expected = 120 * TIMES as u64;
    if s.frames_processed != expected || s.dropped_capture != 0 {
        problems.push(format!(
            "{} processed, {} dropped at capture, of {expected}",
            s.frames_processed, s.dropped_capture
        ));
    }
    for k in s.sinks.iter().filter(|k| k.name == "jsonl") {
        if k.written != s.frames_processed || k.dropped != 0 {
            problems.push(format!(
                "jsonl: {} written, {} dropped",
                k.written, k.dropped
            ));
        }
    }
    Ok(Run {
        fps: s.frames_processed as f64 / wall,
        frames: s.frames_processed,
        peer: s.sinks.iter().find(|k| k.name != "jsonl").cloned(),
        problems,
    })
}

const VARIANTS: [&str; 6] = [
    "jsonl only",
    "mqtt healthy",
    "mqtt stalled",
    "mqtt absent",
    "uart healthy",
    "uart full",
];

/// One variant of one round.
fn variant(i: usize, round: usize, clip: &str, broker: &Proc, port: u16) -> Result<Run, String> {
    let poses = format!("{OUT_DIR}/poses.jsonl");
    let device = format!("r{round}v{i}");
    let mqtt = |port| config(clip, &poses, Peer::Mqtt(port), &device, "");
    match VARIANTS[i] {
        "jsonl only" => run(&config(clip, &poses, Peer::None, "", "")?, || Ok(()), || {}),
        "mqtt healthy" => run(&mqtt(port)?, || wait_online(port, &device), || {}),
        "mqtt stalled" => run(
            &mqtt(port)?,
            || {
                wait_online(port, &device)?;
                broker.signal(libc::SIGSTOP);
                Ok(())
            },
            || broker.signal(libc::SIGCONT),
        ),
        "mqtt absent" => run(&mqtt(free_port())?, || Ok(()), || {}),
        "uart healthy" => {
            let (_socat, a, b) = socat("healthy")?;
            drain(b);
            run(&config(clip, &poses, Peer::Uart, "", &a)?, || Ok(()), || {})
        }
        _ => {
            let (_socat, a, _) = socat("full")?;
            let (held, bytes) = fill(&a)?;
            println!("  (uart full #{round}: {bytes} B fill the pty pair before the sink opens)");
            run(
                &config(clip, &poses, Peer::Uart, "", &a)?,
                move || {
                    drop(held);
                    Ok(())
                },
                || {},
            )
        }
    }
}

fn repeat_y4m(src: &str, times: usize, dst: &str) -> Result<(), String> {
    let bytes = std::fs::read(src).map_err(|e| format!("{src}: {e} (run scripts/setup.sh)"))?;
    let split = bytes
        .iter()
        .position(|&b| b == b'\n')
        .ok_or("no Y4M header")?
        + 1;
    let mut out = bytes[..split].to_vec();
    for _ in 0..times {
        out.extend_from_slice(&bytes[split..]);
    }
    std::fs::write(dst, out).map_err(|e| format!("{dst}: {e}"))
}

fn stalls(rounds: usize) -> Result<(), String> {
    let clip = format!("{OUT_DIR}/carphone_x{TIMES}.y4m");
    repeat_y4m(CARPHONE, TIMES, &clip)?;
    let (broker, port) = start_broker()?;
    println!(
        "== stalled peer against healthy: carphone x{TIMES} (176x144), pace = \"fast\", FP32 model, {rounds} rounds"
    );
    println!(
        "{:<17} {:>6} {:>7} {:>6} | {:>7} {:>8} {:>8} {:>7}",
        "run", "frames", "fps", "/base", "written", "rate_lim", "undeliv", "dropped"
    );
    // fps[variant][round]
    let mut fps = vec![Vec::new(); VARIANTS.len()];
    let mut problems = Vec::new();
    for round in 1..=rounds {
        for (i, name) in VARIANTS.iter().enumerate() {
            let r = variant(i, round, &clip, &broker, port)?;
            let base = fps[0].last().copied().unwrap_or(r.fps);
            let counts = r.peer.as_ref().map_or_else(
                || format!("{:>7} {:>8} {:>8} {:>7}", "-", "-", "-", "-"),
                |k| {
                    format!(
                        "{:>7} {:>8} {:>8} {:>7}",
                        k.written, k.rate_limited, k.undelivered, k.dropped
                    )
                },
            );
            println!(
                "{:<17} {:>6} {:>7.2} {:>6.3} | {counts}",
                format!("{name} #{round}"),
                r.frames,
                r.fps,
                r.fps / base
            );
            let stalled = name.ends_with("stalled") || name.ends_with("full");
            if stalled && r.peer.as_ref().is_some_and(|k| k.undelivered == 0) {
                problems.push(format!(
                    "{name} #{round}: nothing undelivered: the stall was never felt"
                ));
            }
            problems.extend(r.problems.iter().map(|m| format!("{name} #{round}: {m}")));
            fps[i].push(r.fps);
        }
    }
    let ratio = |a: usize, b: usize| {
        let v: Vec<f64> = fps[a].iter().zip(&fps[b]).map(|(x, y)| x / y).collect();
        quantile(&v, 0.5)
    };
    println!("median over rounds:");
    for (i, name) in VARIANTS.iter().enumerate() {
        println!(
            "{name:<17} {:>6} {:>7.2} {:>6.3}",
            "",
            quantile(&fps[i], 0.5),
            ratio(i, 0)
        );
    }
    let verdict = |r: f64| if r >= TARGET_RATIO { "ok" } else { "FAIL" };
    for (stalled, healthy, what) in [
        (2, 1, "mqtt stalled"),
        (3, 1, "mqtt absent"),
        (5, 4, "uart full"),
    ] {
        let (sh, sb) = (ratio(stalled, healthy), ratio(stalled, 0));
        println!(
            "{what}: / healthy {sh:.3} {}, / baseline {sb:.3} {} (target >= {TARGET_RATIO})",
            verdict(sh),
            verdict(sb)
        );
    }
    for p in &problems {
        println!("CHECK {p}");
    }
    if problems.is_empty() {
        println!("checks: every frame processed and in the jsonl file, every stall felt");
    }
    Ok(())
}

fn main() {
    std::env::set_current_dir(env!("CARGO_MANIFEST_DIR")).expect("project root");
    std::fs::create_dir_all(OUT_DIR).expect("creating target/bench-sinks");
    let rounds = std::env::var("MOCAPD_BENCH_ROUNDS")
        .map_or(ROUNDS, |v| v.parse().expect("MOCAPD_BENCH_ROUNDS: a count"));
    println!("load average at start: {}", loadavg());
    encode_costs();
    if let Err(e) = stalls(rounds) {
        println!("stalled-peer part failed: {e}");
    }
    println!("load average at end: {}", loadavg());
}
