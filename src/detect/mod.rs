//! The 2D detector: MoveNet MultiPose through ONNX Runtime. Pre-processing
//! (letterbox), output decoding, the model manifest, and the session.

pub mod decode;
pub mod letterbox;
pub mod manifest;
pub mod session;

pub use session::{DetectError, Detector, Timing};
