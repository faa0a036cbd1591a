//! The kinematic tree: nodes, degrees of freedom, joint limits, COCO-17 sites,
//! and forward kinematics with the analytic site Jacobian.
//!
//! Design: every DOF is its own node (a ball joint is three consecutive
//! rotational nodes with zero offset), so forward kinematics is one loop over
//! a flat array in topological order and the Jacobian of a site with respect
//! to a rotational DOF is `axis x (site - pivot)`, with the axis and pivot in
//! the camera frame. Everything is fixed-size: no allocation anywhere here.
//!
//! Body frame at rest (all angles zero, base rotation identity): the person
//! faces the camera (-z), their left side at +x, feet towards +y.

use super::anthropometry::BodyDims;
use crate::coco;
use glam::{DMat3, DVec3};

pub const NUM_DOFS: usize = 28;
pub const NUM_NODES: usize = NUM_DOFS + 9;

/// What a node does to the chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NodeKind {
    /// Root translation along a camera-frame axis (DOF index).
    Translate(usize),
    /// Rotation about a local axis (DOF index).
    Rotate(usize),
    /// A site fixed to its parent.
    Fixed,
}

#[derive(Debug, Clone, Copy)]
pub struct Node {
    pub parent: Option<usize>,
    /// Offset from the parent's origin, in the parent's frame.
    pub offset: DVec3,
    pub axis: DVec3,
    pub kind: NodeKind,
}

/// Named DOF indices (the order of the parameter vector).
pub mod dof {
    pub const TX: usize = 0;
    pub const TY: usize = 1;
    pub const TZ: usize = 2;
    pub const YAW: usize = 3;
    pub const PITCH: usize = 4;
    pub const ROLL: usize = 5;
    pub const SPINE: usize = 6; // x flex, z bend, y twist
    pub const NECK: usize = 9;
    pub const L_SHOULDER: usize = 12; // x flex, z abduction, y twist
    pub const L_ELBOW: usize = 15;
    pub const R_SHOULDER: usize = 16;
    pub const R_ELBOW: usize = 19;
    pub const L_HIP: usize = 20;
    pub const L_KNEE: usize = 23;
    pub const R_HIP: usize = 24;
    pub const R_KNEE: usize = 27;
}

/// Lower and upper limit of every DOF (radians; translations unlimited).
/// Signs follow the rest frame: +x rotation swings a hanging limb backwards.
pub const LIMITS: [(f64, f64); NUM_DOFS] = {
    const FREE: (f64, f64) = (-1e9, 1e9);
    [
        FREE,
        FREE,
        FREE,
        FREE,        // yaw: any heading
        (-0.6, 0.6), // pelvis pitch (lean)
        (-0.5, 0.5), // pelvis roll
        (-0.4, 1.2), // spine flex (+ = forward)
        (-0.5, 0.5), // spine side bend
        (-0.7, 0.7), // spine twist
        (-0.8, 0.9), // neck flex
        (-0.6, 0.6), // neck side bend
        (-1.3, 1.3), // neck turn
        (-3.1, 1.0), // left shoulder flex (- = forward)
        (-2.9, 0.4), // left shoulder abduction (- = outwards)
        (-1.5, 1.5), // left shoulder twist
        (-2.6, 0.0), // left elbow (- = flexed)
        (-3.1, 1.0), // right shoulder flex
        (-0.4, 2.9), // right shoulder abduction (+ = outwards)
        (-1.5, 1.5), // right shoulder twist
        (-2.6, 0.0), // right elbow
        (-2.2, 0.6), // left hip flex (- = forward)
        (-0.9, 0.4), // left hip abduction (- = outwards)
        (-0.8, 0.8), // left hip twist
        (0.0, 2.6),  // left knee (+ = flexed)
        (-2.2, 0.6), // right hip flex
        (-0.4, 0.9), // right hip abduction (+ = outwards)
        (-0.8, 0.8), // right hip twist
        (0.0, 2.6),  // right knee
    ]
};

