//! Inverse kinematics in 3D: the parameters of a skeleton whose COCO-17
//! sites best match given 3D keypoints. Offline use only: it turns motion
//! capture into joint angles for the learned pose prior (`prior`), and
//! says how close our joint model can come to a real pose at all.
//!
//! Design: Levenberg-Marquardt on the sites' squared 3D distances, with the
//! joint limits as a penalty and a weak pull of every rotation towards
//! zero. The pull decides what the keypoints leave open (a straight arm's
//! twist; the pelvis's pitch against the spine's flexion, which move the
//! shoulders alike), and it is firmest where the fitting energy's
//! hand-made prior is: the pelvis's lean, then the trunk, then the limbs,
//! so angles learned from it are the ones the fit would choose.

use super::energy::{violation, Mat, Vector};
use crate::body::skeleton::dof;
use crate::body::{BodyDims, Pose, Skeleton, NUM_DOFS};
use crate::coco::NUM_KEYPOINTS;
use glam::{DMat3, DVec3};

/// Penalty per radian outside a joint limit, in metres of site error.
const LIMIT: f64 = 3.0;

/// Pull towards zero per radian, in metres of site error.
fn pull(d: usize) -> f64 {
    use dof::*;
    match d {
        _ if d <= TZ => 0.0,
        YAW => 0.0,
        PITCH | ROLL => 0.05,
        _ if (SPINE..NECK + 3).contains(&d) => 0.03,
        _ => 0.01,
    }
}

/// A skeleton of `dims` posed in motion capture's frame: y up, where the
/// body's rest frame is y down.
pub fn mocap_skeleton(dims: BodyDims) -> Skeleton {
    let mut skel = Skeleton::new(dims);
    skel.base = DMat3::from_rotation_x(std::f64::consts::PI);
    skel
}

/// The result of one solve.
#[derive(Debug, Clone, Copy)]
pub struct Fit {
    /// Root mean square of the sites' 3D distances to the targets, metres.
    pub rms: f64,
}

/// A starting guess for `target`: the root at the mid-hip, the heading from
/// the hip line, every joint at zero. `skel.base` must map the body's rest
/// frame into the targets' frame.
pub fn initial(skel: &Skeleton, target: &[DVec3; NUM_KEYPOINTS]) -> [f64; NUM_DOFS] {
    use crate::coco::{LEFT_HIP, RIGHT_HIP};
    let mut q = [0.0; NUM_DOFS];
    let hip = (target[LEFT_HIP] + target[RIGHT_HIP]) / 2.0;
    (q[dof::TX], q[dof::TY], q[dof::TZ]) = (hip.x, hip.y, hip.z);
    let across = target[LEFT_HIP] - target[RIGHT_HIP];
    let mut pose = Pose::default();
    let mut lean = |yaw: f64| {
        q[dof::YAW] = yaw;
        skel.forward(&q, &mut pose);
        (skel.site(&pose, LEFT_HIP) - skel.site(&pose, RIGHT_HIP)).dot(across)
    };
    let (mut best, mut most) = (0.0, f64::NEG_INFINITY);
    for i in 0..72 {
        let yaw = i as f64 * std::f64::consts::TAU / 72.0;
        let l = lean(yaw);
        if l > most {
            (best, most) = (yaw, l);
        }
    }
    q[dof::YAW] = best;
    q
}

/// Fits `q` (the start, then the result) to `target` in `iterations` LM
/// steps.
pub fn solve(
    skel: &Skeleton,
    target: &[DVec3; NUM_KEYPOINTS],
    q: &mut [f64; NUM_DOFS],
    iterations: u32,
) -> Fit {
    let mut pose = Pose::default();
    skel.forward(q, &mut pose);
    let mut e = cost(skel, target, q, &pose);
    let mut lambda = 1e-3;
    let (mut h, mut g) = (Mat::zeros(), Vector::zeros());
    for _ in 0..iterations {
        normal_equations(skel, target, q, &pose, &mut h, &mut g);
        let mut a = h;
        for d in 0..NUM_DOFS {
            a[(d, d)] += lambda * h[(d, d)] + 1e-12;
        }
        let Some(chol) = a.cholesky() else {
            lambda *= 10.0;
            continue;
        };
        let step = chol.solve(&(-g));
        let mut trial = *q;
        for d in 0..NUM_DOFS {
            trial[d] += step[d];
        }
        let mut tp = Pose::default();
        skel.forward(&trial, &mut tp);
        let et = cost(skel, target, &trial, &tp);
        if et < e {
            (*q, pose, e) = (trial, tp, et);
            lambda = (lambda / 3.0).max(1e-9);
        } else {
            lambda = (lambda * 4.0).min(1e9);
        }
    }
    let sq: f64 = (0..NUM_KEYPOINTS)
        .map(|k| skel.site(&pose, k).distance_squared(target[k]))
        .sum();
    Fit {
        rms: (sq / NUM_KEYPOINTS as f64).sqrt(),
    }
}

