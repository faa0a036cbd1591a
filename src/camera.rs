//! Camera model: intrinsics, lens distortion (OpenCV radial-tangential and
//! OpenCV fisheye) with its iterative inverse, pinhole projection with its
//! Jacobian, viewing rays, and the optional floor plane from the mounting.
//!
//! Camera frame: metres, x right, y down, z forward, origin at the optical
//! centre. "ideal" pixels are undistorted pinhole coordinates; "raw" pixels are
//! what the distorted lens image shows (detector keypoints are raw). Distortion
//! is applied to normalised coordinates `((u - cx) / fx, (v - cy) / fy)`.

use crate::coco;
use crate::config::CameraConfig;
use glam::{DMat2, DMat3, DVec2, DVec3};

/// Lens distortion, OpenCV conventions (`cv::projectPoints` / `cv::fisheye`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distortion {
    None,
    OpenCv {
        k1: f64,
        k2: f64,
        p1: f64,
        p2: f64,
        k3: f64,
    },
    Fisheye {
        k1: f64,
        k2: f64,
        k3: f64,
        k4: f64,
    },
}

impl Distortion {
    /// From `[k1, k2, p1, p2, k3]`.
    fn opencv(k: [f64; 5]) -> Distortion {
        let [k1, k2, p1, p2, k3] = k;
        Distortion::OpenCv { k1, k2, p1, p2, k3 }
    }

    /// From `[k1, k2, k3, k4]`.
    fn fisheye(k: [f64; 4]) -> Distortion {
        let [k1, k2, k3, k4] = k;
        Distortion::Fisheye { k1, k2, k3, k4 }
    }
}

#[derive(Debug, Clone)]
pub struct Camera {
    pub width: u32,
    pub height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub distortion: Distortion,
    pub floor: Option<Floor>,
}

/// Largest incidence angle the fisheye inverse returns (keeps `tan` finite).
const FISHEYE_THETA_MAX: f64 = std::f64::consts::FRAC_PI_2 - 1e-6;
const UNDISTORT_ITERS: usize = 100;

impl Camera {
    /// Builds the camera from a validated config.
    pub fn from_config(c: &CameraConfig) -> Camera {
        let (w, h) = (c.width as f64, c.height as f64);
        // Validated: either hfov_deg or all four of fx, fy, cx, cy.
        let f = (w / 2.0) / (c.hfov_deg.unwrap_or(90.0).to_radians() / 2.0).tan();
        let (fx, fy) = (c.fx.unwrap_or(f), c.fy.unwrap_or(f));
        let (cx, cy) = (c.cx.unwrap_or(w / 2.0), c.cy.unwrap_or(h / 2.0));
        let mut cam = Camera::pinhole(c.width, c.height, fx, fy, cx, cy);
        if let Some(d) = &c.distortion {
            // Missing trailing coefficients (opencv k3) are zero.
            let k: [f64; 5] = std::array::from_fn(|i| d.coeffs.get(i).copied().unwrap_or(0.0));
            cam.distortion = match d.model.as_str() {
                "opencv" => Distortion::opencv(k),
                "fisheye" => Distortion::fisheye([k[0], k[1], k[2], k[3]]),
                _ => Distortion::None,
            };
        }
        let (pitch, roll) = (c.pitch_deg, c.roll_deg);
        cam.floor = c.height_m.map(|h| Floor::from_mounting(h, pitch, roll));
        cam
    }

    /// A distortion-free camera without a floor.
    pub fn pinhole(width: u32, height: u32, fx: f64, fy: f64, cx: f64, cy: f64) -> Camera {
        Camera {
            width,
            height,
            fx,
            fy,
            cx,
            cy,
            distortion: Distortion::None,
            floor: None,
        }
    }

    /// Ideal pixel of a camera-frame point; the caller guarantees `p.z > 0`.
    pub fn project(&self, p: DVec3) -> DVec2 {
        DVec2::new(self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy)
    }

    /// Ideal pixel and the gradients `[du/dp, dv/dp]`.
    pub fn project_jacobian(&self, p: DVec3) -> (DVec2, [DVec3; 2]) {
        let iz = 1.0 / p.z;
        let (x, y) = (p.x * iz, p.y * iz);
        let du = DVec3::new(self.fx * iz, 0.0, -self.fx * x * iz);
        let dv = DVec3::new(0.0, self.fy * iz, -self.fy * y * iz);
        (self.project(p), [du, dv])
    }

