//! What a serial line carries: the byte rate of a baud (8N1: 10 bits on the
//! wire per byte), the worst-case size of a frame in each mode, the rate
//! that fits (config validation), and the token buckets that keep the sink
//! within the line's byte rate and `max_hz` at run time.
//!
//! Design: all arithmetic here, on plain numbers and `Instant`s passed in,
//! so the budget is unit-tested without a clock or a port.

use super::frame;
use crate::config::UartMode;
use std::time::Instant;

/// Bits on the wire per byte with 8N1 (start, 8 data, stop).
pub const BITS_PER_BYTE: f64 = 10.0;

/// A realistic worst case of one person in a poses line (NDJSON mode):
/// every coordinate 8 characters (`-12.3456`, beyond +-10 m), a 10-digit
/// id, every confidence 5 characters (`0.123`), a long `t_first_seen`.
/// A unit test serialises such a person and checks it fits.
pub const NDJSON_PERSON_MAX: usize = 800;
/// The rest of a poses line: `frame` and `t` at full length, the newline.
pub const NDJSON_FRAME_MAX: usize = 100;

/// Bytes per second a baud carries (8N1).
pub fn line_bytes_per_s(baud: u32) -> f64 {
    f64::from(baud) / BITS_PER_BYTE
}

/// The largest poses frame on the wire with `max_persons` persons, plus the
/// one resynchronisation byte the sink may put before it.
pub fn worst_frame_bytes(mode: UartMode, max_persons: usize) -> usize {
    1 + match mode {
        UartMode::Binary => frame::max_poses_wire_len(max_persons),
        UartMode::Ndjson => NDJSON_FRAME_MAX + max_persons * NDJSON_PERSON_MAX,
    }
}

/// Bytes per second the status heartbeat takes (binary mode only).
pub fn heartbeat_bytes_per_s(mode: UartMode, heartbeat_s: f64) -> f64 {
    match mode {
        UartMode::Binary => frame::STATUS_WIRE_MAX as f64 / heartbeat_s,
        UartMode::Ndjson => 0.0,
    }
}

/// Worst-case bytes per second at `hz` frames per second.
pub fn worst_bytes_per_s(mode: UartMode, max_persons: usize, hz: f64, heartbeat_s: f64) -> f64 {
    hz * worst_frame_bytes(mode, max_persons) as f64 + heartbeat_bytes_per_s(mode, heartbeat_s)
}

/// The frame rate the line carries with every frame at its worst case.
pub fn carried_hz(mode: UartMode, max_persons: usize, baud: u32, heartbeat_s: f64) -> f64 {
    let free = line_bytes_per_s(baud) - heartbeat_bytes_per_s(mode, heartbeat_s);
    (free / worst_frame_bytes(mode, max_persons) as f64).max(0.0)
}

/// A token bucket: `rate` tokens a second up to `cap`, starting full.
#[derive(Debug, Clone)]
pub struct Bucket {
    rate: f64,
    cap: f64,
    tokens: f64,
    last: Option<Instant>,
}

impl Bucket {
    pub fn new(rate: f64, cap: f64) -> Bucket {
        Bucket {
            rate,
            cap,
            tokens: cap,
            last: None,
        }
    }

    fn refill(&mut self, now: Instant) {
        if let Some(last) = self.last {
            let dt = now.saturating_duration_since(last).as_secs_f64();
            self.tokens = (self.tokens + dt * self.rate).min(self.cap);
        }
        self.last = Some(now);
    }

    /// Takes `n` tokens if there are that many; false (nothing taken) if not.
    pub fn take(&mut self, now: Instant, n: f64) -> bool {
        self.refill(now);
        if self.tokens >= n {
            self.tokens -= n;
            true
        } else {
            false
        }
    }

    /// Takes `n` tokens even into debt (status messages that must go out);
    /// the frames after them pay it back.
    pub fn charge(&mut self, now: Instant, n: f64) {
        self.refill(now);
        self.tokens -= n;
    }

    pub fn tokens(&self) -> f64 {
        self.tokens
    }
}

