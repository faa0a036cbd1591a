//! A real Mosquitto broker for the tests (Debian's, started on a free
//! loopback port, killed when dropped) and real subscribers
//! (`mosquitto_sub -F %j`), shared by tests/mqtt.rs and tests/crowd.rs.

#![allow(dead_code)] // each test crate uses part of it

use serde_json::Value;
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

pub const MOSQUITTO: &str = "/usr/sbin/mosquitto";

pub fn need(tool: &str) {
    assert!(
        Path::new(tool).exists()
            || Command::new("sh")
                .args(["-c", &format!("command -v {tool} >/dev/null")])
                .status()
                .is_ok_and(|s| s.success()),
        "{tool} is missing: run `bash scripts/setup.sh` (it installs Debian mosquitto, mosquitto-clients and openssl)"
    );
}

pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A Mosquitto broker of this test, killed when dropped.
pub struct Broker {
    child: Option<Child>,
    pub port: u16,
    conf: PathBuf,
}

impl Broker {
    /// `mosquitto_pub` of one message to this broker; true if it went.
    pub fn publish(&self, topic: &str, msg: &str, auth: &[&str]) -> bool {
        let port = self.port.to_string();
        Command::new("mosquitto_pub")
            .args(["-h", "127.0.0.1", "-p", &port, "-t", topic, "-m", msg])
            .args(auth)
            .status()
            .is_ok_and(|s| s.success())
    }

    /// `listener` lines are added to the config (TLS, login).
    pub fn start(d: &Path, extra: &str) -> Broker {
        need(MOSQUITTO);
        let port = free_port();
        let conf = d.join("mosquitto.conf");
        std::fs::write(
            &conf,
            format!("listener {port} 127.0.0.1\npersistence false\n{extra}\n"),
        )
        .unwrap();
        let mut b = Broker {
            child: None,
            port,
            conf,
        };
        b.restart();
        b
    }

    pub fn restart(&mut self) {
        let log = std::fs::File::create(self.conf.with_extension("log")).unwrap();
        self.child = Some(
            Command::new(MOSQUITTO)
                .arg("-c")
                .arg(&self.conf)
                .stdout(Stdio::null())
                .stderr(log)
                .spawn()
                .expect("mosquitto starts"),
        );
        let start = Instant::now();
        while TcpStream::connect(("127.0.0.1", self.port)).is_err() {
            assert!(
                start.elapsed() < Duration::from_secs(10),
                "mosquitto did not listen on {}: {}",
                self.port,
                std::fs::read_to_string(self.conf.with_extension("log")).unwrap_or_default()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    pub fn stop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

impl Drop for Broker {
    fn drop(&mut self) {
        self.stop();
    }
}

/// One message as `mosquitto_sub -F %j` prints it.
#[derive(Debug, Clone)]
pub struct Msg {
    pub topic: String,
    pub qos: u64,
    pub payload: String,
}

pub fn parse_msgs(text: &str) -> Vec<Msg> {
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Value = serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}"));
            Msg {
                topic: v["topic"].as_str().unwrap().to_string(),
                qos: v["qos"].as_u64().unwrap(),
                payload: v["payload"].as_str().unwrap_or("").to_string(),
            }
        })
        .collect()
}

/// `mosquitto_sub` on `topics`, writing what it receives to a file.
pub struct Sub {
    child: Child,
    out: PathBuf,
}

impl Sub {
    pub fn start(b: &Broker, d: &Path, name: &str, topics: &[&str], auth: &[&str]) -> Sub {
        need("mosquitto_sub");
        let out = d.join(format!("{name}.jsonl"));
        let mut cmd = Command::new("mosquitto_sub");
        cmd.args(["-h", "127.0.0.1", "-p", &b.port.to_string(), "-q", "1"])
            .args(["-F", "%j", "-t", "probe/#"])
            .args(auth);
        for t in topics {
            cmd.args(["-t", t]);
        }
        let child = cmd
            .stdout(std::fs::File::create(&out).unwrap())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let s = Sub { child, out };
        // Subscribed once a probe published after it comes through.
        let start = Instant::now();
        while !s.msgs().iter().any(|m| m.topic == "probe/ready") {
            assert!(
                start.elapsed() < Duration::from_secs(10),
                "mosquitto_sub never subscribed"
            );
            let _ = b.publish("probe/ready", "1", auth);
            std::thread::sleep(Duration::from_millis(100));
        }
        s
    }

    pub fn msgs(&self) -> Vec<Msg> {
        parse_msgs(&std::fs::read_to_string(&self.out).unwrap_or_default())
    }

    pub fn on(&self, topic: &str) -> Vec<Msg> {
        self.msgs()
            .into_iter()
            .filter(|m| m.topic == topic)
            .collect()
    }

    /// Waits until `topic` has carried `payload`.
    pub fn wait_for(&self, topic: &str, payload: &str, within: Duration) {
        let start = Instant::now();
        while !self.on(topic).iter().any(|m| m.payload == payload) {
            assert!(
                start.elapsed() < within,
                "no {payload:?} on {topic} within {within:?}; got {:?}",
                self.on(topic)
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Sub {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// What the broker holds retained under `filter` (a fresh subscriber).
pub fn retained(b: &Broker, filter: &str, auth: &[&str]) -> Vec<Msg> {
    let o = Command::new("mosquitto_sub")
        .args(["-h", "127.0.0.1", "-p", &b.port.to_string(), "-t", filter])
        .args(["--retained-only", "-F", "%j", "-W", "1"])
        .args(auth)
        .output()
        .unwrap();
    parse_msgs(&String::from_utf8_lossy(&o.stdout))
}

pub fn retained_value(msgs: &[Msg], topic: &str) -> Option<String> {
    msgs.iter()
        .find(|m| m.topic == topic)
        .map(|m| m.payload.clone())
}
