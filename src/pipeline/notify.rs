//! The service manager's side of the daemon loop: systemd's notify
//! protocol (sd-notify crate) for `Type=notify` and `WatchdogSec=`.
//!
//! `READY=1` once the first frame has been processed (frames flow, not
//! merely "started"); `WATCHDOG=1` every half watchdog period, but only if
//! the pipeline made progress since the last one: a frame processed, or a
//! reopen attempt of a lost camera (retrying is the daemon doing its job).
//! A worker stuck in inference or a deadlock sends nothing, and systemd
//! restarts the service. `STATUS=` carries a one-line summary for
//! `systemctl status`; `RELOADING=1` / `STOPPING=1` around a SIGHUP and a
//! stop. Without `NOTIFY_SOCKET` (not under systemd) every call is a no-op.

use super::stats::Stats;
use sd_notify::NotifyState;
use std::sync::atomic::Ordering::Relaxed;
use std::time::{Duration, Instant};

/// How often `STATUS=` is refreshed.
const STATUS_EVERY: Duration = Duration::from_secs(5);

/// The counters that show progress, read from the stats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Progress {
    pub processed: u64,
    pub reopen_attempts: u64,
}

impl Progress {
    pub fn of(stats: &Stats) -> Progress {
        Progress {
            processed: stats.processed.load(Relaxed),
            reopen_attempts: stats.reopen_attempts.load(Relaxed),
        }
    }
}

/// What the notifier decided to send this tick (kept I/O-free for tests).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Messages {
    pub ready: bool,
    pub watchdog: bool,
    pub status: Option<String>,
}

/// The decisions of the notify protocol; `Notifier` does the sending.
#[derive(Debug)]
pub struct Protocol {
    /// Half the watchdog period, when systemd asked for one.
    ping_every: Option<Duration>,
    ready: bool,
    last_ping: Instant,
    at_ping: Progress,
    last_status: Option<(Instant, Progress)>,
}

impl Protocol {
    pub fn new(watchdog: Option<Duration>, now: Instant) -> Protocol {
        Protocol {
            ping_every: watchdog.map(|w| w / 2),
            ready: false,
            last_ping: now,
            at_ping: Progress::default(),
            last_status: None,
        }
    }

    /// One tick of the daemon loop with the current counters; `persons`
    /// and `camera_lost` only go into the status line.
    pub fn tick(&mut self, now: Instant, p: Progress, persons: u64, lost: u64) -> Messages {
        let mut m = Messages::default();
        if !self.ready && p.processed > 0 {
            self.ready = true;
            m.ready = true;
        }
        if let Some(every) = self.ping_every {
            if now.duration_since(self.last_ping) >= every {
                m.watchdog = p != self.at_ping;
                self.last_ping = now;
                self.at_ping = p;
            }
        }
        let due = self
            .last_status
            .is_none_or(|(at, _)| now.duration_since(at) >= STATUS_EVERY);
        if self.ready && due {
            let fps = self.last_status.map_or(0.0, |(at, before)| {
                let dt = now.duration_since(at).as_secs_f64();
                p.processed.saturating_sub(before.processed) as f64 / dt.max(1e-3)
            });
            let mut s = format!(
                "{fps:.1} fps, {persons} person(s), {} frames processed",
                p.processed
            );
            if lost > 0 {
                s += &format!(", camera lost {lost} time(s)");
            }
            m.status = Some(s);
            self.last_status = Some((now, p));
        }
        m
    }

    /// After a reload: READY again once the new pipeline processes a
    /// frame (its counters carry on from the old one's).
    pub fn reloading(&mut self) {
        self.ready = false;
    }
}

/// Sends the protocol's messages to systemd (when it listens).
#[derive(Debug)]
pub struct Notifier {
    state: Protocol,
    warned: bool,
}