fn cost(skel: &Skeleton, target: &[DVec3; NUM_KEYPOINTS], q: &[f64; NUM_DOFS], pose: &Pose) -> f64 {
    let fit: f64 = (0..NUM_KEYPOINTS)
        .map(|k| skel.site(pose, k).distance_squared(target[k]))
        .sum();
    let prior: f64 = (0..NUM_DOFS)
        .map(|d| (pull(d) * q[d]).powi(2) + (LIMIT * violation(d, q[d])).powi(2))
        .sum();
    fit + prior
}

fn normal_equations(
    skel: &Skeleton,
    target: &[DVec3; NUM_KEYPOINTS],
    q: &[f64; NUM_DOFS],
    pose: &Pose,
    h: &mut Mat,
    g: &mut Vector,
) {
    h.fill(0.0);
    g.fill(0.0);
    let mut j = [DVec3::ZERO; NUM_DOFS];
    for (k, t) in target.iter().enumerate() {
        let r = skel.site(pose, k) - *t;
        for (d, jd) in j.iter_mut().enumerate() {
            *jd = skel.site_derivative(pose, k, d);
        }
        for a in 0..NUM_DOFS {
            if j[a] == DVec3::ZERO {
                continue;
            }
            g[a] += j[a].dot(r);
            for b in 0..NUM_DOFS {
                h[(a, b)] += j[a].dot(j[b]);
            }
        }
    }
    for d in 0..NUM_DOFS {
        let p = pull(d);
        let x = violation(d, q[d]);
        let l = if x != 0.0 { LIMIT * LIMIT } else { 0.0 };
        h[(d, d)] += p * p + l;
        g[d] += p * p * q[d] + l * x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_pose_from_its_own_sites() {
        // Targets y up, as motion capture has them.
        let skel = mocap_skeleton(BodyDims::from_stature(1.7));
        let mut truth = [0.0; NUM_DOFS];
        (truth[dof::TX], truth[dof::TY], truth[dof::TZ]) = (0.4, 0.95, -1.2);
        truth[dof::YAW] = 2.3;
        truth[dof::SPINE] = 0.3;
        truth[dof::L_SHOULDER] = -1.0;
        truth[dof::L_ELBOW] = -1.2;
        truth[dof::R_SHOULDER + 1] = 0.8;
        truth[dof::R_ELBOW] = -0.6;
        truth[dof::L_HIP] = -0.7;
        truth[dof::L_KNEE] = 1.1;
        truth[dof::R_KNEE] = 0.3;
        let target = skel.sites(&truth);
        let mut q = initial(&skel, &target);
        let start = solve(&skel, &target, &mut q.clone(), 0).rms;
        let fit = solve(&skel, &target, &mut q, 60);
        assert!(start > 0.1, "the start is far: {start} m");
        assert!(fit.rms < 0.005, "rms {} m", fit.rms);
        // Limbs' own angles are exact; the pelvis's pitch and the hips and
        // spine may trade a little (the pull decides).
        for d in [dof::L_ELBOW, dof::L_KNEE, dof::R_KNEE, dof::R_SHOULDER + 1] {
            assert!(
                (q[d] - truth[d]).abs() < 0.05,
                "dof {d}: {} vs {}",
                q[d],
                truth[d]
            );
        }
    }

    #[test]
    fn gradient_matches_finite_differences_of_the_cost() {
        let skel = Skeleton::new(BodyDims::from_stature(1.8));
        let mut q = [0.0; NUM_DOFS];
        for (i, v) in q.iter_mut().enumerate() {
            *v = ((i * 11 % 7) as f64 - 3.0) * 0.3;
        }
        let target: [DVec3; NUM_KEYPOINTS] =
            std::array::from_fn(|k| DVec3::new(k as f64 * 0.05, -(k as f64) * 0.1, 0.2));
        let mut pose = Pose::default();
        skel.forward(&q, &mut pose);
        let (mut h, mut g) = (Mat::zeros(), Vector::zeros());
        normal_equations(&skel, &target, &q, &pose, &mut h, &mut g);
        for d in 0..NUM_DOFS {
            let at = |dx: f64| {
                let mut x = q;
                x[d] += dx;
                let mut p = Pose::default();
                skel.forward(&x, &mut p);
                cost(&skel, &target, &x, &p)
            };
            let fd = (at(1e-6) - at(-1e-6)) / 2e-6 / 2.0;
            assert!(
                (fd - g[d]).abs() < 1e-5 * (1.0 + fd.abs()),
                "dof {d}: {fd} vs {}",
                g[d]
            );
        }
    }
}
