//! Fixed occluders of a scene (a car's dashboard and seats, an office's
//! desks and counter) as solid boxes on its floor, and which keypoints they
//! hide: a keypoint is hidden when the segment from the camera to it
//! passes through a box.
//!
//! Stage coordinates `(a, h, b)`, metres: `a` lateral (positive to the
//! camera's right), `h` above the floor, `b` along the floor away from the
//! camera, origin below the camera: the coordinates the scenes place their
//! people in (`scene::floor_point`).

use crate::body::skeleton::Skeleton;
use crate::camera::Floor;
use crate::coco::NUM_KEYPOINTS as K;
use glam::{DMat3, DVec3};

/// A solid box in stage coordinates (`lo` and `hi` as (a, h, b)).
#[derive(Clone, Copy, Debug)]
pub(super) struct Block {
    lo: DVec3,
    hi: DVec3,
}

impl Block {
    pub(super) fn new(a: (f64, f64), h: (f64, f64), b: (f64, f64)) -> Block {
        Block {
            lo: DVec3::new(a.0, h.0, b.0),
            hi: DVec3::new(a.1, h.1, b.1),
        }
    }

    /// Whether the segment from `p` to `q` passes through the box (slabs).
    fn cuts(&self, p: DVec3, q: DVec3) -> bool {
        let d = q - p;
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for i in 0..3 {
            if d[i].abs() < 1e-12 {
                if p[i] < self.lo[i] || p[i] > self.hi[i] {
                    return false;
                }
                continue;
            }
            let (a, b) = ((self.lo[i] - p[i]) / d[i], (self.hi[i] - p[i]) / d[i]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        t0 <= t1
    }
}

/// What hides keypoints in a scene: boxes on its floor.
pub struct Occluders {
    floor: Floor,
    base: DMat3,
    blocks: Vec<Block>,
}

impl Occluders {
    pub(super) fn new(floor: Floor, blocks: Vec<Block>) -> Occluders {
        Occluders {
            floor,
            base: Skeleton::base_for_up(floor.up),
            blocks,
        }
    }

    /// A camera-frame point in stage coordinates.
    fn stage(&self, p: DVec3) -> DVec3 {
        let (x, z) = (self.base * DVec3::X, self.base * DVec3::Z);
        DVec3::new(x.dot(p), self.floor.height_of(p), z.dot(p))
    }

    /// The keypoints (COCO indices) some occluder hides from the camera.
    pub(super) fn hidden(&self, sites: &[DVec3; K]) -> Vec<usize> {
        let eye = self.stage(DVec3::ZERO);
        let hides = |k: &usize| {
            let p = self.stage(sites[*k]);
            self.blocks.iter().any(|b| b.cuts(eye, p))
        };
        (0..K).filter(hides).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_through_a_box_is_cut_one_beside_it_is_not() {
        let b = Block::new((0.0, 1.0), (0.0, 1.0), (0.0, 1.0));
        let p = DVec3::new(0.5, 0.5, -1.0);
        assert!(b.cuts(p, DVec3::new(0.5, 0.5, 2.0)));
        assert!(b.cuts(p, DVec3::new(0.5, 0.5, 0.5)), "ends inside");
        assert!(!b.cuts(p, DVec3::new(0.5, 0.5, -0.1)), "stops short");
        assert!(
            b.cuts(p, DVec3::new(1.5, 0.5, 2.0)),
            "crosses a corner slab"
        );
        assert!(!b.cuts(p, DVec3::new(4.0, 0.5, 2.0)), "passes beside");
        assert!(!b.cuts(DVec3::new(1.5, 0.5, -1.0), DVec3::new(1.5, 0.5, 2.0)));
    }
}