/// A person-specific skeleton: the tree built from body dimensions.
#[derive(Debug, Clone)]
pub struct Skeleton {
    pub dims: BodyDims,
    pub nodes: [Node; NUM_NODES],
    /// Node carrying each COCO-17 keypoint.
    pub site_node: [usize; coco::NUM_KEYPOINTS],
    /// Bit d set when DOF d moves node n.
    pub dof_mask: [u32; NUM_NODES],
    /// Rotation from the body's rest frame to the camera frame at zero angles
    /// (aligns the body's vertical with the floor's up when one is known).
    pub base: DMat3,
}

/// World-frame result of forward kinematics.
#[derive(Debug, Clone, Copy)]
pub struct Pose {
    pub pos: [DVec3; NUM_NODES],
    pub rot: [DMat3; NUM_NODES],
    /// Camera-frame axis of each DOF.
    pub axis: [DVec3; NUM_DOFS],
    /// Camera-frame pivot of each rotational DOF.
    pub pivot: [DVec3; NUM_DOFS],
}

impl Default for Pose {
    fn default() -> Self {
        Pose {
            pos: [DVec3::ZERO; NUM_NODES],
            rot: [DMat3::IDENTITY; NUM_NODES],
            axis: [DVec3::ZERO; NUM_DOFS],
            pivot: [DVec3::ZERO; NUM_DOFS],
        }
    }
}

struct Builder {
    nodes: [Node; NUM_NODES],
    n: usize,
}

impl Builder {
    fn push(&mut self, parent: Option<usize>, offset: DVec3, axis: DVec3, kind: NodeKind) -> usize {
        self.nodes[self.n] = Node {
            parent,
            offset,
            axis,
            kind,
        };
        self.n += 1;
        self.n - 1
    }
    /// Three rotational nodes x, z, y at `offset` from `parent`; returns the last.
    fn ball(&mut self, parent: usize, offset: DVec3, first_dof: usize) -> (usize, usize) {
        let a = self.push(Some(parent), offset, DVec3::X, NodeKind::Rotate(first_dof));
        let b = self.push(
            Some(a),
            DVec3::ZERO,
            DVec3::Z,
            NodeKind::Rotate(first_dof + 1),
        );
        let c = self.push(
            Some(b),
            DVec3::ZERO,
            DVec3::Y,
            NodeKind::Rotate(first_dof + 2),
        );
        (a, c)
    }
    fn fixed(&mut self, parent: usize, offset: DVec3) -> usize {
        self.push(Some(parent), offset, DVec3::ZERO, NodeKind::Fixed)
    }
}