    /// Unit direction (camera frame, z > 0) through an ideal pixel.
    pub fn ray(&self, ideal: DVec2) -> DVec3 {
        self.px_to_norm(ideal).extend(1.0).normalize()
    }

    /// Ideal -> raw pixels.
    pub fn distort(&self, ideal: DVec2) -> DVec2 {
        match self.distortion {
            Distortion::None => ideal,
            _ => self.norm_to_px(self.distort_norm(self.px_to_norm(ideal))),
        }
    }

    /// Raw -> ideal pixels by a safeguarded iterative inverse (2-D Newton with
    /// backtracking for OpenCV, bracketed 1-D Newton on the angle for fisheye).
    /// If the raw point has no preimage, the best iterate is returned; the
    /// result is finite for finite input.
    pub fn undistort(&self, raw: DVec2) -> DVec2 {
        let xd = self.px_to_norm(raw);
        let x = match self.distortion {
            Distortion::None => return raw,
            Distortion::OpenCv { .. } => self.undistort_opencv(xd),
            Distortion::Fisheye { k1, k2, k3, k4 } => undistort_fisheye(xd, [k1, k2, k3, k4]),
        };
        Some(self.norm_to_px(x))
            .filter(|p| p.is_finite())
            .unwrap_or(raw)
    }

    /// Jacobian of [`Camera::distort`] at an ideal pixel: raw pixels per
    /// ideal pixel. It maps an ideal-pixel residual into the raw image, where
    /// the detector's noise is the same in every direction.
    pub fn distort_jacobian(&self, ideal: DVec2) -> DMat2 {
        let n = self.px_to_norm(ideal);
        let jn = match self.distortion {
            Distortion::None => return DMat2::IDENTITY,
            Distortion::OpenCv { .. } => self.opencv_with_jacobian(n).1,
            Distortion::Fisheye { k1, k2, k3, k4 } => {
                // x_d = x s(r), s = theta_d(atan r) / r: J = s I + s'(r) / r x x^T.
                let r = n.length();
                if r < 1e-9 {
                    DMat2::IDENTITY
                } else {
                    let theta = r.atan();
                    let (td, dtd) = fisheye_theta_d(theta, [k1, k2, k3, k4]);
                    let s = td / r;
                    let ds = (dtd / (1.0 + r * r) - s) / r;
                    let outer = DMat2::from_cols(n * n.x, n * n.y);
                    DMat2::from_diagonal(DVec2::splat(s)) + outer * (ds / r)
                }
            }
        };
        // Pixels = diag(f) * normalised: J_px = diag(f) J_n diag(1 / f).
        let f = DMat2::from_diagonal(DVec2::new(self.fx, self.fy));
        let inv_f = DMat2::from_diagonal(DVec2::new(1.0 / self.fx, 1.0 / self.fy));
        f * jn * inv_f
    }

    pub fn project_raw(&self, p: DVec3) -> DVec2 {
        self.distort(self.project(p))
    }

    /// `0 <= u < width` and `0 <= v < height` (false for NaN).
    pub fn in_image(&self, raw: DVec2) -> bool {
        raw.x >= 0.0 && raw.x < self.width as f64 && raw.y >= 0.0 && raw.y < self.height as f64
    }

    fn px_to_norm(&self, px: DVec2) -> DVec2 {
        DVec2::new((px.x - self.cx) / self.fx, (px.y - self.cy) / self.fy)
    }

    fn norm_to_px(&self, n: DVec2) -> DVec2 {
        DVec2::new(n.x * self.fx + self.cx, n.y * self.fy + self.cy)
    }

    /// Distortion on normalised coordinates.
    fn distort_norm(&self, x: DVec2) -> DVec2 {
        match self.distortion {
            Distortion::None => x,
            Distortion::OpenCv { .. } => self.opencv_with_jacobian(x).0,
            Distortion::Fisheye { k1, k2, k3, k4 } => {
                let r = x.length().max(1e-300); // theta_d / r -> 1 as r -> 0
                x * (fisheye_theta_d(r.atan(), [k1, k2, k3, k4]).0 / r)
            }
        }
    }

