//! Segment lengths as functions of stature, from the ANSUR II regressions in
//! `shared/anthropometry.md` (y = slope * H + intercept, millimetres).
//!
//! Design: the sex of a person is unknown to a monocular camera, so each
//! regression is the mean of the men's and women's lines. Lengths and heights
//! track stature (R² 0.45-0.97); breadths hardly do (R² <= 0.3), so they use
//! their regression, which is close to the mean, not a ratio of H.

/// Every length the skeleton generator needs, in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyDims {
    pub stature: f64,
    /// Hip joint (trochanterion) above the floor.
    pub hip_height: f64,
    /// Mid-shoulder (acromion) above the hip line.
    pub torso: f64,
    pub upper_arm: f64,
    pub forearm: f64,
    pub thigh: f64,
    pub shank: f64,
    /// Ankle (lateral malleolus) above the floor.
    pub ankle_height: f64,
    /// Distance between the two shoulder keypoints.
    pub shoulder_width: f64,
    /// Distance between the two hip keypoints.
    pub hip_width: f64,
    /// Eyes above the shoulder line.
    pub eye_above_shoulder: f64,
    /// Ears (tragion) above the shoulder line.
    pub ear_above_shoulder: f64,
    /// The face's size (eyes, nose and ears apart) over the skeleton's
    /// average head: 1 for every skeleton the tracker builds (head sizes
    /// hardly follow stature, R² <= 0.14); the cabin's generator varies it
    /// by [`HEAD_SIZE_CV`], as people's heads do.
    pub head_scale: f64,
}

/// Mean of men's and women's ANSUR II lines: (slope, intercept in mm).
const fn avg(m: (f64, f64), w: (f64, f64)) -> (f64, f64) {
    ((m.0 + w.0) / 2.0, (m.1 + w.1) / 2.0)
}
const ACROMIAL: (f64, f64) = avg((0.893, -126.9), (0.879, -96.9));
const TROCHANTERION: (f64, f64) = avg((0.610, -169.9), (0.597, -126.9));
const KNEE: (f64, f64) = avg((0.333, -93.1), (0.338, -84.4));
const MALLEOLUS: (f64, f64) = avg((0.039, 5.0), (0.035, 6.0));
const UPPER_ARM: (f64, f64) = avg((0.203, -20.9), (0.212, -34.0));
const FOREARM: (f64, f64) = avg((0.161, -14.4), (0.163, -24.5));
const BIACROMIAL: (f64, f64) = avg((0.149, 154.6), (0.161, 102.8));
const BICRISTAL: (f64, f64) = avg((0.130, 47.9), (0.134, 55.7));
const TRAGION_TO_TOP: (f64, f64) = avg((0.018, 99.8), (0.022, 90.2));
/// Standard deviation of adult stature, m: ANSUR II men (1756 +- 69 mm) and
/// women (1629 +- 64 mm) pooled in equal numbers. The uncertainty of a
/// stature that could not be measured.
pub const ADULT_STATURE_SD_M: f64 = 0.092;
/// Spread of a body height at a given stature, m: the residual SD of
/// ANSUR II's acromial and cervicale heights on stature (11-16 mm). The
/// uncertainty a stature from the eye height keeps however many frames
/// measured it.
pub const HEIGHT_RATIO_SD_M: f64 = 0.015;
/// Spread of the hip joints' height at a given stature, m: the residual SD
/// of ANSUR II's trochanterion height on stature (men 49.2 mm at R² 0.72,
/// 26 mm; women 44.7 at 0.74, 23 mm).
pub const HIP_HEIGHT_SD_M: f64 = 0.025;
/// Relative spread of adult head sizes: ANSUR II head length, men 7.0 of
/// 199.5 mm, women 7.4 of 189.8 mm (R² on stature 0.13-0.14, so nearly all
/// of it is left at a given stature).
pub const HEAD_SIZE_CV: f64 = 0.037;
/// Drillis & Contini eye height as a proportion of stature.
const EYE_HEIGHT_RATIO: f64 = 0.936;

fn line(l: (f64, f64), stature_m: f64) -> f64 {
    (l.0 * stature_m * 1000.0 + l.1) / 1000.0
}

