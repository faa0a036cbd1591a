//! Fitting a skeleton to one person's 2D keypoints: the energy (paper eq. 1
//! and 5) and its fixed-iteration solvers.

pub mod energy;
pub mod solver;

pub use energy::{Ground, Observation, Problem, Weights};
pub use solver::{fit, FitStats, Schedule, Solver, Workspace};
