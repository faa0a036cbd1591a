//! The worker: takes the newest frame, runs detect -> track -> fit (the
//! shared `Stage`), and hands each sink's queue the poses and events. One
//! `process` call is one frame; the alloc test drives it directly with a
//! scripted detector to show the loop allocates nothing per frame.

use super::queue::DropQueue;
use super::slot::Captured;
use super::stats::{Snapshot, Stats};
use crate::detect::PersonDetector;
use crate::error::Error;
use crate::formats::DetPerson;
use crate::sink::{Kind, Output, TimedEvent};
use crate::stage::Stage;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Instant;

pub struct Worker {
    pub detector: Box<dyn PersonDetector>,
    pub stage: Stage,
    pub queues: Vec<Arc<DropQueue<Output>>>,
    pub stats: Arc<Stats>,
    /// The `[camera]` size every frame must have.
    pub camera: (u32, u32),
    persons: Vec<DetPerson>,
    /// The tracker's refused births so far (births_refused_full).
    refused: u64,
}

impl Worker {
    pub fn new(
        detector: Box<dyn PersonDetector>,
        stage: Stage,
        queues: Vec<Arc<DropQueue<Output>>>,
        stats: Arc<Stats>,
        camera: (u32, u32),
    ) -> Worker {
        Worker {
            detector,
            stage,
            queues,
            stats,
            camera,
            // Six a pass, and a frame has at most 17 passes (the full frame
            // and up to 16 tiles).
            persons: Vec::with_capacity(crate::detect::decode::MAX_PERSONS * 17),
            refused: 0,
        }
    }

    /// One frame through detection, tracking and fitting, out to the sinks.
    pub fn process(&mut self, c: &Captured) -> Result<(), Error> {
        let f = &c.frame;
        if (f.width, f.height) != self.camera {
            return Err(Error::Config(crate::config::ConfigError::Invalid {
                path: "[camera]".into(),
                problems: vec![format!(
                    "the source's frames are {}x{} but camera.width x camera.height is {}x{}: \
                     set them (and the intrinsics) to the source's size",
                    f.width, f.height, self.camera.0, self.camera.1
                )],
            }));
        }
        self.persons.clear();
        let t0 = Instant::now();
        let timing = self.detector.detect(f, &mut self.persons)?;
        let t1 = Instant::now();
        self.stage.process(f.index, f.t, &self.persons);
        let t2 = Instant::now();
        self.crowd(&timing, f.index);
        let (poses, events) = (self.stage.poses(), self.stage.events());
        for (i, q) in self.queues.iter().enumerate() {
            // Entries come with no events (the sink clears them before it
            // recycles one); a dropped frame's events move on to the next
            // queued frame, so an entered/left is never lost with its frame.
            let dropped = q.push_carrying(
                |o| {
                    o.kind = Kind::Poses;
                    o.poses.copy_from(poses);
                    o.events
                        .extend(events.iter().map(|e| TimedEvent::new(e, f.t, f.index)));
                    o.captured = c.at;
                    o.stats = None;
                },
                carry_events,
            );
            if dropped {
                self.stats.sink(i).dropped.fetch_add(1, Ordering::Relaxed);
            }
        }
        for e in events {
            let e = TimedEvent::new(e, f.t, f.index);
            tracing::info!(id = e.id, t = e.t, frame = e.frame, "person {}", e.event);
        }
        self.stats
            .processed(t1 - t0, t2 - t1, poses.persons.iter().map(|p| p.id));
        Ok(())
    }

    /// Counts tiles, saturated passes and persons beyond the tracker's
    /// capacity, and says so in the log the first time each happens.
    fn crowd(&mut self, timing: &crate::detect::Timing, frame: u64) {
        let s = &self.stats;
        s.inferences
            .fetch_add(u64::from(timing.passes.max(1)), Ordering::Relaxed);
        if timing.tiled.is_some() {
            s.tiled_frames.fetch_add(1, Ordering::Relaxed);
        }
        if timing.saturated && s.detector_saturated.fetch_add(1, Ordering::Relaxed) == 0 {
            tracing::warn!(
                frame,
                "detector saturated: a pass found the model's maximum of {} persons, so people \
                 may be missing from the count (detector.tiles = \"auto\" or \"always\" with a \
                 larger detector.max_inferences looks closer); counted in the stats as \
                 detector_saturated",
                crate::detect::decode::MAX_PERSONS
            );
        }
        let refused = self.stage.tracker().stats.births_refused_full;
        let full = refused > self.refused;
        self.refused = refused;
        if full && s.over_max_persons.fetch_add(1, Ordering::Relaxed) == 0 {
            tracing::warn!(
                frame,
                "more people in view than tracking.max_persons: new persons are not tracked \
                 while it is full; counted in the stats as over_max_persons"
            );
        }
    }

    /// Hands every sink with room in its queue a stats snapshot.
    pub fn publish_stats(&self, snap: &Snapshot) {
        for q in &self.queues {
            // A sink that is behind skips this snapshot; the next has the
            // running totals.
            q.try_push(|o| {
                o.kind = Kind::Stats;
                o.stats = Some(snap.clone());
                o.captured = Instant::now();
            });
        }
    }
}

/// Moves a dropped frame's events to the front of the next queued frame
/// (stats entries carry none); with no frame queued they stay in the
/// dropped entry, which `fill` appends the new frame's events to.
fn carry_events(old: &mut Output, rest: std::collections::vec_deque::IterMut<'_, Output>) {
    if old.events.is_empty() {
        return;
    }
    if let Some(next) = rest.into_iter().find(|o| o.kind == Kind::Poses) {
        next.events.splice(0..0, old.events.drain(..));
    }
}
