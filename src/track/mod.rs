//! Tracking: association of detections with tracks, and track lifecycle.

pub mod assign;
pub mod lifecycle;