impl Skeleton {
    pub fn new(dims: BodyDims) -> Skeleton {
        let empty = Node {
            parent: None,
            offset: DVec3::ZERO,
            axis: DVec3::ZERO,
            kind: NodeKind::Fixed,
        };
        let mut b = Builder {
            nodes: [empty; NUM_NODES],
            n: 0,
        };
        let d = &dims;
        let tx = b.push(None, DVec3::ZERO, DVec3::X, NodeKind::Translate(dof::TX));
        let ty = b.push(
            Some(tx),
            DVec3::ZERO,
            DVec3::Y,
            NodeKind::Translate(dof::TY),
        );
        let tz = b.push(
            Some(ty),
            DVec3::ZERO,
            DVec3::Z,
            NodeKind::Translate(dof::TZ),
        );
        let yaw = b.push(Some(tz), DVec3::ZERO, DVec3::Y, NodeKind::Rotate(dof::YAW));
        let pitch = b.push(
            Some(yaw),
            DVec3::ZERO,
            DVec3::X,
            NodeKind::Rotate(dof::PITCH),
        );
        let pelvis = b.push(
            Some(pitch),
            DVec3::ZERO,
            DVec3::Z,
            NodeKind::Rotate(dof::ROLL),
        );
        let (_, chest) = b.ball(pelvis, DVec3::ZERO, dof::SPINE);
        let neck_at = DVec3::new(0.0, -d.torso, 0.0);
        let (_, head) = b.ball(chest, neck_at, dof::NECK);
        let eye_y = -d.eye_above_shoulder;
        let ear_y = -d.ear_above_shoulder;
        let k = d.head_scale;
        let nose = b.fixed(head, DVec3::new(0.0, eye_y + 0.035 * k, -0.10 * k));
        let leye = b.fixed(head, DVec3::new(0.032 * k, eye_y, -0.08 * k));
        let reye = b.fixed(head, DVec3::new(-0.032 * k, eye_y, -0.08 * k));
        let lear = b.fixed(head, DVec3::new(0.073 * k, ear_y, 0.0));
        let rear = b.fixed(head, DVec3::new(-0.073 * k, ear_y, 0.0));
        let half_sw = d.shoulder_width / 2.0;
        let (lsho, lua) = b.ball(chest, DVec3::new(half_sw, -d.torso, 0.0), dof::L_SHOULDER);
        let lelb = b.push(
            Some(lua),
            DVec3::new(0.0, d.upper_arm, 0.0),
            DVec3::X,
            NodeKind::Rotate(dof::L_ELBOW),
        );
        let lwri = b.fixed(lelb, DVec3::new(0.0, d.forearm, 0.0));
        let (rsho, rua) = b.ball(chest, DVec3::new(-half_sw, -d.torso, 0.0), dof::R_SHOULDER);
        let relb = b.push(
            Some(rua),
            DVec3::new(0.0, d.upper_arm, 0.0),
            DVec3::X,
            NodeKind::Rotate(dof::R_ELBOW),
        );
        let rwri = b.fixed(relb, DVec3::new(0.0, d.forearm, 0.0));
        let half_hw = d.hip_width / 2.0;
        let (lhip, lth) = b.ball(pelvis, DVec3::new(half_hw, 0.0, 0.0), dof::L_HIP);
        let lkne = b.push(
            Some(lth),
            DVec3::new(0.0, d.thigh, 0.0),
            DVec3::X,
            NodeKind::Rotate(dof::L_KNEE),
        );
        let lank = b.fixed(lkne, DVec3::new(0.0, d.shank, 0.0));
        let (rhip, rth) = b.ball(pelvis, DVec3::new(-half_hw, 0.0, 0.0), dof::R_HIP);
        let rkne = b.push(
            Some(rth),
            DVec3::new(0.0, d.thigh, 0.0),
            DVec3::X,
            NodeKind::Rotate(dof::R_KNEE),
        );
        let rank = b.fixed(rkne, DVec3::new(0.0, d.shank, 0.0));
        assert_eq!(b.n, NUM_NODES, "skeleton node count");

        let site_node = [
            nose, leye, reye, lear, rear, lsho, rsho, lelb, relb, lwri, rwri, lhip, rhip, lkne,
            rkne, lank, rank,
        ];
        let mut dof_mask = [0u32; NUM_NODES];
        for i in 0..NUM_NODES {
            let node = b.nodes[i];
            let mut m = node.parent.map_or(0, |p| dof_mask[p]);
            if let NodeKind::Translate(k) | NodeKind::Rotate(k) = node.kind {
                m |= 1 << k;
            }
            dof_mask[i] = m;
        }
        Skeleton {
            dims,
            nodes: b.nodes,
            site_node,
            dof_mask,
            base: DMat3::IDENTITY,
        }
    }

    /// The base rotation for a floor whose up vector (camera frame) is `up`:
    /// the smallest rotation taking the body's rest "down" (+y) to `-up`, so
    /// yaw turns about the true vertical and heading 0 faces the camera.
    pub fn base_for_up(up: DVec3) -> DMat3 {
        DMat3::from_quat(glam::DQuat::from_rotation_arc(DVec3::Y, -up.normalize()))
    }

