//! mocapd: multi-person monocular 3D motion capture from 2D keypoints, after
//! Elhayek et al., "Fully Automatic Multi-person Human Motion Capture for VR
//! Applications". The library holds everything; `src/main.rs` is a thin CLI.

// Numeric code here indexes several parallel fixed-size arrays (per DOF, per
// keypoint) by one index; iterator zips of three or four arrays read worse.
#![allow(clippy::needless_range_loop)]

pub mod bench;
pub mod body;
pub mod camera;
pub mod coco;
pub mod config;
pub mod detect;
pub mod error;
pub mod fit;
pub mod formats;
pub mod logging;
pub mod offline;
pub mod pipeline;
pub mod render;
pub mod sim;
pub mod sink;
pub mod source;
pub mod stage;
pub mod track;
