//! The 2D detector: MoveNet MultiPose through ONNX Runtime. Pre-processing
//! (letterbox), output decoding, and the session.

pub mod decode;
pub mod letterbox;
