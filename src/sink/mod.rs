//! Outputs of the daemon. Each sink runs on its own thread behind its own
//! bounded queue (`pipeline::queue`), so a slow sink drops its oldest frames
//! and counts them instead of stalling capture, the worker or other sinks.
//! This module owns what every sink gets (`Output`: one frame's poses and
//! entered/left events, or a stats snapshot) and the `Sink` trait; `jsonl`
//! is the JSON-lines sink.

pub mod can;
pub mod jsonl;
pub mod mqtt;
pub mod uart;

use crate::formats::PoseFrame;
use crate::pipeline::stats::Snapshot;
use crate::track::Event;
use serde::Serialize;
use std::time::Instant;

/// An entered/left event as sinks publish it (interfaces.md, MQTT `events`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimedEvent {
    pub event: &'static str,
    pub id: u32,
    pub t: f64,
    pub frame: u64,
}

impl TimedEvent {
    pub fn new(e: &Event, t: f64, frame: u64) -> TimedEvent {
        let (event, id) = match *e {
            Event::Entered { id } => ("entered", id),
            Event::Left { id } => ("left", id),
        };
        TimedEvent {
            event,
            id,
            t,
            frame,
        }
    }
}

/// What the worker hands a sink: a processed frame or a stats snapshot.
#[derive(Debug, Clone)]
pub struct Output {
    pub kind: Kind,
    pub poses: PoseFrame,
    pub events: Vec<TimedEvent>,
    /// When capture finished reading the frame (for the latency).
    pub captured: Instant,
    pub stats: Option<Snapshot>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Poses,
    Stats,
}

impl Output {
    /// An empty entry with room for `max_persons` (no allocation when filled).
    pub fn with_capacity(max_persons: usize) -> Output {
        Output {
            kind: Kind::Poses,
            poses: PoseFrame {
                frame: 0,
                t: 0.0,
                count: 0,
                persons: Vec::with_capacity(max_persons),
            },
            events: Vec::with_capacity(2 * max_persons + 2),
            captured: Instant::now(),
            stats: None,
        }
    }
}

/// A sink's failure, one sentence naming the sink and what failed.
#[derive(Debug, Clone, thiserror::Error)]
#[error("sink {sink}: {message}")]
pub struct SinkError {
    pub sink: &'static str,
    pub message: String,
    /// The daemon cannot go on without this sink (e.g. its file is gone).
    pub fatal: bool,
}

/// What a sink did with one frame. Only `Sent` counts as written; the
/// others are counted apart in the stats, so nothing vanishes silently.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delivery {
    Sent,
    /// Left out by design: a configured rate (MQTT `poses_max_hz`) or what
    /// the link carries (UART baud, CAN bus budget).
    RateLimited,
    /// Could not go out now (peer disconnected, device absent, buffer
    /// full); the sink retries the link, not this frame.
    Undelivered,
}

pub trait Sink: Send {
    fn name(&self) -> &'static str;
    /// One processed frame (its poses and entered/left events).
    fn write(&mut self, out: &Output) -> Result<Delivery, SinkError>;
    /// A periodic stats snapshot; sinks that do not publish stats ignore it.
    fn stats(&mut self, _snap: &Snapshot) -> Result<(), SinkError> {
        Ok(())
    }
    /// Called once when the pipeline stops, after the queue is drained.
    fn finish(&mut self) -> Result<(), SinkError> {
        Ok(())
    }
}
