//! What the MQTT sink publishes and when, without any I/O: the retained
//! state (status, count, discovery) owed to the broker after every
//! (re)connect, the held person count, the bounded queue of entered/left
//! events kept while the broker is away, and the poses rate limit. The
//! shim (`super`) asks `pending()` for the next message, tries to hand it to
//! the client and reports `sent()`; nothing here blocks or allocates per
//! frame beyond the queued events.
//!
//! Design: one state machine (as rumqttc keeps its own in `state.rs`),
//! driven from two threads under one mutex: the sink thread (frames) and the
//! connection thread (connect, disconnect, Home Assistant's birth message).

use crate::sink::TimedEvent;
use std::collections::VecDeque;

/// A message the state owes the broker, in the order it is sent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pending {
    /// `status` = online (retained).
    Online,
    /// The i-th Home Assistant discovery config (retained).
    Discovery(usize),
    /// `count` (retained).
    Count(u32),
    /// The oldest queued event (QoS 1).
    Event(TimedEvent),
}

/// What to do with one frame's poses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PosesDecision {
    Publish,
    RateLimited,
    /// Not connected: the frame is not kept (poses are QoS 0, live data).
    Disconnected,
}

/// The count a subscriber sees: a new value is shown once it has held for
/// `hold` seconds of frame time, so a person missed for a frame or two does
/// not flicker the count (a complaint of Frigate's users). It starts at 0,
/// the daemon's own count before anyone is confirmed, so the retained value
/// of a previous run never outlives a restart.
#[derive(Debug, Clone)]
struct CountHold {
    hold: f64,
    shown: u32,
    candidate: u32,
    since: f64,
}

impl CountHold {
    /// Returns true when the shown count changed.
    fn observe(&mut self, t: f64, n: u32) -> bool {
        if n != self.candidate {
            self.candidate = n;
            self.since = t;
        }
        if self.candidate != self.shown && t - self.since >= self.hold {
            self.shown = self.candidate;
            return true;
        }
        false
    }
}

#[derive(Debug)]
pub struct PublishState {
    connected: bool,
    online_due: bool,
    /// Discovery configs still to send after this connect (index of the next).
    discovery_next: Option<usize>,
    discovery_len: usize,
    count: CountHold,
    count_due: bool,
    events: VecDeque<TimedEvent>,
    events_cap: usize,
    /// Events dropped because the queue was full (broker away too long).
    pub events_dropped: u64,
    /// Seconds between poses messages; None = the poses topic is off.
    poses_interval: Option<f64>,
    poses_next: f64,
}

impl PublishState {
    /// `discovery_len` configs are owed after each connect (0 = no discovery).
    pub fn new(
        poses_max_hz: f64,
        count_hold_s: f64,
        events_cap: usize,
        discovery_len: usize,
    ) -> PublishState {
        PublishState {
            connected: false,
            online_due: false,
            discovery_next: None,
            discovery_len,
            count: CountHold {
                hold: count_hold_s,
                shown: 0,
                candidate: 0,
                since: f64::NEG_INFINITY,
            },
            count_due: false,
            events: VecDeque::with_capacity(events_cap),
            events_cap: events_cap.max(1),
            events_dropped: 0,
            poses_interval: (poses_max_hz > 0.0).then(|| 1.0 / poses_max_hz),
            poses_next: f64::NEG_INFINITY,
        }
    }

    pub fn is_connected(&self) -> bool {
        self.connected
    }

    /// The broker accepted the connection: the retained state is owed again
    /// (the broker may have restarted without it).
    pub fn on_connected(&mut self) {
        self.connected = true;
        self.online_due = true;
        self.discovery_next = (self.discovery_len > 0).then_some(0);
        self.count_due = true;
    }

    pub fn on_disconnected(&mut self) {
        self.connected = false;
    }

    /// Home Assistant announced itself (`<ha_prefix>/status` = online): it
    /// wants the discovery configs and the state again.
    pub fn on_ha_online(&mut self) {
        if self.discovery_len > 0 {
            self.discovery_next = Some(0);
        }
        self.count_due = true;
    }

    /// One processed frame: its time, confirmed count and events.
    pub fn on_frame(&mut self, t: f64, count: usize, events: &[TimedEvent]) {
        if self.count.observe(t, count.min(u32::MAX as usize) as u32) {
            self.count_due = true;
        }
        for e in events {
            if self.events.len() >= self.events_cap {
                self.events.pop_front();
                self.events_dropped += 1;
            }
            self.events.push_back(*e);
        }
    }

    /// The count a subscriber should see now.
    pub fn shown_count(&self) -> u32 {
        self.count.shown
    }

    /// The next message owed, if connected.
    pub fn pending(&self) -> Option<Pending> {
        if !self.connected {
            return None;
        }
        if self.online_due {
            return Some(Pending::Online);
        }
        if let Some(i) = self.discovery_next {
            return Some(Pending::Discovery(i));
        }
        if self.count_due {
            return Some(Pending::Count(self.count.shown));
        }
        self.events.front().map(|e| Pending::Event(*e))
    }

    /// `p` (from `pending`) was handed to the client.
    pub fn sent(&mut self, p: Pending) {
        match p {
            Pending::Online => self.online_due = false,
            Pending::Discovery(i) => {
                self.discovery_next = (i + 1 < self.discovery_len).then_some(i + 1);
            }
            Pending::Count(n) => {
                if n == self.count.shown {
                    self.count_due = false;
                }
            }
            Pending::Event(e) => {
                if self.events.front() == Some(&e) {
                    self.events.pop_front();
                }
            }
        }
    }

