//! `[sinks.uart]` end to end with real peers: socat makes a pair of
//! pseudo-terminals, `tests/peers/uart_decode.py` (pyserial, its own COBS
//! and CRC, written from docs/uart.md) reads one end, `mocapd run` writes
//! the other with the real detector on (the first frames of) the carphone
//! clip, and what arrived is compared with the JSONL sink's poses.

use serde_json::Value;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

mod common;

const CLIP: &str = "target/clips/carphone_pristine.y4m";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn dir(name: &str) -> PathBuf {
    let d = root()
        .join("target/tmp")
        .join(format!("uart-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The first `n` frames of the clip (a full run takes ~20 s on 2 cores).
fn short_clip(d: &Path, n: usize) -> PathBuf {
    let clip = root().join(CLIP);
    let mut r = BufReader::new(
        std::fs::File::open(&clip)
            .unwrap_or_else(|e| panic!("{}: {e} (run `bash scripts/setup.sh`)", clip.display())),
    );
    let mut header = String::new();
    r.read_line(&mut header).unwrap();
    let out = d.join("clip.y4m");
    let mut w = std::fs::File::create(&out).unwrap();
    w.write_all(header.as_bytes()).unwrap();
    // 176x144 4:2:0: "FRAME\n" and 176 * 144 * 3 / 2 bytes a frame.
    let mut frame = vec![0; 6 + 176 * 144 * 3 / 2];
    for _ in 0..n {
        r.read_exact(&mut frame).unwrap();
        assert_eq!(&frame[..6], b"FRAME\n");
        w.write_all(&frame).unwrap();
    }
    out
}

fn wait_for(what: &str, secs: u64, mut ok: impl FnMut() -> bool) {
    let start = Instant::now();
    while !ok() {
        assert!(start.elapsed() < Duration::from_secs(secs), "{what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A socat pty pair, `DIR/mocapd-tty` <-> `DIR/peer-tty`, killed on drop.
struct Socat(Child);

impl Socat {
    fn start(d: &Path) -> Socat {
        let link = |n: &str| format!("pty,raw,echo=0,link={}", d.join(n).display());
        let child = Command::new("socat")
            .args(["-d", "-d", &link("mocapd-tty"), &link("peer-tty")])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("socat runs (run `bash scripts/setup.sh`)");
        wait_for("socat links", 5, || {
            d.join("mocapd-tty").exists() && d.join("peer-tty").exists()
        });
        Socat(child)
    }

    fn stop(mut self) {
        let _ = Command::new("kill").arg(self.0.id().to_string()).status();
        let _ = self.0.wait();
        std::mem::forget(self);
    }
}

impl Drop for Socat {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The Python reader on `DIR/peer-tty`, writing records to `out`.
struct Decoder(Child);

impl Decoder {
    fn start(d: &Path, baud: u32, mode: &str, out: &Path) -> Decoder {
        let py = common::venv_python("serial");
        let child = Command::new(&py)
            .arg(root().join("tests/peers/uart_decode.py"))
            .args(["--port", &d.join("peer-tty").display().to_string()])
            .args(["--baud", &baud.to_string(), "--mode", mode])
            .args(["--out", &out.display().to_string()])
            .stdout(Stdio::null())
            .spawn()
            .expect("the Python decoder runs");
        wait_for("the decoder opens the port", 10, || out.exists());
        Decoder(child)
    }

    /// Stops it and returns its records.
    fn finish(mut self, out: &Path) -> Vec<Value> {
        // Let it read what is still in the pty.
        std::thread::sleep(Duration::from_millis(500));
        let _ = Command::new("kill").arg(self.0.id().to_string()).status();
        let _ = self.0.wait();
        records(out)
    }
}

impl Drop for Decoder {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn records(p: &Path) -> Vec<Value> {
    std::fs::read_to_string(p)
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

/// The `[tracking]` of a one-person clip: the worst-case frame the baud
/// must carry is one person's.
const ONE_PERSON: &str = "[tracking]\nmax_persons = 1\n";

fn config(clip: &Path, extra: &str, poses: &Path, uart: &str) -> String {
    format!(
        "[camera]\nwidth = 176\nheight = 144\nhfov_deg = 55.0\n{extra}\
         [source]\nuri = \"y4m:{}\"\npace = \"fast\"\n\
         [pipeline]\nstats_interval_s = 0.5\n\
         [sinks.jsonl]\npath = \"{}\"\n\
         [sinks.uart]\n{uart}\n",
        clip.display(),
        poses.display()
    )
}

/// `uart N written`, `M rate-limited`, `K undelivered` of the last stats line.
fn uart_counts(log: &str) -> (u64, u64, u64) {
    let line = log
        .lines()
        .rfind(|l| l.contains("stats: in"))
        .unwrap_or_else(|| panic!("no stats line: {log}"));
    let part = &line[line.find("uart ").expect("uart in the stats")..];
    // The sink's part ends at the next sink (',') or the line's notes (';').
    let part = part.split([',', ';']).next().unwrap();
    let num = |after: &str| -> u64 {
        let w: Vec<&str> = part.split_whitespace().collect();
        w.iter()
            .position(|x| *x == after)
            .map_or(0, |i| w[i - 1].parse().unwrap())
    };
    (num("written"), num("rate-limited"), num("undelivered"))
}

fn run(cfg_text: &str, d: &Path) -> String {
    let cfg = d.join("run.toml");
    std::fs::write(&cfg, cfg_text).unwrap();
    let o = common::run_mocapd(&["run", "--config", &cfg.display().to_string()], b"", None);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{err}");
    err
}

fn jsonl(p: &Path) -> Vec<Value> {
    records(p)
}

/// Every decoded poses packet equals the JSONL line of its frame to 1 mm.
fn assert_poses_match(decoded: &[Value], poses: &[Value]) -> usize {
    let mut n = 0;
    for r in decoded.iter().filter(|r| r["kind"] == "poses") {
        let f = r["frame"].as_u64().unwrap();
        let line = poses
            .iter()
            .find(|p| p["frame"].as_u64() == Some(f))
            .unwrap_or_else(|| panic!("frame {f} is not in the jsonl"));
        assert_eq!(r["count"], line["count"], "frame {f}");
        let t_ms = (line["t"].as_f64().unwrap() * 1000.0).round() as u64;
        assert_eq!(r["t_ms"].as_u64(), Some(t_ms), "frame {f}");
        let ps = line["persons"].as_array().unwrap();
        for (got, want) in r["persons"].as_array().unwrap().iter().zip(ps) {
            assert_eq!(got["id"], want["id"], "frame {f}");
            let close = |mm: &Value, m: &Value| {
                let (mm, m) = (mm.as_i64().unwrap() as f64, m.as_f64().unwrap());
                assert!(
                    (mm - m * 1000.0).abs() <= 1.0,
                    "frame {f}: {mm} mm vs {m} m"
                );
            };
            for k in 0..3 {
                close(&got["root_mm"][k], &want["root"][k]);
            }
            for j in 0..17 {
                for k in 0..3 {
                    close(&got["keypoints_mm"][j][k], &want["keypoints3d"][j][k]);
                }
            }
        }
        n += 1;
    }
    n
}

/// Every record has a good CRC and `seq` rises by one from packet to packet.
fn assert_clean_sequence(decoded: &[Value]) {
    let bad: Vec<&Value> = decoded.iter().filter(|r| r["kind"] == "bad").collect();
    assert!(bad.is_empty(), "bad frames: {bad:?}");
    let seqs: Vec<u64> = decoded.iter().map(|r| r["seq"].as_u64().unwrap()).collect();
    for w in seqs.windows(2) {
        assert_eq!(w[1], (w[0] + 1) % 65536, "seq {seqs:?}");
    }
}

#[test]
fn binary_frames_equal_the_jsonl_poses() {
    let d = dir("binary");
    let clip = short_clip(&d, 30);
    let _socat = Socat::start(&d);
    let out = d.join("decoded.jsonl");
    let dec = Decoder::start(&d, 921_600, "binary", &out);
    let poses = d.join("poses.jsonl");
    // The clip runs as fast as the pipeline goes (pace = "fast"): 30-100
    // frames/s on this machine, by its load. At the binary mode's default
    // 30 Hz the rate limit dropped frames by that speed (18 of 30 once);
    // this test is about what the wire carries (the limit's own test is
    // a_low_baud_rate_limits_and_what_arrives_is_intact), so one person at
    // most and a rate no run reaches.
    let uart = format!(
        "port = \"{}\"\nbaud = 921600\nmode = \"binary\"\nmax_hz = 500\n",
        d.join("mocapd-tty").display()
    );
    let log = run(&config(&clip, ONE_PERSON, &poses, &uart), &d);
    let decoded = dec.finish(&out);
    let poses = jsonl(&poses);
    assert_eq!(poses.len(), 30);
    let (written, limited, undelivered) = uart_counts(&log);
    assert_eq!(written + limited + undelivered, 30, "{log}");
    assert_eq!(limited, 0, "{log}");
    assert_clean_sequence(&decoded);
    let n = assert_poses_match(&decoded, &poses);
    assert_eq!(n as u64, written, "every frame sent arrived");
    assert!(written >= 20, "{written} of 30 sent at 921600 baud: {log}");
    assert!(
        decoded.iter().any(|r| r["count"] == 1),
        "the man is counted"
    );
    // Status: online first, offline last with the sink's counters.
    assert_eq!(
        (&decoded[0]["kind"], &decoded[0]["state"]),
        (&Value::from("status"), &Value::from("online"))
    );
    let last = decoded.last().unwrap();
    assert_eq!(
        (&last["kind"], &last["state"]),
        (&"status".into(), &"offline".into())
    );
    assert_eq!(last["sent"].as_u64(), Some(written));
    // The entered event of the one person, in the frame the log names.
    let entered: Vec<&Value> = decoded.iter().filter(|r| r["kind"] == "events").collect();
    assert_eq!(entered.len(), 1, "{entered:?}");
    assert_eq!(
        entered[0]["events"][0],
        serde_json::json!({"event": "entered", "id": 1})
    );
}

#[test]
fn ndjson_lines_equal_the_jsonl_lines() {
    let d = dir("ndjson");
    let clip = short_clip(&d, 20);
    let _socat = Socat::start(&d);
    let out = d.join("decoded.jsonl");
    let dec = Decoder::start(&d, 4_000_000, "ndjson", &out);
    let poses = d.join("poses.jsonl");
    // As in binary_frames_equal_the_jsonl_poses: a rate no run reaches
    // (at 50 Hz, 9 of 20 were once limited at 99 frames/s).
    let uart = format!(
        "port = \"{}\"\nbaud = 4000000\nmode = \"ndjson\"\nmax_hz = 400\n",
        d.join("mocapd-tty").display()
    );
    let log = run(&config(&clip, ONE_PERSON, &poses, &uart), &d);
    let decoded = dec.finish(&out);
    let poses = jsonl(&poses);
    let (written, limited, undelivered) = uart_counts(&log);
    assert_eq!(written + limited + undelivered, 20, "{log}");
    assert_eq!(limited, 0, "{log}");
    assert!(written >= 15, "{log}");
    assert_eq!(decoded.len() as u64, written, "{decoded:?}");
    for r in &decoded {
        assert_eq!(r["kind"], "line", "{r}");
        let v = &r["value"];
        let same = poses.iter().find(|p| p["frame"] == v["frame"]).unwrap();
        assert_eq!(v, same, "the line as the jsonl sink wrote it");
    }
}

#[test]
fn a_low_baud_rate_limits_and_what_arrives_is_intact() {
    let d = dir("lowbaud");
    let clip = short_clip(&d, 30);
    let _socat = Socat::start(&d);
    let out = d.join("decoded.jsonl");
    let dec = Decoder::start(&d, 9600, "binary", &out);
    let poses = d.join("poses.jsonl");
    // One person (153 B a frame): 9600 baud carries 6 frames/s; ask for 2.
    let uart = format!(
        "port = \"{}\"\nbaud = 9600\nmax_hz = 2\n",
        d.join("mocapd-tty").display()
    );
    let extra = ONE_PERSON;
    let log = run(&config(&clip, extra, &poses, &uart), &d);
    let decoded = dec.finish(&out);
    let (written, limited, undelivered) = uart_counts(&log);
    assert_eq!(written + limited + undelivered, 30, "{log}");
    assert!(limited >= 10 && written >= 1, "{log}");
    assert_clean_sequence(&decoded);
    assert_eq!(assert_poses_match(&decoded, &jsonl(&poses)) as u64, written);
    // A rate above what the line carries is refused by check-config.
    let cfg = d.join("bad.toml");
    let uart = "port = \"/dev/ttyUSB0\"\nbaud = 9600\nmax_hz = 30\n";
    std::fs::write(&cfg, config(&clip, extra, &poses, uart)).unwrap();
    let o = common::run_mocapd(&["check-config", &cfg.display().to_string()], b"", None);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("sinks.uart.max_hz = 30")
            && err.contains("sinks.uart.baud = 9600 carries 960 B/s"),
        "{err}"
    );
}

#[test]
fn an_absent_port_is_waited_for_and_a_lost_one_reopened() {
    let d = dir("reopen");
    let poses = d.join("poses.jsonl");
    let tty = d.join("mocapd-tty");
    let uart = format!("port = \"{}\"\nbaud = 921600\n", tty.display());
    let text = config(&root().join(CLIP), "", &poses, &uart)
        .replace("pace = \"fast\"", "pace = \"realtime\"\nloop = true");
    let cfg = d.join("run.toml");
    std::fs::write(&cfg, text).unwrap();
    let log_path = d.join("mocapd.log");
    let mut mocapd = Command::new(env!("CARGO_BIN_EXE_mocapd"))
        .args(["run", "--config", &cfg.display().to_string()])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log_path).unwrap())
        .spawn()
        .unwrap();
    let log = || std::fs::read_to_string(&log_path).unwrap_or_default();
    wait_for("frames while the port is absent", 30, || {
        std::fs::read_to_string(&poses).is_ok_and(|t| t.lines().count() >= 3)
    });
    assert!(log().contains("not available"), "{}", log());
    assert!(mocapd.try_wait().unwrap().is_none(), "mocapd keeps running");
    let poses_count = |out: &Path| records(out).iter().filter(|r| r["kind"] == "poses").count();

    // The port appears: frames start arriving.
    let socat = Socat::start(&d);
    let out1 = d.join("decoded1.jsonl");
    let dec = Decoder::start(&d, 921_600, "binary", &out1);
    wait_for("frames after the port appeared", 15, || {
        poses_count(&out1) >= 3
    });
    // It vanishes (socat removes the links) and comes back.
    socat.stop();
    let first = dec.finish(&out1);
    wait_for("the loss is logged", 10, || log().contains("lost"));
    let _socat = Socat::start(&d);
    let out2 = d.join("decoded2.jsonl");
    let dec = Decoder::start(&d, 921_600, "binary", &out2);
    wait_for("frames after the reopen", 15, || poses_count(&out2) >= 3);
    let _ = Command::new("kill")
        .args(["-TERM", &mocapd.id().to_string()])
        .status();
    let status = mocapd.wait().unwrap();
    let second = dec.finish(&out2);
    let log = log();
    assert!(status.success(), "{log}");
    // pyserial empties the input buffer when it opens the port, so what
    // mocapd sent before (the online status, perhaps part of a frame) may
    // be missed: only a first record may be bad.
    for recs in [&first, &second] {
        assert!(recs.iter().skip(1).all(|r| r["kind"] != "bad"), "{recs:?}");
    }
    assert_eq!(second.last().unwrap()["state"], "offline");
    assert_eq!(log.matches("not available").count(), 1, "{log}");
    assert_eq!(log.matches(" lost: ").count(), 1, "{log}");
    assert_eq!(log.matches("is back after").count(), 2, "{log}");
    let (_, _, undelivered) = uart_counts(&log);
    assert!(undelivered >= 3, "{log}");
}