    /// OpenCV radial-tangential distortion of a normalised point and its 2x2
    /// Jacobian (identity-derivative for other models).
    fn opencv_with_jacobian(&self, n: DVec2) -> (DVec2, DMat2) {
        let Distortion::OpenCv { k1, k2, p1, p2, k3 } = self.distortion else {
            return (n, DMat2::IDENTITY);
        };
        let (x, y) = (n.x, n.y);
        let r2 = x * x + y * y;
        let rad = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let drad = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2); // d rad / d r2
        let xd = x * rad + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
        let yd = y * rad + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
        let dxx = rad + 2.0 * x * x * drad + 2.0 * p1 * y + 6.0 * p2 * x;
        let dyy = rad + 2.0 * y * y * drad + 6.0 * p1 * y + 2.0 * p2 * x;
        let dxy = 2.0 * x * y * drad + 2.0 * p1 * x + 2.0 * p2 * y; // symmetric
        let jac = DMat2::from_cols(DVec2::new(dxx, dxy), DVec2::new(dxy, dyy));
        (DVec2::new(xd, yd), jac)
    }

    /// 2-D Newton with backtracking. `x` only moves when the residual drops,
    /// so it is always the best iterate; a NaN step simply stops the search.
    fn undistort_opencv(&self, target: DVec2) -> DVec2 {
        let resid = |x: DVec2| (self.opencv_with_jacobian(x).0 - target).length();
        let (mut x, mut n) = (target, resid(target));
        for _ in 0..UNDISTORT_ITERS {
            if n <= 1e-15 || !n.is_finite() {
                break; // converged, or non-finite input
            }
            let (d, j) = self.opencv_with_jacobian(x);
            let f = d - target;
            let step = j.inverse() * f; // singular Jacobian: fixed-point step
            let step = if step.is_finite() { step } else { f };
            let better = (0..40).find_map(|i| {
                let xn = x - step * 0.5f64.powi(i);
                let rn = resid(xn);
                (rn < n).then_some((xn, rn))
            });
            let Some(next) = better else { break };
            (x, n) = next;
        }
        x
    }
}

/// Fisheye distorted angle `theta * (1 + k1 t^2 + k2 t^4 + k3 t^6 + k4 t^8)`
/// and its derivative with respect to `theta`.
fn fisheye_theta_d(theta: f64, k: [f64; 4]) -> (f64, f64) {
    let t2 = theta * theta;
    let poly = 1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3])));
    // theta * d poly / d theta
    let dpoly = t2 * (2.0 * k[0] + t2 * (4.0 * k[1] + t2 * (6.0 * k[2] + t2 * 8.0 * k[3])));
    (theta * poly, poly + dpoly)
}

/// Inverts the fisheye model: finds `theta` in `[0, FISHEYE_THETA_MAX]` with
/// `theta_d(theta) = |xd|` by Newton steps kept inside a shrinking bracket.
fn undistort_fisheye(xd: DVec2, k: [f64; 4]) -> DVec2 {
    let rd = xd.length();
    if rd <= 1e-15 || !rd.is_finite() {
        return xd;
    }
    let (mut lo, mut hi) = (0.0, FISHEYE_THETA_MAX);
    // An unreachable radius starts (and stays) at the largest angle.
    let reachable = fisheye_theta_d(hi, k).0 >= rd;
    let mut t = if reachable { rd.min(hi) } else { hi };
    for _ in 0..UNDISTORT_ITERS {
        let (g, dg) = fisheye_theta_d(t, k);
        (lo, hi) = if g < rd { (t, hi) } else { (lo, t) };
        let mut next = t - (g - rd) / dg; // Newton, or bisection outside the bracket
        if !(dg > 0.0 && next >= lo && next <= hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - t).abs() <= 1e-15 * t {
            break;
        }
        t = next;
    }
    xd * (t.tan() / rd)
}

/// The floor plane in the camera frame.
///
/// Mounting convention: pitch > 0 tilts the optical axis down; roll rotates the
/// camera about its optical axis such that positive roll makes the scene appear
/// rotated clockwise in the image as seen by the viewer (i.e. the camera itself
/// is rolled counter-clockwise as seen from behind it). With pitch 0 and roll r,
/// world-up projects to the image direction `(sin r, -cos r)` (u right, v down).
#[derive(Debug, Clone, Copy)]
pub struct Floor {
    /// Unit world-up vector expressed in the camera frame.
    pub up: DVec3,
    /// Height of the optical centre above the floor, metres.
    pub camera_height: f64,
}

