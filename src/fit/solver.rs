//! The fixed-iteration solvers of the fitting energy: Levenberg-Marquardt on
//! the Gauss-Newton normal equations (ours), and plain gradient descent on the
//! same energy (the paper's optimiser, kept as the baseline of the benches).
//!
//! Design: both run exactly `iterations` steps so frame time is bounded; an
//! LM step that raises the energy is rejected and the damping raised, so the
//! energy never increases. All state lives in `Workspace`, allocated once.

use super::energy::{Mat, Problem, Vector, Weights};
use crate::body::{Pose, NUM_DOFS};

/// Which optimiser a fit uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Solver {
    GaussNewton,
    Gradient,
}

/// Scratch state reused across fits: no allocation per frame.
#[derive(Debug, Clone)]
pub struct Workspace {
    pub pose: Pose,
    trial: Pose,
    h: Mat,
    g: Vector,
}

impl Default for Workspace {
    fn default() -> Self {
        Workspace {
            pose: Pose::default(),
            trial: Pose::default(),
            h: Mat::zeros(),
            g: Vector::zeros(),
        }
    }
}

/// Result of one fit.
#[derive(Debug, Clone, Copy)]
pub struct FitStats {
    pub energy_before: f64,
    pub energy_after: f64,
}

/// How a fit runs: a fixed number of iterations, and graduated
/// non-convexity: the kernel starts `anneal` times wider and narrows
/// geometrically to its width by half the iterations, so keypoints far from
/// the start pose still pull (a narrow Gaussian kernel gives them no
/// gradient) while the end result is the robust fit.
#[derive(Debug, Clone, Copy)]
pub struct Schedule {
    pub iterations: u32,
    pub anneal: f64,
}

impl Schedule {
    fn sigma_factor(&self, it: u32) -> f64 {
        let half = (self.iterations / 2).max(1);
        if self.anneal <= 1.0 || it >= half {
            1.0
        } else {
            self.anneal.powf(1.0 - it as f64 / half as f64)
        }
    }
}

/// Minimises `prob`'s energy from `q` in place; leaves the FK of the result in
/// `ws.pose`. Energies in the result are at the nominal kernel width.
pub fn fit(
    prob: &Problem,
    q: &mut [f64; NUM_DOFS],
    schedule: Schedule,
    solver: Solver,
    ws: &mut Workspace,
) -> FitStats {
    prob.skel.forward(q, &mut ws.pose);
    let e0 = prob.energy(q, &ws.pose);
    let mut lambda = 1e-3;
    let mut step = 0.02;
    let mut factor = f64::NAN;
    let mut e = e0;
    for it in 0..schedule.iterations {
        let f = schedule.sigma_factor(it);
        let p = Problem {
            w: Weights {
                sigma_px: prob.w.sigma_px * f,
                ..prob.w
            },
            ..*prob
        };
        if f != factor {
            e = p.energy(q, &ws.pose);
            factor = f;
        }
        e = match solver {
            Solver::GaussNewton => lm_step(&p, q, ws, e, &mut lambda),
            Solver::Gradient => gradient_step(&p, q, ws, e, &mut step),
        };
    }
    if factor != 1.0 {
        e = prob.energy(q, &ws.pose);
    }
    FitStats {
        energy_before: e0,
        energy_after: e,
    }
}

/// One Levenberg-Marquardt step; a step that raises the energy is rejected
/// and the damping raised. Returns the energy of the (new) `q`.
fn lm_step(
    prob: &Problem,
    q: &mut [f64; NUM_DOFS],
    ws: &mut Workspace,
    e: f64,
    lambda: &mut f64,
) -> f64 {
    prob.normal_equations(q, &ws.pose, &mut ws.h, &mut ws.g);
    let mut a = ws.h;
    for d in 0..NUM_DOFS {
        a[(d, d)] += *lambda * ws.h[(d, d)] + 1e-9;
    }
    let Some(chol) = a.cholesky() else {
        *lambda *= 10.0;
        return e;
    };
    let delta = chol.solve(&(-ws.g));
    let mut trial = *q;
    for d in 0..NUM_DOFS {
        trial[d] += delta[d];
    }
    try_step(prob, q, trial, ws, e, lambda, (1.0 / 3.0, 4.0), (1e-7, 1e7))
}

/// Accepts `trial` if it lowers the energy; scales `knob` by `on.0` on
/// success and `on.1` on failure, within `bounds`.
#[allow(clippy::too_many_arguments)]
fn try_step(
    prob: &Problem,
    q: &mut [f64; NUM_DOFS],
    trial: [f64; NUM_DOFS],
    ws: &mut Workspace,
    e: f64,
    knob: &mut f64,
    on: (f64, f64),
    bounds: (f64, f64),
) -> f64 {
    prob.skel.forward(&trial, &mut ws.trial);
    let et = prob.energy(&trial, &ws.trial);
    if et < e {
        *q = trial;
        std::mem::swap(&mut ws.pose, &mut ws.trial);
        *knob = (*knob * on.0).clamp(bounds.0, bounds.1);
        et
    } else {
        *knob = (*knob * on.1).clamp(bounds.0, bounds.1);
        e
    }
}