/// The byte budget of a line: baud / 10 bytes a second, with a burst of
/// `burst` bytes (at least the largest frame, so every frame can fit).
pub fn byte_budget(baud: u32, burst: usize) -> Bucket {
    let rate = line_bytes_per_s(baud);
    Bucket::new(rate, (rate * 0.1).max(burst as f64))
}

/// `max_hz` frames a second; a burst of two absorbs the jitter of frames
/// arriving at the same nominal rate.
pub fn frame_budget(max_hz: f64) -> Bucket {
    Bucket::new(max_hz, 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::{PoseFrame, PosePerson};
    use std::time::Duration;

    #[test]
    fn baud_to_bytes_and_worst_cases() {
        assert_eq!(line_bytes_per_s(115_200), 11_520.0);
        assert_eq!(worst_frame_bytes(UartMode::Binary, 8), 1067);
        assert_eq!(worst_frame_bytes(UartMode::Ndjson, 1), 901);
        // 115200 baud binary, 8 persons, 1 s heartbeat: (11520 - 36) / 1067.
        assert_eq!(frame::STATUS_WIRE_MAX, 36);
        let hz = carried_hz(UartMode::Binary, 8, 115_200, 1.0);
        assert!((hz - 10.763).abs() < 0.001, "{hz}");
        let need = worst_bytes_per_s(UartMode::Binary, 8, 30.0, 1.0);
        assert_eq!(need, 30.0 * 1067.0 + 36.0);
        assert_eq!(carried_hz(UartMode::Binary, 32, 1200, 0.1), 0.0);
    }

    #[test]
    fn ndjson_estimate_covers_a_long_person() {
        let big = -12.345_6;
        let p = PosePerson {
            id: 4_000_000_000,
            score: 0.123,
            height_m: 1.234,
            height_sd_m: 0.05,
            root: [big; 3],
            keypoints3d: [[big; 3]; 17],
            keypoints_conf: [0.123; 17],
            t_first_seen: 123_456.789_1,
        };
        let one = |persons: Vec<PosePerson>| {
            let f = PoseFrame {
                frame: u64::MAX,
                t: 123_456.033_366_666_67,
                count: persons.len(),
                persons,
            };
            serde_json::to_vec(&f).unwrap().len() + 1
        };
        let empty = one(vec![]);
        let person = one(vec![p.clone(), p]) - empty;
        assert!(empty <= NDJSON_FRAME_MAX, "{empty}");
        assert!(person <= 2 * NDJSON_PERSON_MAX, "{person}");
    }

    #[test]
    fn bucket_refills_at_its_rate_and_caps() {
        let t0 = Instant::now();
        let mut b = byte_budget(9600, 500);
        // 960 B/s, burst max(96, 500) = 500.
        assert!(b.take(t0, 400.0));
        assert!(!b.take(t0, 200.0), "100 left");
        assert_eq!(b.tokens(), 100.0);
        assert!(b.take(t0 + Duration::from_millis(250), 340.0), "100 + 240");
        assert!(b.tokens().abs() < 1e-9);
        // A long pause refills only up to the burst.
        assert!(!b.take(t0 + Duration::from_secs(60), 501.0));
        assert_eq!(b.tokens(), 500.0);
        b.charge(t0 + Duration::from_secs(60), 600.0);
        assert_eq!(b.tokens(), -100.0);
        assert!(!b.take(t0 + Duration::from_secs(60), 1.0), "in debt");
    }

    #[test]
    fn frame_budget_passes_a_steady_rate_and_halves_a_double_one() {
        let t0 = Instant::now();
        let mut f = frame_budget(10.0);
        let mut sent = 0;
        // 20 Hz in for 10 s against a 10 Hz budget: about 100 (+2 burst).
        for i in 0..200 {
            if f.take(t0 + Duration::from_millis(50 * i), 1.0) {
                sent += 1;
            }
        }
        assert!((100..=103).contains(&sent), "{sent}");
        let mut f = frame_budget(10.0);
        let all = (0..100)
            .filter(|i| f.take(t0 + Duration::from_millis(100 * i + i % 3), 1.0))
            .count();
        assert_eq!(all, 100, "a jittery 10 Hz passes whole");
    }
}