    /// Forward kinematics of parameter vector `q` into `out` (camera frame).
    pub fn forward(&self, q: &[f64; NUM_DOFS], out: &mut Pose) {
        for (i, node) in self.nodes.iter().enumerate() {
            let (ppos, prot) = match node.parent {
                Some(p) => (out.pos[p], out.rot[p]),
                None => (DVec3::ZERO, self.base),
            };
            match node.kind {
                NodeKind::Translate(k) => {
                    // Root translation is along camera axes, unrotated.
                    out.pos[i] = ppos + node.axis * q[k];
                    out.rot[i] = prot;
                    out.axis[k] = node.axis;
                    out.pivot[k] = out.pos[i];
                }
                NodeKind::Rotate(k) => {
                    let pos = ppos + prot * node.offset;
                    let axis = prot * node.axis;
                    out.pos[i] = pos;
                    out.rot[i] = prot * DMat3::from_axis_angle(node.axis, q[k]);
                    out.axis[k] = axis;
                    out.pivot[k] = pos;
                }
                NodeKind::Fixed => {
                    out.pos[i] = ppos + prot * node.offset;
                    out.rot[i] = prot;
                }
            }
        }
    }

    /// Camera-frame position of COCO keypoint `k` in `pose`.
    pub fn site(&self, pose: &Pose, k: usize) -> DVec3 {
        pose.pos[self.site_node[k]]
    }

    /// Every COCO keypoint's camera-frame position at `q` (forward
    /// kinematics into a pose of its own; the solver keeps its pose).
    pub fn sites(&self, q: &[f64; NUM_DOFS]) -> [DVec3; coco::NUM_KEYPOINTS] {
        let mut pose = Pose::default();
        self.forward(q, &mut pose);
        std::array::from_fn(|k| self.site(&pose, k))
    }

    /// Derivative of site `k`'s position with respect to DOF `d`.
    pub fn site_derivative(&self, pose: &Pose, k: usize, d: usize) -> DVec3 {
        let n = self.site_node[k];
        if self.dof_mask[n] & (1 << d) == 0 {
            return DVec3::ZERO;
        }
        if d <= dof::TZ {
            pose.axis[d]
        } else {
            pose.axis[d].cross(pose.pos[n] - pose.pivot[d])
        }
    }

    /// Rest-pose (all zero) height of site `k` above the floor, if the person
    /// stands upright with ankles at `dims.ankle_height`.
    pub fn rest_height(&self, k: usize) -> f64 {
        let mut pose = Pose::default();
        let mut rest = self.clone();
        rest.base = DMat3::IDENTITY;
        rest.forward(&[0.0; NUM_DOFS], &mut pose);
        let ankle = pose.pos[rest.site_node[coco::LEFT_ANKLE]].y;
        ankle - pose.pos[rest.site_node[k]].y + self.dims.ankle_height
    }
}

