//! The MQTT sink against a real Mosquitto broker (Debian's, started here
//! on a free loopback port) and real subscribers (`mosquitto_sub`): the
//! topic tree and its retained state, Home Assistant discovery, the Last
//! Will on `kill -9`, reconnection after a broker restart, TLS with a
//! throw-away CA, a refused login, and bad configs.

use common::broker::{free_port, need, retained, retained_value, Broker, Msg, Sub};
use common::daemon::{lines, signal, spawn, stderr_of, wait_lines};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

mod common;

const CLIP: &str = "target/clips/carphone_pristine.y4m";

fn dir(name: &str) -> PathBuf {
    common::daemon::dir("mqtt", name)
}

/// A carphone config with a jsonl sink and `[sinks.mqtt]` = `mqtt`.
fn config(d: &Path, pace: &str, looping: bool, mqtt: &str) -> PathBuf {
    let cfg = d.join("run.toml");
    std::fs::write(
        &cfg,
        format!(
            "[camera]\nwidth = 176\nheight = 144\nhfov_deg = 55.0\n\
             [source]\nuri = \"y4m:{CLIP}\"\npace = \"{pace}\"\nloop = {looping}\n\
             [pipeline]\nstats_interval_s = 0.5\n\
             [sinks.jsonl]\npath = \"{}\"\n\
             [sinks.mqtt]\n{mqtt}\n",
            d.join("poses.jsonl").display()
        ),
    )
    .unwrap();
    cfg
}

