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

/// The 12 body joints (shoulders to ankles) used for MPJPE.
pub const BODY_JOINTS: [usize; 12] = [5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16];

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
