//! The human body model: anthropometric dimensions from stature and the
//! kinematic skeleton with forward kinematics.

pub mod anthropometry;
pub mod skeleton;

pub use anthropometry::BodyDims;
pub use skeleton::{Pose, Skeleton, NUM_DOFS};