impl Floor {
    /// `up = (cos p sin r, -cos p cos r, -sin p)`.
    pub fn from_mounting(height_m: f64, pitch_deg: f64, roll_deg: f64) -> Floor {
        let (sp, cp) = pitch_deg.to_radians().sin_cos();
        let (sr, cr) = roll_deg.to_radians().sin_cos();
        let (up, camera_height) = (DVec3::new(cp * sr, -cp * cr, -sp), height_m);
        Floor { up, camera_height }
    }

    /// Signed height of a camera-frame point above the floor.
    pub fn height_of(&self, p: DVec3) -> f64 {
        self.up.dot(p) + self.camera_height
    }

    /// Height above the floor of the lower ankle of COCO-17 `sites`.
    pub fn lower_ankle_height(&self, sites: &[DVec3; coco::NUM_KEYPOINTS]) -> f64 {
        let ankle = |k: usize| self.height_of(sites[k]);
        ankle(coco::LEFT_ANKLE).min(ankle(coco::RIGHT_ANKLE))
    }

    /// The point `t * ray`, `t > 0`, at the given height; None if the ray is
    /// parallel to the floor or the point lies behind the camera.
    pub fn intersect(&self, ray: DVec3, height: f64) -> Option<DVec3> {
        let denom = self.up.dot(ray);
        let t = (height - self.camera_height) / denom;
        (denom.abs() > 1e-12 && t > 0.0).then(|| ray * t)
    }