/// One step of plain gradient descent (the paper's optimiser), with a step
/// length adapted by success or failure (a fixed step diverges or stalls
/// across the range of depths and kernel widths). The step is in parameter
/// units along the normalised gradient; translations get a tenth of it.
fn gradient_step(
    prob: &Problem,
    q: &mut [f64; NUM_DOFS],
    ws: &mut Workspace,
    e: f64,
    step: &mut f64,
) -> f64 {
    prob.normal_equations(q, &ws.pose, &mut ws.h, &mut ws.g);
    let norm = ws.g.norm();
    if norm < 1e-15 {
        return e;
    }
    let mut trial = *q;
    for d in 0..NUM_DOFS {
        let s = if d < 3 { *step * 0.1 } else { *step };
        trial[d] -= s * ws.g[d] / norm;
    }
    try_step(prob, q, trial, ws, e, step, (1.2, 0.5), (1e-6, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::skeleton::dof;
    use crate::body::{BodyDims, Skeleton};
    use crate::camera::Camera;
    use crate::coco::NUM_KEYPOINTS;
    use crate::fit::energy::{Observation, Weights};
    use crate::fit::Posture;

    fn setup() -> (Skeleton, Camera, [f64; NUM_DOFS], Observation) {
        let skel = Skeleton::new(BodyDims::from_stature(1.8));
        let cam = Camera::pinhole(640, 480, 600.0, 600.0, 320.0, 240.0);
        let mut truth = [0.0; NUM_DOFS];
        truth[dof::TX] = 0.3;
        truth[dof::TZ] = 4.0;
        truth[dof::YAW] = 0.4;
        truth[dof::L_SHOULDER + 1] = -0.8;
        truth[dof::L_ELBOW] = -0.9;
        truth[dof::R_HIP] = -0.4;
        truth[dof::R_KNEE] = 0.7;
        let obs = Observation::perfect(&skel, &cam, &truth, 0.9);
        (skel, cam, truth, obs)
    }

    fn mean_error(skel: &Skeleton, a: &[f64; NUM_DOFS], b: &[f64; NUM_DOFS]) -> f64 {
        let (mut pa, mut pb) = (Pose::default(), Pose::default());
        skel.forward(a, &mut pa);
        skel.forward(b, &mut pb);
        (0..NUM_KEYPOINTS)
            .map(|k| skel.site(&pa, k).distance(skel.site(&pb, k)))
            .sum::<f64>()
            / NUM_KEYPOINTS as f64
    }

    /// A problem on `setup`'s data with a weak pose prior and no time terms.
    fn problem<'a>(
        skel: &'a Skeleton,
        cam: &'a Camera,
        obs: &'a Observation,
        q_pred: &'a [f64; NUM_DOFS],
    ) -> Problem<'a> {
        let w = Weights {
            sigma_px: 40.0,
            w_limits: 0.1,
            w_accel: 0.05,
            accel_depth: 1.0,
            accel_robust_rad: None,
            w_pose: 0.001,
            w_floor: 0.0,
            w_prior: 0.0,
            posture: Posture::Standing,
        };
        Problem {
            skel,
            cam,
            obs,
            q_pred,
            use_accel: false,
            w,
            floor: None,
        }
    }

    #[test]
    fn lm_recovers_a_perturbed_pose_and_never_raises_the_energy() {
        let (skel, cam, truth, obs) = setup();
        let prob = problem(&skel, &cam, &obs, &truth);
        let mut q = truth;
        q[dof::TX] += 0.1;
        q[dof::TZ] += 0.3;
        q[dof::L_ELBOW] += 0.4;
        q[dof::R_KNEE] -= 0.3;
        let before = mean_error(&skel, &q, &truth);
        let mut ws = Workspace::default();
        let st = fit(
            &prob,
            &mut q,
            Schedule {
                iterations: 15,
                anneal: 1.0,
            },
            Solver::GaussNewton,
            &mut ws,
        );
        let after = mean_error(&skel, &q, &truth);
        assert!(st.energy_after <= st.energy_before);
        assert!(
            before > 0.1 && after < 0.02,
            "mean 3D error {before} -> {after} m"
        );
    }

    #[test]
    fn gradient_descent_improves_but_lm_is_better_at_equal_iterations() {
        let (skel, cam, truth, obs) = setup();
        let prob = problem(&skel, &cam, &obs, &truth);
        let mut start = truth;
        start[dof::TX] += 0.05;
        start[dof::L_ELBOW] += 0.3;
        let mut ws = Workspace::default();
        let (mut qg, mut ql) = (start, start);
        let sg = fit(
            &prob,
            &mut qg,
            Schedule {
                iterations: 10,
                anneal: 1.0,
            },
            Solver::Gradient,
            &mut ws,
        );
        let sl = fit(
            &prob,
            &mut ql,
            Schedule {
                iterations: 10,
                anneal: 1.0,
            },
            Solver::GaussNewton,
            &mut ws,
        );
        assert!(sg.energy_after < sg.energy_before);
        assert!(sl.energy_after < sg.energy_after, "{sl:?} vs {sg:?}");
    }
}