impl BodyDims {
    /// The dimensions of an average adult of the given stature (metres).
    pub fn from_stature(h: f64) -> BodyDims {
        let shoulder = line(ACROMIAL, h);
        let hip = line(TROCHANTERION, h);
        let knee = line(KNEE, h);
        let ankle = line(MALLEOLUS, h);
        BodyDims {
            stature: h,
            hip_height: hip,
            torso: shoulder - hip,
            upper_arm: line(UPPER_ARM, h),
            forearm: line(FOREARM, h),
            thigh: hip - knee,
            shank: knee - ankle,
            ankle_height: ankle,
            shoulder_width: line(BIACROMIAL, h),
            hip_width: line(BICRISTAL, h),
            eye_above_shoulder: EYE_HEIGHT_RATIO * h - shoulder,
            ear_above_shoulder: h - line(TRAGION_TO_TOP, h) - shoulder,
            head_scale: 1.0,
        }
    }

    /// The dimensions scaled segment by segment (used by the scene generator
    /// to give simulated people proportions that differ from the tables).
    pub fn scaled(&self, f: &[f64; 8]) -> BodyDims {
        let mut d = *self;
        d.torso *= f[0];
        d.upper_arm *= f[1];
        d.forearm *= f[2];
        d.thigh *= f[3];
        d.shank *= f[4];
        d.shoulder_width *= f[5];
        d.hip_width *= f[6];
        d.eye_above_shoulder *= f[7];
        d.ear_above_shoulder *= f[7];
        d.hip_height = d.ankle_height + d.shank + d.thigh;
        d.stature = (d.hip_height + d.torso + d.eye_above_shoulder) / EYE_HEIGHT_RATIO;
        d
    }

    /// Stature whose eyes stand `eye_height` above the floor (inverse of the
    /// tables' eye height, which is linear in stature).
    pub fn stature_from_eye_height(eye_height: f64) -> f64 {
        eye_height / EYE_HEIGHT_RATIO
    }

    /// The tables' eye height above the floor of a person of stature `h`.
    pub fn eye_height(h: f64) -> f64 {
        EYE_HEIGHT_RATIO * h
    }

    /// The tables' hip-joint height's change per metre of stature.
    pub fn hip_height_slope() -> f64 {
        TROCHANTERION.0
    }

    /// Stature whose hip joints stand `hip_height` above the floor.
    pub fn stature_from_hip_height(hip_height: f64) -> f64 {
        (hip_height * 1000.0 - TROCHANTERION.1) / TROCHANTERION.0 / 1000.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn average_adult_matches_the_tables() {
        // Men's mean stature 1756 mm: the men's acromial height is 1440.7 mm;
        // our sex-averaged line must land within a couple of centimetres.
        let d = BodyDims::from_stature(1.756);
        let shoulder = d.hip_height + d.torso;
        assert!((shoulder - 1.4407).abs() < 0.02, "{shoulder}");
        // Torso / stature near the paper's 0.3.
        let r = d.torso / d.stature;
        assert!((0.28..0.32).contains(&r), "{r}");
        // Upper arm about 0.19 H, thigh about 0.24 H (Drillis & Contini / ANSUR).
        assert!((d.upper_arm / d.stature - 0.19).abs() < 0.01);
        assert!((d.thigh / d.stature - 0.235).abs() < 0.015);
        // The segments stack up to the eye height.
        let eye = d.ankle_height + d.shank + d.thigh + d.torso + d.eye_above_shoulder;
        assert!((eye - 0.936 * 1.756).abs() < 1e-9);
    }

    #[test]
    fn lengths_grow_with_stature_and_inverses_hold() {
        let a = BodyDims::from_stature(1.5);
        let b = BodyDims::from_stature(1.95);
        assert!(b.torso > a.torso && b.thigh > a.thigh && b.forearm > a.forearm);
        for h in [1.4, 1.7, 2.1] {
            let d = BodyDims::from_stature(h);
            assert!((BodyDims::stature_from_hip_height(d.hip_height) - h).abs() < 1e-9);
            let eye = d.hip_height + d.torso + d.eye_above_shoulder;
            assert!((BodyDims::stature_from_eye_height(eye) - h).abs() < 1e-9);
        }
    }

    #[test]
    fn scaling_by_one_is_identity() {
        let d = BodyDims::from_stature(1.8);
        let s = d.scaled(&[1.0; 8]);
        assert!((s.stature - d.stature).abs() < 1e-9);
        assert!((s.hip_height - d.hip_height).abs() < 1e-9);
    }
}
