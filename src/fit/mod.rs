//! Fitting a skeleton to one person's 2D keypoints: the energy (paper eq. 1
//! and 5) and its fixed-iteration solvers; the learned pose prior, with the
//! offline inverse kinematics and mixture learning that make it.

pub mod energy;
pub mod ik;
pub mod learn;
pub mod posture;
pub mod prior;
pub mod solver;

pub use energy::{Ground, Observation, Problem, Weights};
pub use posture::{Posture, PostureMode};
pub use solver::{fit, FitStats, Schedule, Solver, Workspace};
