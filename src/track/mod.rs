//! Tracking: association of detections with tracks, track lifecycle, the
//! initialisation of new persons and their stature, foot contact
//! (stance), the face as a cue to facing, the facing as a cue to a mover's
//! radial velocity (heading), a mover's size as a cue to their depth
//! (sizing), and the per-frame tracker tying them to the fitter.

pub mod assign;
pub mod facing;
pub mod heading;
pub mod init;
pub mod lifecycle;
pub mod sizing;
pub mod stance;
pub mod stature;
pub mod tracker;

pub use lifecycle::Event;
pub use tracker::{Track, Tracker, TrackerStats};