    /// Whether this frame's poses go out, at wall time `now` seconds.
    pub fn poses(&mut self, now: f64) -> PosesDecision {
        let Some(interval) = self.poses_interval else {
            return PosesDecision::RateLimited;
        };
        if !self.connected {
            return PosesDecision::Disconnected;
        }
        // (1 us of slack for frame times that are sums of 1/fps.)
        if now + 1e-6 < self.poses_next {
            return PosesDecision::RateLimited;
        }
        // On average at most one message per interval; after a gap, one
        // message and then the rate again, not a burst to catch up.
        self.poses_next = if now - self.poses_next > interval {
            now + interval
        } else {
            self.poses_next + interval
        };
        PosesDecision::Publish
    }

    pub fn queued_events(&self) -> usize {
        self.events.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(event: &'static str, id: u32, frame: u64) -> TimedEvent {
        TimedEvent {
            event,
            id,
            t: frame as f64 / 30.0,
            frame,
        }
    }

    /// Everything owed, as `pending` hands it out.
    fn drain(s: &mut PublishState) -> Vec<Pending> {
        let mut v = Vec::new();
        while let Some(p) = s.pending() {
            s.sent(p);
            v.push(p);
        }
        v
    }

    #[test]
    fn connect_owes_status_discovery_and_count_in_order() {
        let mut s = PublishState::new(10.0, 0.0, 8, 2);
        assert_eq!(s.pending(), None, "nothing is owed while disconnected");
        s.on_connected();
        assert_eq!(
            drain(&mut s),
            [
                Pending::Online,
                Pending::Discovery(0),
                Pending::Discovery(1),
                Pending::Count(0)
            ]
        );
        assert_eq!(drain(&mut s), []);
        // A reconnect (the broker may have lost its retained messages) owes
        // all of it again, with the count as it is now.
        s.on_frame(1.0, 2, &[]);
        s.on_disconnected();
        s.on_connected();
        assert_eq!(drain(&mut s).last(), Some(&Pending::Count(2)));
        // Home Assistant coming back wants discovery and the count.
        s.on_ha_online();
        assert_eq!(
            drain(&mut s),
            [
                Pending::Discovery(0),
                Pending::Discovery(1),
                Pending::Count(2)
            ]
        );
    }

    #[test]
    fn count_is_published_on_change_after_holding() {
        let mut s = PublishState::new(10.0, 0.5, 8, 0);
        s.on_connected();
        drain(&mut s);
        // A one-frame flicker 1 -> 0 -> 1 is never shown.
        s.on_frame(0.0, 1, &[]);
        assert_eq!(s.pending(), None, "not held long enough yet");
        s.on_frame(0.6, 1, &[]);
        assert_eq!(drain(&mut s), [Pending::Count(1)]);
        s.on_frame(0.7, 0, &[]);
        s.on_frame(0.733, 1, &[]);
        s.on_frame(2.0, 1, &[]);
        assert_eq!(drain(&mut s), [], "a flicker is not a change");
        s.on_frame(2.1, 0, &[]);
        s.on_frame(2.7, 0, &[]);
        assert_eq!(drain(&mut s), [Pending::Count(0)]);
        // Changes while disconnected: only the latest is published.
        s.on_disconnected();
        s.on_frame(3.0, 3, &[]);
        s.on_frame(4.0, 3, &[]);
        s.on_frame(5.0, 2, &[]);
        s.on_frame(6.0, 2, &[]);
        s.on_connected();
        assert_eq!(drain(&mut s), [Pending::Online, Pending::Count(2)]);
    }

    #[test]
    fn events_wait_for_the_broker_in_a_bounded_queue() {
        let mut s = PublishState::new(10.0, 0.0, 3, 0);
        let evs: Vec<TimedEvent> = (0..5).map(|i| ev("entered", i, i as u64)).collect();
        s.on_frame(0.0, 0, &evs);
        assert_eq!((s.queued_events(), s.events_dropped), (3, 2));
        s.on_connected();
        let sent = drain(&mut s);
        let ids: Vec<u32> = sent
            .iter()
            .filter_map(|p| match p {
                Pending::Event(e) => Some(e.id),
                _ => None,
            })
            .collect();
        assert_eq!(ids, [2, 3, 4], "the newest events, oldest first");
        // An event the client could not take stays first in line.
        s.on_frame(1.0, 0, &[ev("left", 4, 30)]);
        assert_eq!(s.pending(), Some(Pending::Event(ev("left", 4, 30))));
        assert_eq!(s.pending(), Some(Pending::Event(ev("left", 4, 30))));
    }

    #[test]
    fn poses_rate_limit_in_wall_time() {
        let mut s = PublishState::new(10.0, 0.0, 3, 0);
        assert_eq!(s.poses(0.0), PosesDecision::Disconnected);
        s.on_connected();
        let sent = (0..30)
            .filter(|i| s.poses(*i as f64 / 30.0) == PosesDecision::Publish)
            .count();
        assert_eq!(sent, 10, "30 frames in 1 s at poses_max_hz = 10");
        // After a pause it does not burst.
        assert_eq!(s.poses(10.0), PosesDecision::Publish);
        assert_eq!(s.poses(10.01), PosesDecision::RateLimited);
        let mut off = PublishState::new(0.0, 0.0, 3, 0);
        off.on_connected();
        assert_eq!(off.poses(0.0), PosesDecision::RateLimited);
    }
}
