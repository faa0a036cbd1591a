//! The latest-frame slot between the capture thread and the worker: one
//! frame buffer deep. Capture swaps its freshly filled buffer in; the worker
//! swaps its used buffer for the newest frame. With `Overwrite` (cameras,
//! realtime file playback) an unconsumed frame is replaced and counted as
//! dropped, so the worker always works on the newest frame; with `Wait`
//! (`pace = "fast"` files) capture waits for the worker, dropping nothing.
//!
//! Design: buffers are exchanged with `mem::swap`, so the three frames
//! (capture's, the slot's, the worker's) are allocated once and reused;
//! nothing is allocated per frame.

use crate::source::Frame;
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Policy {
    Overwrite,
    Wait,
}

/// A frame and the instant it entered the slot (capture-to-publish latency
/// starts there).
#[derive(Debug, Clone)]
pub struct Captured {
    pub frame: Frame,
    pub at: Instant,
}

impl Default for Captured {
    fn default() -> Self {
        Captured {
            frame: Frame::default(),
            at: Instant::now(),
        }
    }
}

struct State {
    buf: Captured,
    full: bool,
    /// No more frames will be put (end of stream, error or stop).
    closed: bool,
}

pub struct Slot {
    state: Mutex<State>,
    cv: Condvar,
    policy: Policy,
}

/// What `take` found.
#[derive(Debug, PartialEq, Eq)]
pub enum Take {
    Frame,
    /// Nothing within the timeout; try again.
    Empty,
    /// Closed and drained.
    Closed,
}

impl Slot {
    pub fn new(policy: Policy) -> Slot {
        Slot {
            state: Mutex::new(State {
                buf: Captured::default(),
                full: false,
                closed: false,
            }),
            cv: Condvar::new(),
            policy,
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Offers `frame` (swapped in; `frame` gets the slot's old buffer back).
    /// Returns true if an unconsumed frame was replaced (dropped). With
    /// `Wait` it blocks until the slot is free or closed; false if closed.
    pub fn put(&self, frame: &mut Captured) -> Result<bool, Closed> {
        let mut s = self.lock();
        if self.policy == Policy::Wait {
            while s.full && !s.closed {
                s = self.cv.wait(s).unwrap_or_else(|e| e.into_inner());
            }
        }
        if s.closed {
            return Err(Closed);
        }
        // Latency counts from here: with `Wait`, not the wait for the slot.
        frame.at = Instant::now();
        let dropped = s.full;
        std::mem::swap(&mut s.buf, frame);
        s.full = true;
        drop(s);
        self.cv.notify_all();
        Ok(dropped)
    }

    /// Swaps the newest frame into `frame` (its old buffer goes back to the
    /// slot), waiting at most `timeout`.
    pub fn take(&self, frame: &mut Captured, timeout: Duration) -> Take {
        let mut s = self.lock();
        let deadline = Instant::now() + timeout;
        while !s.full && !s.closed {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Take::Empty;
            }
            s = self
                .cv
                .wait_timeout(s, left)
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
        if !s.full {
            return Take::Closed;
        }
        std::mem::swap(&mut s.buf, frame);
        s.full = false;
        drop(s);
        self.cv.notify_all();
        Take::Frame
    }

    /// No more frames: wakes both sides. A frame still in the slot can be taken.
    pub fn close(&self) {
        self.lock().closed = true;
        self.cv.notify_all();
    }

    /// Empties the slot; true if it held a frame (never taken: a drop).
    pub fn discard(&self) -> bool {
        std::mem::replace(&mut self.lock().full, false)
    }

    pub fn is_closed(&self) -> bool {
        self.lock().closed
    }
}

/// The slot was closed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Closed;

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(i: u64) -> Captured {
        Captured {
            frame: Frame {
                index: i,
                ..Frame::default()
            },
            at: Instant::now(),
        }
    }

    #[test]
    fn overwrite_keeps_the_newest_and_counts_the_dropped() {
        let slot = Slot::new(Policy::Overwrite);
        let mut dropped = 0;
        for i in 0..5 {
            dropped += usize::from(slot.put(&mut frame(i)).unwrap());
        }
        assert_eq!(dropped, 4);
        let mut got = frame(99);
        assert_eq!(slot.take(&mut got, Duration::ZERO), Take::Frame);
        assert_eq!(got.frame.index, 4, "the newest frame");
        assert_eq!(slot.take(&mut got, Duration::ZERO), Take::Empty);
        slot.close();
        assert_eq!(slot.take(&mut got, Duration::ZERO), Take::Closed);
        assert_eq!(slot.put(&mut frame(5)), Err(Closed));
    }

    #[test]
    fn wait_drops_nothing_and_buffers_circulate() {
        let slot = std::sync::Arc::new(Slot::new(Policy::Wait));
        let s2 = slot.clone();
        let producer = std::thread::spawn(move || {
            let mut buf = frame(0);
            buf.frame.rgb = vec![0; 12];
            for i in 0..200 {
                buf.frame.index = i;
                assert!(!s2.put(&mut buf).unwrap(), "Wait never drops");
            }
            s2.close();
        });
        let mut got = frame(0);
        let mut seen = Vec::new();
        loop {
            match slot.take(&mut got, Duration::from_secs(5)) {
                Take::Frame => seen.push(got.frame.index),
                Take::Empty => panic!("producer stalled"),
                Take::Closed => break,
            }
        }
        producer.join().unwrap();
        assert_eq!(seen, (0..200).collect::<Vec<_>>());
    }
}
