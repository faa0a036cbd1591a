//! The offline commands: `mocapd fit` (tracking and 3D fitting of a
//! detections stream into a poses stream) and `mocapd detect` (frames from a
//! file source through the 2D detector into a detections stream), frame by
//! frame with bounded memory (interfaces.md).

use crate::config::Config;
use crate::config::DetectorConfig;
use crate::detect::{Detector, Timing};
use crate::error::Error;
use crate::formats::{DetectionFrame, DetectionReader, ImageSize};
use crate::source::{self, Frame};
use crate::stage::Stage;
use crate::track::TrackerStats;
use std::io::{BufRead, Write};

/// What a run did, for the log.
#[derive(Debug, Clone, Default)]
pub struct FitSummary {
    pub frames: u64,
    pub tracks: u32,
    pub max_count: usize,
    pub stats: TrackerStats,
    /// Why nobody was counted although detections were seen.
    pub nobody_counted: Option<String>,
}

/// Writes one JSON object per line through a reused buffer; `what` names
/// the stream in errors.
pub struct JsonLines<W: Write> {
    out: W,
    line: Vec<u8>,
    what: &'static str,
}

impl<W: Write> JsonLines<W> {
    pub fn new(out: W, what: &'static str) -> Self {
        JsonLines {
            out,
            line: Vec::with_capacity(8192),
            what,
        }
    }

    pub fn write<T: serde::Serialize>(&mut self, value: &T) -> Result<(), Error> {
        self.line.clear();
        serde_json::to_writer(&mut self.line, value)
            .map_err(|e| Error::io(format!("encoding {}", self.what), e.into()))?;
        self.line.push(b'\n');
        self.out
            .write_all(&self.line)
            .map_err(|e| Error::io(format!("writing {}", self.what), e))
    }

    pub fn flush(&mut self) -> Result<(), Error> {
        self.out
            .flush()
            .map_err(|e| Error::io(format!("writing {}", self.what), e))
    }

    pub fn finish(mut self) -> Result<(), Error> {
        self.out
            .flush()
            .map_err(|e| Error::io(format!("writing {}", self.what), e))
    }
}

/// Reads detections from `input`, writes one poses line per frame to `out`.
pub fn run_fit<R: BufRead, W: Write>(
    cfg: &Config,
    input: R,
    input_name: &str,
    out: W,
) -> Result<FitSummary, Error> {
    let size = ImageSize {
        width: cfg.camera.width,
        height: cfg.camera.height,
    };
    let mut reader = DetectionReader::new(input, input_name, Some(size));
    let mut stage = Stage::new(cfg);
    let mut summary = FitSummary::default();
    let mut out = JsonLines::new(out, "poses");
    while let Some(frame) = reader.next_frame()? {
        let poses = stage.process(frame.frame, frame.t, &frame.persons);
        summary.frames += 1;
        summary.max_count = summary.max_count.max(poses.count);
        out.write(poses)?;
    }
    out.finish()?;
    summary.tracks = stage.tracker().ids_allocated();
    summary.stats = stage.tracker().stats;
    summary.nobody_counted = stage.nobody_counted_reason();
    Ok(summary)
}

/// What a detect run did.
#[derive(Debug, Clone, Default)]
pub struct DetectSummary {
    pub frames: u64,
    pub persons: u64,
    /// Per-frame stage timings.
    pub timings: Vec<Timing>,
}

/// Runs the detector over every frame of `uri`, one detections line per frame.
pub fn run_detect<W: Write>(
    cfg: &DetectorConfig,
    uri: &str,
    fps: f64,
    out: W,
) -> Result<DetectSummary, Error> {
    let mut src = source::open(uri, fps)?;
    let mut det = Detector::new(cfg)?;
    let mut frame = Frame::default();
    let mut summary = DetectSummary::default();
    let mut out = JsonLines::new(out, "detections");
    let mut persons = Vec::new();
    while src.next_frame(&mut frame)? {
        persons.clear();
        let timing = det.detect(&frame, &mut persons)?;
        summary.timings.push(timing);
        summary.frames += 1;
        summary.persons += persons.len() as u64;
        let record = DetectionFrame {
            frame: frame.index,
            t: frame.t,
            image: ImageSize {
                width: frame.width,
                height: frame.height,
            },
            persons: std::mem::take(&mut persons),
        };
        out.write(&record)?;
        persons = record.persons;
    }
    out.finish()?;
    Ok(summary)
}
