//! The UART sink (`[sinks.uart]`, docs/uart.md): poses to a serial port as
//! NDJSON lines or as COBS-framed binary packets (`frame`), within what the
//! baud carries (`rate`), over a port that may come and go (`link`).
//! Binary mode also sends the frame's entered/left events and status
//! messages: online at open, a heartbeat every `heartbeat_s`, offline at
//! the end.
//!
//! Design: the sink has no thread or timer of its own. Everything happens
//! in `write` (each frame) and `stats` (each stats snapshot): reopening a
//! lost port when its backoff is due, the heartbeat when it is due. So the
//! heartbeat is as regular as frames or stats snapshots arrive.

pub mod frame;
pub mod link;
pub mod rate;

use super::{Delivery, Output, Sink, SinkError};
use crate::config::{UartMode, UartSinkConfig};
use crate::pipeline::stats::Snapshot;
use frame::{Encoder, State, StatusInfo};
use link::{Link, Opener, Wrote};
use rate::Bucket;
use std::time::{Duration, Instant};

/// How long `finish` waits for the offline status to leave the driver.
const CLOSE_WAIT: Duration = Duration::from_millis(300);

pub struct UartSink {
    mode: UartMode,
    link: Link,
    enc: Encoder,
    /// The NDJSON line, reused.
    line: Vec<u8>,
    bytes: Bucket,
    frames: Bucket,
    heartbeat: Duration,
    next_heartbeat: Instant,
    seq: u16,
    last: (u64, f64),
    info: StatusInfo,
}

impl UartSink {
    /// The sink on the configured port. Never fails: a port that cannot be
    /// opened now is retried (frames count as undelivered meanwhile).
    pub fn open(cfg: &UartSinkConfig, max_persons: usize) -> UartSink {
        let timeout = Duration::from_millis(u64::from(cfg.write_timeout_ms));
        let opener = link::serial_opener(cfg.port.clone(), cfg.baud, timeout);
        UartSink::with_opener(cfg, max_persons, opener)
    }

    /// The same over any device (tests give a fake one).
    pub fn with_opener(cfg: &UartSinkConfig, max_persons: usize, opener: Opener) -> UartSink {
        let timeout = Duration::from_millis(u64::from(cfg.write_timeout_ms));
        let sync = match cfg.mode {
            UartMode::Binary => 0x00,
            UartMode::Ndjson => b'\n',
        };
        let burst = rate::worst_frame_bytes(cfg.mode, max_persons) + frame::STATUS_WIRE_MAX;
        let max_hz = cfg.effective_max_hz(max_persons);
        tracing::info!(
            "uart: {} at {} baud, {} mode, up to {max_hz:.1} frames/s",
            cfg.port,
            cfg.baud,
            cfg.mode.name()
        );
        let mut s = UartSink {
            mode: cfg.mode,
            link: Link::new(cfg.port.clone(), opener, timeout, sync),
            enc: Encoder::new(max_persons),
            line: Vec::with_capacity(rate::worst_frame_bytes(UartMode::Ndjson, max_persons)),
            bytes: rate::byte_budget(cfg.baud, burst),
            frames: rate::frame_budget(max_hz),
            heartbeat: Duration::from_secs_f64(cfg.heartbeat_s),
            next_heartbeat: Instant::now(),
            seq: 0,
            last: (0, 0.0),
            info: StatusInfo::default(),
        };
        s.keep_up(Instant::now());
        s
    }

    /// Reopens the port when due, then sends the online status or a due
    /// heartbeat.
    fn keep_up(&mut self, now: Instant) {
        if self.link.ensure_open(now) {
            self.status(now, State::Online);
        } else if self.link.is_open() && now >= self.next_heartbeat {
            self.status(now, State::Heartbeat);
        }
    }

    /// A status message (binary mode), charged to the byte budget but never
    /// held back by it.
    fn status(&mut self, now: Instant, st: State) -> Wrote {
        self.next_heartbeat = now + self.heartbeat;
        if self.mode != UartMode::Binary {
            return Wrote::All;
        }
        let (frame, t) = self.last;
        let bytes = self.enc.status(self.seq, frame, t, st, &self.info);
        self.bytes.charge(now, bytes.len() as f64);
        let w = self.link.send(bytes);
        if w != Wrote::Closed && w != Wrote::Lost {
            self.seq = self.seq.wrapping_add(1);
        }
        w
    }

    fn count(&mut self, d: Delivery) -> Delivery {
        let c = match d {
            Delivery::Sent => &mut self.info.sent,
            Delivery::RateLimited => &mut self.info.rate_limited,
            Delivery::Undelivered => &mut self.info.undelivered,
        };
        *c = c.wrapping_add(1);
        d
    }
}

impl Sink for UartSink {
    fn name(&self) -> &'static str {
        "uart"
    }

    fn write(&mut self, out: &Output) -> Result<Delivery, SinkError> {
        let now = Instant::now();
        let f = &out.poses;
        self.last = (f.frame, f.t);
        self.info.count = f.persons.len().min(255) as u8;
        self.keep_up(now);
        if !self.link.is_open() {
            return Ok(self.count(Delivery::Undelivered));
        }
        if self.mode == UartMode::Binary && !out.events.is_empty() {
            // Events are rare and small: they go whenever the link takes them.
            let bytes = self.enc.events(self.seq, f.frame, f.t, &out.events);
            self.bytes.charge(now, bytes.len() as f64);
            if matches!(self.link.send(bytes), Wrote::All | Wrote::Short) {
                self.seq = self.seq.wrapping_add(1);
            }
        }
        if !self.frames.take(now, 1.0) {
            return Ok(self.count(Delivery::RateLimited));
        }
        let bytes: &[u8] = match self.mode {
            UartMode::Binary => self.enc.poses(self.seq, f),
            UartMode::Ndjson => {
                self.line.clear();
                serde_json::to_writer(&mut self.line, f).map_err(|e| SinkError {
                    sink: "uart",
                    message: format!("encoding poses: {e}"),
                    fatal: false,
                })?;
                self.line.push(b'\n');
                &self.line
            }
        };
        // The resync byte a dirty link adds is ignored here (one byte).
        if !self.bytes.take(now, bytes.len() as f64) {
            return Ok(self.count(Delivery::RateLimited));
        }
        let d = match self.link.send(bytes) {
            Wrote::All => {
                self.seq = self.seq.wrapping_add(1);
                Delivery::Sent
            }
            Wrote::Short => {
                self.seq = self.seq.wrapping_add(1);
                Delivery::Undelivered
            }
            Wrote::Lost | Wrote::Closed => Delivery::Undelivered,
        };
        Ok(self.count(d))
    }

    fn stats(&mut self, _snap: &Snapshot) -> Result<(), SinkError> {
        self.keep_up(Instant::now());
        Ok(())
    }

    fn finish(&mut self) -> Result<(), SinkError> {
        if self.link.is_open() {
            self.status(Instant::now(), State::Offline);
        }
        self.link.close(CLOSE_WAIT);
        let i = &self.info;
        tracing::info!(
            "uart: {} closed: {} frames sent, {} rate-limited, {} undelivered",
            self.link.path,
            i.sent,
            i.rate_limited,
            i.undelivered
        );
        Ok(())
    }
}