    /// The rotation `R` with `world = R * cam` into a right-handed world frame
    /// (OpenGL convention): x right and y up, z horizontal pointing back from
    /// the scene towards the camera. Rows are those axes in camera coordinates.
    pub fn camera_to_world(&self) -> DMat3 {
        let y = self.up.normalize();
        let forward = (DVec3::Z - y * y.z).try_normalize().unwrap_or(DVec3::Z);
        let x = forward.cross(y);
        DMat3::from_cols(x, y, -forward).transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Distortion as D;

    fn from_toml(extra: &str) -> Camera {
        let text = format!("width = 640\nheight = 480\n{extra}");
        Camera::from_config(&toml::from_str::<CameraConfig>(&text).unwrap())
    }

    fn cam(distortion: Distortion, f: f64) -> Camera {
        let base = Camera::pinhole(640, 480, f, f * 1.01, 322.0, 237.0);
        Camera { distortion, ..base }
    }

    fn close2(a: DVec2, b: DVec2, tol: f64) {
        assert!((a - b).length() < tol, "{a} vs {b}");
    }

    #[test]
    fn from_config_pinhole_hfov_and_coeffs() {
        let c = from_toml("fx = 500.0\nfy = 510.0\ncx = 321.0\ncy = 239.0");
        assert_eq!((c.fx, c.fy, c.cx, c.cy), (500.0, 510.0, 321.0, 239.0));
        assert!(c.distortion == D::None && c.floor.is_none());
        let c = from_toml("hfov_deg = 90.0");
        assert!((c.fx - 320.0).abs() < 1e-9 && (c.fy - 320.0).abs() < 1e-9);
        assert_eq!((c.cx, c.cy), (320.0, 240.0));
        let c = from_toml("hfov_deg = 60.0");
        assert!((c.fx - 320.0 * 3f64.sqrt()).abs() < 1e-9); // 320 / tan 30deg
        let d = |m: &str, k: &str| {
            let text = format!("distortion = {{ model = \"{m}\", coeffs = [{k}] }}");
            from_toml(&text).distortion
        };
        let want = D::opencv([1.0, 2.0, 3.0, 4.0, 0.0]);
        assert_eq!(d("opencv", "1, 2, 3, 4"), want);
        let want = D::opencv([1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(d("opencv", "1, 2, 3, 4, 5"), want);
        assert_eq!(d("fisheye", "1, 2, 3, 4"), D::fisheye([1.0, 2.0, 3.0, 4.0]));
        let f = from_toml("height_m = 2.5\npitch_deg = 30").floor.unwrap();
        assert_eq!(f.camera_height, 2.5);
        assert!(f
            .up
            .abs_diff_eq(DVec3::new(0.0, -(3f64.sqrt()) / 2.0, -0.5), 1e-12));
    }

    /// Raw grid over the whole image: undistort then distort gives it back;
    /// the same grid as ideal pixels: distort then undistort gives it back.
    fn round_trip(d: Distortion, f: f64, tol: f64) {
        let c = cam(d, f);
        let mut worst: f64 = 0.0;
        for (i, j) in (0..=64).flat_map(|i| (0..=48).map(move |j| (i, j))) {
            let p = DVec2::new(i as f64 * 10.0, j as f64 * 10.0).min(DVec2::new(639.99, 479.99));
            let ideal = c.undistort(p);
            assert!(ideal.is_finite(), "{p} -> {ideal}");
            worst = worst.max((c.distort(ideal) - p).length());
            worst = worst.max((c.undistort(c.distort(p)) - p).length());
        }
        assert!(worst < tol, "{:?}: worst error {worst} px", c.distortion);
    }

    #[test]
    fn distort_undistort_round_trip() {
        let none = cam(D::None, 500.0);
        let p = DVec2::new(12.5, 470.25);
        assert_eq!((none.distort(p), none.undistort(p)), (p, p));
        round_trip(D::opencv([-0.1, 0.02, 1e-3, -5e-4, 0.001]), 500.0, 1e-6);
        round_trip(D::fisheye([0.02, 0.005, 0.0, 0.0]), 400.0, 1e-6);
        // Strong wide-angle: corners reach normalised radius ~1.1 / ~1.3.
        round_trip(D::opencv([-0.3, 0.1, 1e-3, 1e-3, 0.0]), 380.0, 1e-3);
        for k1 in [-0.05, 0.0, 0.05, 0.1] {
            round_trip(D::fisheye([k1, 0.01, -0.002, 5e-4]), 300.0, 1e-3);
        }
    }

    #[test]
    fn undistort_is_finite_without_preimage() {
        for d in [
            D::opencv([-0.6, 0.0, 0.0, 0.0, 0.0]),
            D::opencv([-0.3, 0.1, 0.01, 0.01, 0.0]),
            D::fisheye([-0.3, 0.0, 0.0, 0.0]),
        ] {
            let c = cam(d, 300.0);
            for p in [DVec2::new(-5e3, 3.0), DVec2::new(1e9, -1e9), DVec2::ZERO] {
                assert!(c.undistort(p).is_finite(), "{d:?} {p}");
            }
        }
    }

    #[test]
    fn distortion_matches_hand_computed_values() {
        let mut c = Camera::pinhole(640, 480, 500.0, 500.0, 320.0, 240.0);
        // OpenCV at ideal (420, 340): x = y = 0.2, r2 = 0.08,
        // radial = 1 + 0.1*0.08 + 0.01*0.0064 + 0.001*0.000512 = 1.008064512,
        // xd = 0.2*radial + 2*0.001*0.04 + 0.002*(0.08 + 0.08) = 0.2020129024,
        // yd = 0.2*radial + 0.001*(0.08 + 0.08) + 2*0.002*0.04 = 0.2019329024.
        c.distortion = D::opencv([0.1, 0.01, 0.001, 0.002, 0.001]);
        let raw = c.distort(DVec2::new(420.0, 340.0));
        close2(raw, DVec2::new(421.0064512, 340.9664512), 1e-9);
        // Fisheye at ideal (620, 640): x = 0.6, y = 0.8, r = 1, theta = pi/4,
        // t^2 = 0.61685027507, t^4 = 0.38050426185, t^6 = 0.23471415859,
        // t^8 = 0.14478349329; poly = 1 + 0.1 t^2 + 0.01 t^4 + 0.001 t^6
        // + 0.0001 t^8 = 1.06573926263, theta_d = 0.83702965953,
        // raw = (320 + 500*0.6*theta_d, 240 + 500*0.8*theta_d).
        c.distortion = D::fisheye([0.1, 0.01, 0.001, 0.0001]);
        let raw = c.distort(DVec2::new(620.0, 640.0));
        close2(raw, DVec2::new(571.10889786, 574.81186381), 1e-7);
        close2(c.undistort(raw), DVec2::new(620.0, 640.0), 1e-9);
    }

    #[test]
    fn distort_jacobian_matches_finite_differences() {
        let mut c = Camera::pinhole(640, 480, 300.0, 320.0, 320.0, 240.0);
        let h = 1e-4;
        for d in [
            D::None,
            D::opencv([-0.28, 0.08, 5e-4, -3e-4, 0.001]),
            D::fisheye([0.05, 0.01, -0.002, 5e-4]),
        ] {
            c.distortion = d;
            for (u, v) in [(320.0, 240.0), (20.0, 30.0), (600.0, 400.0), (321.0, 100.0)] {
                let p = DVec2::new(u, v);
                let j = c.distort_jacobian(p);
                for (axis, e) in [DVec2::X, DVec2::Y].into_iter().enumerate() {
                    let fd = (c.distort(p + e * h) - c.distort(p - e * h)) / (2.0 * h);
                    close2(fd, j.col(axis), 1e-6);
                }
            }
        }
    }

    #[test]
    fn project_jacobian_matches_finite_differences() {
        let c = Camera::pinhole(640, 480, 500.0, 520.0, 320.0, 240.0);
        let h = 1e-6;
        for (x, y, z) in [(0.3, -0.2, 2.0), (-1.0, 0.7, 4.5), (0.0, 0.0, 1.0)] {
            let p = DVec3::new(x, y, z);
            let (px, [du, dv]) = c.project_jacobian(p);
            assert_eq!(px, c.project(p));
            for (axis, e) in [DVec3::X, DVec3::Y, DVec3::Z].into_iter().enumerate() {
                let fd = (c.project(p + e * h) - c.project(p - e * h)) / (2.0 * h);
                let tol = 1e-5 * (1.0 + fd.length());
                close2(fd, DVec2::new(du[axis], dv[axis]), tol);
            }
        }
    }

    #[test]
    fn ray_then_project_returns_the_pixel() {
        let c = Camera::pinhole(640, 480, 500.0, 520.0, 310.0, 250.0);
        for (u, v) in [(0.0, 0.0), (639.0, 479.0), (100.5, 400.2)] {
            let px = DVec2::new(u, v);
            let r = c.ray(px);
            assert!((r.length() - 1.0).abs() < 1e-12 && r.z > 0.0);
            close2(c.project(r * 3.0), px, 1e-9);
        }
        assert!(c.in_image(DVec2::new(0.0, 479.9)) && !c.in_image(DVec2::new(640.0, 10.0)));
        assert!(!c.in_image(DVec2::new(-0.1, 10.0)) && !c.in_image(DVec2::NAN));
    }

    #[test]
    fn floor_mounting_and_intersection() {
        let f = Floor::from_mounting(2.0, 20.0, 0.0);
        let (sp, cp) = 20f64.to_radians().sin_cos();
        assert!(f.up.abs_diff_eq(DVec3::new(0.0, -cp, -sp), 1e-12));
        // Positive roll: world-up leans towards +u (scene rotated clockwise).
        let rolled = Floor::from_mounting(2.0, 0.0, 10.0);
        assert!(rolled.up.x > 0.0 && (rolled.up.length() - 1.0).abs() < 1e-12);
        let c = Camera::pinhole(640, 480, 500.0, 500.0, 320.0, 240.0);
        let ray = c.ray(DVec2::new(400.0, 420.0));
        for h in [0.0, 0.9, 1.7] {
            let x = f.intersect(ray, h).expect("hits");
            assert!((f.height_of(x) - h).abs() < 1e-9, "{h}");
            assert!(x.normalize().cross(ray).length() < 1e-12 && x.dot(ray) > 0.0);
        }
        assert_eq!(f.height_of(DVec3::ZERO), 2.0);
        // Parallel to the floor, and an upward ray that would meet it behind.
        assert!(f.intersect(DVec3::X, 0.0).is_none() && f.intersect(f.up, 0.0).is_none());
    }

    #[test]
    fn camera_to_world_axes() {
        let level = Floor::from_mounting(1.5, 0.0, 0.0).camera_to_world();
        assert!(level.abs_diff_eq(DMat3::from_diagonal(DVec3::new(1.0, -1.0, -1.0)), 1e-12));
        for (pitch, roll) in [(25.0, 0.0), (-10.0, 15.0), (40.0, -30.0)] {
            let f = Floor::from_mounting(2.2, pitch, roll);
            let r = f.camera_to_world();
            assert!((r * f.up).abs_diff_eq(DVec3::Y, 1e-12));
            assert!((r * r.transpose()).abs_diff_eq(DMat3::IDENTITY, 1e-12));
            assert!((r.determinant() - 1.0).abs() < 1e-12); // a proper rotation
            assert!((r * DVec3::X).x > 0.0 && (r * DVec3::Z).z < 0.0);
            if pitch > 0.0 {
                // Optical axis hits the floor straight ahead: world y = 0, x = 0.
                let hit = f.intersect(DVec3::Z, 0.0).expect("looks down");
                let w = r * hit + DVec3::new(0.0, f.camera_height, 0.0);
                assert!(w.y.abs() < 1e-9 && w.x.abs() < 1e-9 && w.z < 0.0, "{w}");
            }
        }
    }
}