/// Clamp every DOF into its limits.
pub fn clamp_to_limits(q: &mut [f64; NUM_DOFS]) {
    for (v, (lo, hi)) in q.iter_mut().zip(LIMITS) {
        *v = v.clamp(lo, hi);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn skel() -> Skeleton {
        Skeleton::new(BodyDims::from_stature(1.75))
    }

    #[test]
    fn rest_pose_has_the_table_geometry() {
        let s = skel();
        let mut p = Pose::default();
        s.forward(&[0.0; NUM_DOFS], &mut p);
        let d = s.dims;
        let lsho = s.site(&p, coco::LEFT_SHOULDER);
        let rsho = s.site(&p, coco::RIGHT_SHOULDER);
        let lank = s.site(&p, coco::LEFT_ANKLE);
        assert!((lsho.distance(rsho) - d.shoulder_width).abs() < 1e-12);
        assert!(
            lsho.x > 0.0 && rsho.x < 0.0,
            "left side at +x when facing the camera"
        );
        assert!((lank.y - (d.thigh + d.shank)).abs() < 1e-12);
        assert!((s.rest_height(coco::LEFT_EYE) - 0.936 * 1.75).abs() < 1e-9);
        assert!((s.rest_height(coco::LEFT_HIP) - d.hip_height).abs() < 1e-9);
        // Face points are in front of the head (towards the camera).
        assert!(s.site(&p, coco::NOSE).z < s.site(&p, coco::LEFT_EAR).z);
    }

    #[test]
    fn limb_signs_follow_the_documented_convention() {
        let s = skel();
        let mut p = Pose::default();
        let mut q = [0.0; NUM_DOFS];
        q[dof::L_ELBOW] = -1.5; // flexed: forearm forwards (-z)
        q[dof::L_KNEE] = 1.5; // flexed: shank backwards (+z)
        q[dof::L_SHOULDER + 1] = -1.5; // abducted outwards (+x)
        s.forward(&q, &mut p);
        assert!(s.site(&p, coco::LEFT_WRIST).z < s.site(&p, coco::LEFT_ELBOW).z - 0.1);
        assert!(s.site(&p, coco::LEFT_ANKLE).z > s.site(&p, coco::LEFT_KNEE).z + 0.1);
        assert!(s.site(&p, coco::LEFT_ELBOW).x > s.site(&p, coco::LEFT_SHOULDER).x + 0.2);
        // Every limit interval is non-empty and contains the rest pose.
        for (lo, hi) in LIMITS {
            assert!(lo <= 0.0 && 0.0 <= hi && lo < hi);
        }
    }

    #[test]
    fn bone_lengths_are_invariant_under_pose() {
        let s = skel();
        let mut p = Pose::default();
        let mut q = [0.0; NUM_DOFS];
        for (i, v) in q.iter_mut().enumerate() {
            *v = ((i * 37 % 11) as f64 - 5.0) * 0.13;
        }
        s.forward(&q, &mut p);
        let e = s
            .site(&p, coco::LEFT_ELBOW)
            .distance(s.site(&p, coco::LEFT_WRIST));
        let k = s
            .site(&p, coco::RIGHT_KNEE)
            .distance(s.site(&p, coco::RIGHT_ANKLE));
        assert!((e - s.dims.forearm).abs() < 1e-12 && (k - s.dims.shank).abs() < 1e-12);
    }

    #[test]
    fn base_for_up_aligns_the_vertical() {
        let up = DVec3::new(0.05, -0.97, -0.2).normalize();
        let base = Skeleton::base_for_up(up);
        assert!((base * DVec3::Y + up).length() < 1e-12);
        assert!(
            (Skeleton::base_for_up(-DVec3::Y) - DMat3::IDENTITY).abs_diff_eq(DMat3::ZERO, 1e-12)
        );
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let mut s = skel();
        s.base = DMat3::from_rotation_x(-0.2);
        let mut q = [0.0; NUM_DOFS];
        for (i, v) in q.iter_mut().enumerate() {
            *v = ((i * 17 % 7) as f64 - 3.0) * 0.21;
        }
        q[dof::TZ] = 4.0;
        let (mut p, mut pp, mut pm) = (Pose::default(), Pose::default(), Pose::default());
        s.forward(&q, &mut p);
        let h = 1e-6;
        let mut worst: f64 = 0.0;
        for d in 0..NUM_DOFS {
            let (mut qp, mut qm) = (q, q);
            qp[d] += h;
            qm[d] -= h;
            s.forward(&qp, &mut pp);
            s.forward(&qm, &mut pm);
            for k in 0..coco::NUM_KEYPOINTS {
                let fd = (s.site(&pp, k) - s.site(&pm, k)) / (2.0 * h);
                worst = worst.max((fd - s.site_derivative(&p, k, d)).length());
            }
        }
        assert!(worst < 1e-6, "worst Jacobian error {worst}");
    }
}
