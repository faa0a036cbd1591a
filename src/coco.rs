//! The COCO-17 keypoint set: order, names, left/right mirror, and the groups
//! the rest of the crate refers to (body joints for MPJPE, torso points).

pub const NUM_KEYPOINTS: usize = 17;

pub const NOSE: usize = 0;
pub const LEFT_EYE: usize = 1;
pub const RIGHT_EYE: usize = 2;
pub const LEFT_EAR: usize = 3;
pub const RIGHT_EAR: usize = 4;
pub const LEFT_SHOULDER: usize = 5;
pub const RIGHT_SHOULDER: usize = 6;
pub const LEFT_ELBOW: usize = 7;
pub const RIGHT_ELBOW: usize = 8;
pub const LEFT_WRIST: usize = 9;
pub const RIGHT_WRIST: usize = 10;
pub const LEFT_HIP: usize = 11;
pub const RIGHT_HIP: usize = 12;
pub const LEFT_KNEE: usize = 13;
pub const RIGHT_KNEE: usize = 14;
pub const LEFT_ANKLE: usize = 15;
pub const RIGHT_ANKLE: usize = 16;

pub const NAMES: [&str; NUM_KEYPOINTS] = [
    "nose",
    "left_eye",
    "right_eye",
    "left_ear",
    "right_ear",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "left_hip",
    "right_hip",
    "left_knee",
    "right_knee",
    "left_ankle",
    "right_ankle",
];

/// `MIRROR[k]` is the keypoint that `k` becomes when left and right are swapped.
pub const MIRROR: [usize; NUM_KEYPOINTS] =
    [0, 2, 1, 4, 3, 6, 5, 8, 7, 10, 9, 12, 11, 14, 13, 16, 15];

/// The mid-hip point (the skeleton's root) of a set of COCO-17 points.
pub fn mid_hip(points: &[glam::DVec3; NUM_KEYPOINTS]) -> glam::DVec3 {
    (points[LEFT_HIP] + points[RIGHT_HIP]) * 0.5
}

/// The point between the eyes of a set of COCO-17 points.
pub fn mid_eye(points: &[glam::DVec3; NUM_KEYPOINTS]) -> glam::DVec3 {
    (points[LEFT_EYE] + points[RIGHT_EYE]) * 0.5
}

/// COCO's per-keypoint OKS sigmas (how far annotators spread on each).
pub const OKS_SIGMAS: [f64; NUM_KEYPOINTS] = [
    0.026, 0.025, 0.025, 0.035, 0.035, 0.079, 0.079, 0.072, 0.072, 0.062, 0.062, 0.107, 0.107,
    0.087, 0.087, 0.089, 0.089,
];

/// Object keypoint similarity of two sets of 2D keypoints `[u, v, conf]`
/// over those both see (confidence above `min_conf`), `a` taken as the
/// truth: the mean of exp(-d^2 / (2 area (2 sigma)^2)), with the area of
/// `a`'s shared keypoints' bounding box (at least 32 x 32 px) as the object
/// scale. Also the number of shared keypoints; None when there are none.
pub fn oks(
    a: &[[f64; 3]; NUM_KEYPOINTS],
    b: &[[f64; 3]; NUM_KEYPOINTS],
    min_conf: f64,
) -> Option<(f64, usize)> {
    let shared = || (0..NUM_KEYPOINTS).filter(|&k| a[k][2] > min_conf && b[k][2] > min_conf);
    let n = shared().count();
    if n == 0 {
        return None;
    }
    let span = |axis: usize| {
        let (lo, hi) = shared().fold((f64::MAX, f64::MIN), |(lo, hi), k| {
            (lo.min(a[k][axis]), hi.max(a[k][axis]))
        });
        hi - lo
    };
    let area = (span(0) * span(1)).max(32.0 * 32.0);
    let sum: f64 = shared()
        .map(|k| {
            let d2 = (a[k][0] - b[k][0]).powi(2) + (a[k][1] - b[k][1]).powi(2);
            (-d2 / (2.0 * area * (2.0 * OKS_SIGMAS[k]).powi(2))).exp()
        })
        .sum();
    Some((sum / n as f64, n))
}

/// The box (min, max) of `points`; None when there are none.
pub fn bounds(points: impl IntoIterator<Item = glam::DVec2>) -> Option<(glam::DVec2, glam::DVec2)> {
    points.into_iter().fold(None, |b, p| {
        let (lo, hi) = b.unwrap_or((p, p));
        Some((lo.min(p), hi.max(p)))
    })
}

/// Whether boxes `a` and `b` (min, max) overlap by at least `share` of the
/// smaller one's area (a side shorter than 1 px counted as 1).
pub fn boxes_overlap(
    a: (glam::DVec2, glam::DVec2),
    b: (glam::DVec2, glam::DVec2),
    share: f64,
) -> bool {
    let area =
        |(lo, hi): (glam::DVec2, glam::DVec2)| (hi - lo).max(glam::DVec2::ONE).element_product();
    let d = a.1.min(b.1) - a.0.max(b.0);
    d.x > 0.0 && d.y > 0.0 && d.x * d.y >= share * area(a).min(area(b))
}

/// The 12 body joints (shoulders to ankles) used for MPJPE.
pub const BODY_JOINTS: [usize; 12] = [5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16];

/// The knees and ankles: what a nearer person, a desk or a seat hides first.
pub const KNEES_AND_ANKLES: [usize; 4] = [LEFT_KNEE, RIGHT_KNEE, LEFT_ANKLE, RIGHT_ANKLE];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirror_is_an_involution_that_swaps_sides() {
        for k in 0..NUM_KEYPOINTS {
            assert_eq!(MIRROR[MIRROR[k]], k);
            let swapped = match NAMES[k].split_once('_') {
                Some(("left", rest)) => format!("right_{rest}"),
                Some(("right", rest)) => format!("left_{rest}"),
                _ => NAMES[k].to_string(),
            };
            assert_eq!(NAMES[MIRROR[k]], swapped);
        }
    }
}