fn run_to_end(cfg: &Path) -> (bool, String) {
    let o = common::run_mocapd(&["run", "--config", &cfg.display().to_string()], b"", None);
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

#[test]
fn topics_retained_state_events_poses_stats_and_discovery() {
    let d = dir("topics");
    let b = Broker::start(&d, "allow_anonymous true");
    let sub = Sub::start(&b, &d, "sub", &["test/cab/#", "homeassistant/#"], &[]);
    let cfg = config(
        &d,
        "fast",
        false,
        &format!(
            "url = \"mqtt://127.0.0.1:{}\"\nprefix = \"test\"\ndevice_id = \"cab\"\n\
             poses_max_hz = 1000.0\nha_discovery = true\n",
            b.port
        ),
    );
    let (ok, log) = run_to_end(&cfg);
    assert!(ok, "{log}");
    // The stream ended: offline is published on the way out.
    sub.wait_for("test/cab/status", "offline", Duration::from_secs(5));

    let status: Vec<String> = sub
        .on("test/cab/status")
        .into_iter()
        .map(|m| m.payload)
        .collect();
    assert_eq!(status, ["online", "offline"], "{log}");
    let counts: Vec<Msg> = sub.on("test/cab/count");
    assert_eq!(
        counts.first().map(|m| m.payload.as_str()),
        Some("0"),
        "the count starts at 0"
    );
    assert!(counts.iter().any(|m| m.payload == "1"), "{counts:?}");
    assert!(counts.iter().all(|m| m.qos == 1));

    let events: Vec<Value> = sub
        .on("test/cab/events")
        .iter()
        .map(|m| serde_json::from_str(&m.payload).unwrap())
        .collect();
    assert!(!events.is_empty(), "no events");
    assert_eq!(events[0]["event"], "entered");
    for e in &events {
        assert!(
            e["id"].is_u64() && e["t"].is_f64() && e["frame"].is_u64(),
            "{e}"
        );
    }
    assert!(sub.on("test/cab/events").iter().all(|m| m.qos == 1));

    // Poses: the jsonl sink's objects, QoS 0; at 1000 Hz every frame.
    let jsonl = lines(&d.join("poses.jsonl"));
    let poses: Vec<Value> = sub
        .on("test/cab/poses")
        .iter()
        .map(|m| {
            assert_eq!(m.qos, 0);
            serde_json::from_str(&m.payload).unwrap()
        })
        .collect();
    assert!(
        poses.len() >= jsonl.len() * 9 / 10,
        "{} poses for {} frames",
        poses.len(),
        jsonl.len()
    );
    for p in &poses {
        let same = jsonl
            .iter()
            .find(|j| j["frame"] == p["frame"])
            .expect("frame in jsonl");
        assert_eq!(p, same, "the poses payload is the poses JSONL object");
    }

    let stats = sub.on("test/cab/stats");
    assert!(!stats.is_empty(), "no stats");
    let s: Value = serde_json::from_str(&stats[0].payload).unwrap();
    assert!(s["fps_in"].is_number() && s["sinks"].is_array(), "{s}");

    let disc = sub
        .msgs()
        .into_iter()
        .filter(|m| m.topic.starts_with("homeassistant/"))
        .count();
    assert_eq!(disc, 2, "one sensor and one binary sensor");

    // What a late subscriber finds: the last state, retained.
    let held = retained(&b, "#", &[]);
    assert_eq!(
        retained_value(&held, "test/cab/status").as_deref(),
        Some("offline")
    );
    let last_count = jsonl.last().unwrap()["count"].to_string();
    assert_eq!(retained_value(&held, "test/cab/count"), Some(last_count));
    let sensor =
        retained_value(&held, "homeassistant/sensor/test_cab/count/config").expect("sensor config");
    let sensor: Value = serde_json::from_str(&sensor).unwrap();
    assert_eq!(sensor["state_topic"], "test/cab/count");
    assert_eq!(sensor["availability_topic"], "test/cab/status");
    let occupied = retained_value(
        &held,
        "homeassistant/binary_sensor/test_cab/occupied/config",
    )
    .expect("binary sensor config");
    assert!(
        occupied.contains("\"device_class\":\"occupancy\""),
        "{occupied}"
    );
}

#[test]
fn kill_9_makes_the_broker_publish_the_last_will() {
    let d = dir("will");
    let b = Broker::start(&d, "allow_anonymous true");
    let sub = Sub::start(&b, &d, "sub", &["t/k9/status"], &[]);
    let cfg = config(
        &d,
        "realtime",
        true,
        &format!(
            "url = \"mqtt://127.0.0.1:{}\"\nprefix = \"t\"\ndevice_id = \"k9\"\n",
            b.port
        ),
    );
    let child = spawn(&cfg);
    sub.wait_for("t/k9/status", "online", Duration::from_secs(30));
    signal(&child, "KILL");
    let _ = stderr_of(child);
    sub.wait_for("t/k9/status", "offline", Duration::from_secs(10));
    let held = retained(&b, "t/#", &[]);
    assert_eq!(
        retained_value(&held, "t/k9/status").as_deref(),
        Some("offline")
    );
}

#[test]
fn a_restarted_broker_gets_the_retained_state_back() {
    let d = dir("restart");
    let mut b = Broker::start(&d, "allow_anonymous true");
    let cfg = config(
        &d,
        "realtime",
        true,
        &format!(
            "url = \"mqtt://127.0.0.1:{}\"\nprefix = \"t\"\ndevice_id = \"rs\"\nha_discovery = true\n",
            b.port
        ),
    );
    let child = spawn(&cfg);
    wait_lines(&d.join("poses.jsonl"), 60);
    // The broker goes away (no persistence: it forgets every retained
    // message) and comes back on the same port.
    b.stop();
    std::thread::sleep(Duration::from_millis(1500));
    b.restart();
    let sub = Sub::start(&b, &d, "after", &["t/rs/#", "homeassistant/#"], &[]);
    sub.wait_for("t/rs/status", "online", Duration::from_secs(40));
    let start = Instant::now();
    loop {
        let held = retained(&b, "#", &[]);
        let count = retained_value(&held, "t/rs/count");
        let disc = held
            .iter()
            .filter(|m| m.topic.starts_with("homeassistant/"))
            .count();
        if count.is_some() && disc == 2 {
            assert_eq!(
                retained_value(&held, "t/rs/status").as_deref(),
                Some("online")
            );
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "retained state not back: {held:?}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    // Home Assistant restarting (its birth message) gets discovery again.
    let before = sub
        .msgs()
        .iter()
        .filter(|m| m.topic.starts_with("homeassistant/sensor"))
        .count();
    assert!(b.publish("homeassistant/status", "online", &[]));
    let start = Instant::now();
    while sub
        .msgs()
        .iter()
        .filter(|m| m.topic.starts_with("homeassistant/sensor"))
        .count()
        <= before
    {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "discovery not republished"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    signal(&child, "TERM");
    let log = stderr_of(child);
    assert!(
        log.contains("connection to mqtt://127.0.0.1") && log.contains("reconnected"),
        "{log}"
    );
    // Poses kept flowing to the other sink while the broker was away.
    let frames: Vec<u64> = lines(&d.join("poses.jsonl"))
        .iter()
        .map(|v| v["frame"].as_u64().unwrap())
        .collect();
    assert!(frames.windows(2).all(|w| w[1] > w[0]) && frames.len() > 60);
}

/// A throw-away CA and a broker certificate for 127.0.0.1, by openssl
/// (the keys readable by all: mosquitto started as root drops to its own
/// user before it reads them).
fn make_certs(d: &Path) {
    need("openssl");
    let sh = format!(
        "set -e; cd {}; \
         openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=mocapd-test-ca -keyout ca.key -out ca.pem 2>/dev/null; \
         openssl req -newkey rsa:2048 -nodes -subj /CN=127.0.0.1 -keyout server.key -out server.csr 2>/dev/null; \
         printf 'subjectAltName=IP:127.0.0.1\\n' > san.ext; \
         openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 1 -extfile san.ext -out server.pem 2>/dev/null; \
         chmod 644 ca.key server.key",
        d.display()
    );
    let ok = Command::new("sh").args(["-c", &sh]).status().unwrap();
    assert!(ok.success(), "openssl failed");
}

#[test]
fn tls_with_a_login_and_a_refused_password() {
    let d = dir("tls");
    make_certs(&d);
    need("mosquitto_passwd");
    let pw = d.join("passwd");
    let ok = Command::new("mosquitto_passwd")
        .args(["-c", "-b", &pw.display().to_string(), "cab", "s3cret-Pw"])
        .status()
        .unwrap();
    assert!(ok.success());
    let b = Broker::start(
        &d,
        &format!(
            "allow_anonymous false\npassword_file {}\ncafile {}\ncertfile {}\nkeyfile {}",
            pw.display(),
            d.join("ca.pem").display(),
            d.join("server.pem").display(),
            d.join("server.key").display()
        ),
    );
    let ca = d.join("ca.pem").display().to_string();
    let auth = ["--cafile", ca.as_str(), "-u", "cab", "-P", "s3cret-Pw"];
    let sub = Sub::start(&b, &d, "sub", &["t/tls/#"], &auth);
    std::fs::write(d.join("good.pass"), "s3cret-Pw\n").unwrap();
    std::fs::write(d.join("bad.pass"), "wrong-Pw\n").unwrap();
    let mqtt = |pass: &str| {
        format!(
            "url = \"mqtts://127.0.0.1:{}\"\nprefix = \"t\"\ndevice_id = \"tls\"\n\
             username = \"cab\"\npassword_file = \"{}\"\nca_file = \"{ca}\"\n",
            b.port,
            d.join(pass).display()
        )
    };
    let cfg = config(&d, "fast", false, &mqtt("good.pass"));
    let (ok, log) = run_to_end(&cfg);
    assert!(ok, "{log}");
    sub.wait_for("t/tls/status", "offline", Duration::from_secs(5));
    assert!(sub.on("t/tls/status").iter().any(|m| m.payload == "online"));
    assert!(!sub.on("t/tls/poses").is_empty(), "no poses over TLS");

    // A wrong password: one clear line, retries, no crash; the jsonl sink
    // gets every frame; the password is never in the log.
    let cfg = config(&d, "fast", false, &mqtt("bad.pass"));
    let (ok, log) = run_to_end(&cfg);
    assert!(ok, "{log}");
    let refusals = log.matches("refused the login").count();
    assert!(refusals >= 1, "{log}");
    assert!(
        log.lines()
            .filter(|l| l.contains("refused the login"))
            .count()
            <= 1,
        "one line, not one per retry:\n{log}"
    );
    assert!(
        !log.contains("wrong-Pw") && !log.contains("s3cret"),
        "a password in the log"
    );
    assert_eq!(lines(&d.join("poses.jsonl")).len(), 120, "{log}");
}

#[test]
fn bad_mqtt_configs_are_one_clear_error_each() {
    let d = dir("bad");
    let check = |mqtt: &str, needles: &[&str]| {
        let cfg = config(&d, "fast", false, mqtt);
        let o = common::run_mocapd(&["check-config", &cfg.display().to_string()], b"", None);
        let err =
            String::from_utf8_lossy(&o.stderr).to_string() + &String::from_utf8_lossy(&o.stdout);
        assert_eq!(o.status.code(), Some(78), "{err}");
        for n in needles {
            assert!(err.contains(n), "missing {n:?} in {err}");
        }
        let o = common::run_mocapd(&["run", "--config", &cfg.display().to_string()], b"", None);
        assert_eq!(o.status.code(), Some(78));
    };
    check(
        "url = \"http://broker:1883\"",
        &["sinks.mqtt.url = \"http://broker:1883\" must start with mqtt:// or mqtts://"],
    );
    check(
        "url = \"mqtts://127.0.0.1:8883\"\nca_file = \"/nonexistent/ca.pem\"",
        &["sinks.mqtt.ca_file = \"/nonexistent/ca.pem\" cannot be read"],
    );
    check("url = \"mqtt://127.0.0.1\"\nqos = 2", &["qos"]);
    // An unreachable broker is not a config fault: mocapd runs, retries,
    // and the other sinks get everything.
    let cfg = config(
        &d,
        "fast",
        false,
        &format!("url = \"mqtt://127.0.0.1:{}\"", free_port()),
    );
    let (ok, log) = run_to_end(&cfg);
    assert!(ok, "{log}");
    assert!(log.contains("cannot connect"), "{log}");
    assert_eq!(lines(&d.join("poses.jsonl")).len(), 120);
    assert!(log.contains("mqtt 0 written"), "{log}");
}