impl Notifier {
    pub fn from_env() -> Notifier {
        let watchdog = sd_notify::watchdog_enabled();
        if let Some(w) = watchdog {
            tracing::info!(
                watchdog_s = w.as_secs_f64(),
                "systemd watchdog on: pinged while frames are processed or a lost camera is retried"
            );
        }
        Notifier {
            state: Protocol::new(watchdog, Instant::now()),
            warned: false,
        }
    }

    pub fn tick(&mut self, stats: &Stats) {
        let m = self.state.tick(
            Instant::now(),
            Progress::of(stats),
            stats.persons.load(Relaxed),
            stats.camera_lost.load(Relaxed),
        );
        let mut out = Vec::new();
        if m.ready {
            out.push(NotifyState::Ready);
        }
        if m.watchdog {
            out.push(NotifyState::Watchdog);
        }
        if let Some(s) = &m.status {
            out.push(NotifyState::Status(s));
        }
        if !out.is_empty() {
            self.send(&out);
        }
    }

    pub fn reloading(&mut self) {
        self.state.reloading();
        self.send(&[NotifyState::Reloading]);
    }

    pub fn stopping(&mut self) {
        self.send(&[NotifyState::Stopping]);
    }

    fn send(&mut self, what: &[NotifyState]) {
        if let Err(e) = sd_notify::notify(what) {
            if !self.warned {
                tracing::warn!("systemd notify socket: {e}; the service manager may not see us");
                self.warned = true;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(processed: u64, reopen_attempts: u64) -> Progress {
        Progress {
            processed,
            reopen_attempts,
        }
    }

    #[test]
    fn ready_once_frames_flow_and_again_after_a_reload() {
        let t0 = Instant::now();
        let mut s = Protocol::new(None, t0);
        assert!(!s.tick(t0, p(0, 0), 0, 0).ready, "started, no frame yet");
        assert!(s.tick(t0, p(1, 0), 0, 0).ready);
        assert!(!s.tick(t0, p(2, 0), 0, 0).ready, "once");
        s.reloading();
        assert!(s.tick(t0, p(3, 0), 0, 0).ready, "after a reload");
    }

    #[test]
    fn the_watchdog_is_pinged_only_on_progress() {
        let t0 = Instant::now();
        let sec = Duration::from_secs(1);
        let mut s = Protocol::new(Some(10 * sec), t0);
        assert!(!s.tick(t0 + sec, p(5, 0), 0, 0).watchdog, "not due yet");
        assert!(s.tick(t0 + 5 * sec, p(10, 0), 0, 0).watchdog, "due, frames");
        assert!(!s.tick(t0 + 6 * sec, p(20, 0), 0, 0).watchdog, "not due");
        assert!(
            s.tick(t0 + 10 * sec, p(20, 0), 0, 0).watchdog,
            "progress since"
        );
        assert!(!s.tick(t0 + 15 * sec, p(20, 0), 0, 0).watchdog, "stuck");
        assert!(!s.tick(t0 + 20 * sec, p(20, 0), 0, 0).watchdog, "still");
        assert!(
            s.tick(t0 + 25 * sec, p(20, 1), 0, 1).watchdog,
            "a lost camera being retried"
        );
    }

    #[test]
    fn status_is_a_summary_every_few_seconds_once_ready() {
        let t0 = Instant::now();
        let mut s = Protocol::new(None, t0);
        assert_eq!(s.tick(t0, p(0, 0), 0, 0).status, None);
        assert_eq!(
            s.tick(t0, p(1, 0), 2, 0).status.as_deref(),
            Some("0.0 fps, 2 person(s), 1 frames processed")
        );
        assert_eq!(
            s.tick(t0 + Duration::from_secs(1), p(30, 0), 2, 0).status,
            None
        );
        assert_eq!(
            s.tick(t0 + STATUS_EVERY, p(151, 0), 1, 1).status.as_deref(),
            Some("30.0 fps, 1 person(s), 151 frames processed, camera lost 1 time(s)")
        );
    }
}
