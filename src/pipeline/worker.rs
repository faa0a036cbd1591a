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
            persons: Vec::with_capacity(crate::detect::decode::MAX_PERSONS),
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
        self.detector.detect(f, &mut self.persons)?;
        let t1 = Instant::now();
        self.stage.process(f.index, f.t, &self.persons);
        let t2 = Instant::now();
        let (poses, events) = (self.stage.poses(), self.stage.events());
        for (i, q) in self.queues.iter().enumerate() {
            let dropped = q.push(|o| {
                o.kind = Kind::Poses;
                o.poses.copy_from(poses);
                o.events.clear();
                o.events
                    .extend(events.iter().map(|e| TimedEvent::new(e, f.t, f.index)));
                o.captured = c.at;
                o.stats = None;
            });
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

    /// Hands every sink a stats snapshot.
    pub fn publish_stats(&self, snap: &Snapshot) {
        for (i, q) in self.queues.iter().enumerate() {
            let dropped = q.push(|o| {
                o.kind = Kind::Stats;
                o.stats = Some(snap.clone());
                o.captured = Instant::now();
            });
            if dropped {
                self.stats.sink(i).dropped.fetch_add(1, Ordering::Relaxed);
            }
        }
    }
}
