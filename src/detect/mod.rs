//! The 2D detector: MoveNet MultiPose through ONNX Runtime. Pre-processing
//! (letterbox), output decoding, the model manifest, the session, and
//! tiled inference for crowds and far people.

pub mod decode;
pub mod letterbox;
pub mod manifest;
pub mod session;
pub mod tiles;

pub use session::{DetectError, Detector, Timing};

use crate::formats::DetPerson;
use crate::source::Frame;

/// What the daemon's worker needs of a detector: the real one, or a
/// scripted one in tests of the pipeline.
pub trait PersonDetector: Send {
    /// Appends the persons found in `frame` to `out`, in frame pixels.
    fn detect(&mut self, frame: &Frame, out: &mut Vec<DetPerson>) -> Result<Timing, DetectError>;
}

impl PersonDetector for Detector {
    fn detect(&mut self, frame: &Frame, out: &mut Vec<DetPerson>) -> Result<Timing, DetectError> {
        Detector::detect(self, frame, out)
    }
}
