//! Decoding MoveNet MultiPose's output, float32 [1, 6, 56]: per candidate 17
//! keypoints as (y, x, score) normalised to the model input, then the box
//! (ymin, xmin, ymax, xmax) and the person score; into detections in pixels
//! of the original frame (interfaces.md's detections format).

use super::letterbox::Mapping;
use crate::formats::{round, DetPerson};

/// Values per candidate person.
pub const PERSON_STRIDE: usize = 56;
/// Candidate persons per frame.
pub const MAX_PERSONS: usize = 6;

/// Appends to `out` the candidates of `output` scoring at least `min_score`,
/// keypoints mapped to frame pixels. `output` must hold 6 x 56 values.
pub fn decode(
    output: &[f32],
    (width, height): (u32, u32),
    map: &Mapping,
    min_score: f64,
    out: &mut Vec<DetPerson>,
) {
    let (iw, ih) = (width as f64, height as f64);
    for cand in output.chunks_exact(PERSON_STRIDE).take(MAX_PERSONS) {
        let score = (cand[55] as f64).clamp(0.0, 1.0);
        if score.is_nan() || score < min_score {
            continue;
        }
        let keypoints = std::array::from_fn(|k| {
            let (y, x, c) = (
                cand[3 * k] as f64,
                cand[3 * k + 1] as f64,
                cand[3 * k + 2] as f64,
            );
            let (u, v) = map.to_frame(x * iw, y * ih);
            let c = if c.is_finite() {
                c.clamp(0.0, 1.0)
            } else {
                0.0
            };
            if u.is_finite() && v.is_finite() {
                [round(u, 1e2), round(v, 1e2), round(c, 1e3)]
            } else {
                [0.0, 0.0, 0.0]
            }
        });
        out.push(DetPerson {
            score: round(score, 1e3),
            keypoints,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maps_normalised_keypoints_to_frame_pixels_and_thresholds() {
        // A 640x320 frame letterboxed into 256: scale 0.4, 64 px bands.
        let map = Mapping {
            scale: 0.4,
            pad_x: 0.0,
            pad_y: 64.0,
        };
        let mut out = vec![0f32; 6 * 56];
        for k in 0..17 {
            out[3 * k] = 0.5; // y: input row 128 -> frame row 160
            out[3 * k + 1] = 0.25; // x: input col 64 -> frame col 160
            out[3 * k + 2] = 0.8;
        }
        out[55] = 0.7;
        out[56 + 55] = 0.1; // a weak candidate
        out[2 * 56 + 55] = f32::NAN; // garbage is dropped, not a panic
        let mut dets = Vec::new();
        decode(&out, (256, 256), &map, 0.2, &mut dets);
        assert_eq!(dets.len(), 1);
        assert_eq!(dets[0].score, 0.7);
        assert_eq!(dets[0].keypoints[3], [160.0, 160.0, 0.8]);
        decode(&out, (256, 256), &map, 0.05, &mut dets);
        assert_eq!(
            dets.len(),
            3,
            "appends; the weak one passes a lower threshold"
        );
    }
}
