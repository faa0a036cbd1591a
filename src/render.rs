//! `mocapd render`: what mocapd sees, drawn over the frames of a source, as
//! PNG snapshots in a folder or as one YUV4MPEG2 stream (a `.y4m` file or
//! stdout; `y4m_out`) to watch with ffplay or encode with ffmpeg. Per frame:
//! the floor grid from the mounting config (0.5 m squares, so a wrong
//! `height_m` or `pitch_deg` shows as a grid that does not lie on the
//! floor), the detector's 2D keypoints (small white dots), and each fitted
//! 3D skeleton reprojected through the camera model (bones and joints in a
//! colour per id, the id in digits above the head). An installer checks a
//! camera's calibration with it: the reprojected skeleton should cover the
//! person and the grid the floor.
//!
//! The drawing primitives (a line, a disc, 3x5 digits) are a few lines
//! each, written here rather than pulling in an imaging crate for them.

use crate::camera::Camera;
use crate::coco::*;
use crate::config::Config;
use crate::detect::Detector;
use crate::error::Error;
use crate::formats::{DetPerson, PoseFrame};
use crate::source::{self, Frame};
use crate::stage::Stage;
use glam::{DVec2, DVec3};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

mod y4m_out;

/// The COCO-17 bones drawn between reprojected joints.
pub const BONES: [(usize, usize); 16] = [
    (LEFT_EAR, LEFT_EYE),
    (LEFT_EYE, NOSE),
    (NOSE, RIGHT_EYE),
    (RIGHT_EYE, RIGHT_EAR),
    (LEFT_SHOULDER, RIGHT_SHOULDER),
    (LEFT_SHOULDER, LEFT_ELBOW),
    (LEFT_ELBOW, LEFT_WRIST),
    (RIGHT_SHOULDER, RIGHT_ELBOW),
    (RIGHT_ELBOW, RIGHT_WRIST),
    (LEFT_SHOULDER, LEFT_HIP),
    (RIGHT_SHOULDER, RIGHT_HIP),
    (LEFT_HIP, RIGHT_HIP),
    (LEFT_HIP, LEFT_KNEE),
    (LEFT_KNEE, LEFT_ANKLE),
    (RIGHT_HIP, RIGHT_KNEE),
    (RIGHT_KNEE, RIGHT_ANKLE),
];

const PALETTE: [[u8; 3]; 6] = [
    [255, 64, 64],
    [64, 200, 255],
    [255, 200, 0],
    [120, 255, 80],
    [255, 80, 255],
    [255, 140, 40],
];
const GRID: [u8; 3] = [150, 150, 150];
const DETECTION: [u8; 3] = [255, 255, 255];

/// The colour of a track id.
pub fn colour(id: u32) -> [u8; 3] {
    PALETTE[id as usize % PALETTE.len()]
}

/// What was drawn into one frame (for the summary and the tests).
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Drawn {
    pub grid_segments: usize,
    pub detections: usize,
    pub skeletons: usize,
}

/// An RGB image to draw on.
pub struct Canvas<'a> {
    pub width: u32,
    pub height: u32,
    pub rgb: &'a mut [u8],
}

impl Canvas<'_> {
    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && x < i64::from(self.width) && y < i64::from(self.height) {
            let i = 3 * (y as usize * self.width as usize + x as usize);
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    /// A line from `a` to `b` (Bresenham), `w` pixels thick; false when it
    /// misses the image (or is not finite).
    pub fn line(&mut self, a: DVec2, b: DVec2, w: i64, c: [u8; 3]) -> bool {
        let lim = 4.0 * f64::from(self.width.max(self.height));
        if !(a.is_finite() && b.is_finite())
            || a.abs().max_element() > lim
            || b.abs().max_element() > lim
        {
            return false;
        }
        let (mut x, mut y) = (a.x.round() as i64, a.y.round() as i64);
        let (x1, y1) = (b.x.round() as i64, b.y.round() as i64);
        let (dx, dy) = ((x1 - x).abs(), -(y1 - y).abs());
        let (sx, sy) = ((x1 - x).signum(), (y1 - y).signum());
        let mut err = dx + dy;
        let mut hit = false;
        loop {
            for oy in -(w / 2)..=(w - 1) / 2 {
                for ox in -(w / 2)..=(w - 1) / 2 {
                    hit |= self.inside(x + ox, y + oy);
                    self.put(x + ox, y + oy, c);
                }
            }
            if x == x1 && y == y1 {
                return hit;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    fn inside(&self, x: i64, y: i64) -> bool {
        x >= 0 && y >= 0 && x < i64::from(self.width) && y < i64::from(self.height)
    }

    pub fn disc(&mut self, p: DVec2, r: i64, c: [u8; 3]) {
        if !p.is_finite() {
            return;
        }
        let (cx, cy) = (p.x.round() as i64, p.y.round() as i64);
        for y in -r..=r {
            for x in -r..=r {
                if x * x + y * y <= r * r {
                    self.put(cx + x, cy + y, c);
                }
            }
        }
    }

    /// `n` in 3x5-pixel digits scaled by `s`, its top-left corner at `p`.
    pub fn number(&mut self, p: DVec2, n: u32, s: i64, c: [u8; 3]) {
        const DIGITS: [u16; 10] = [
            0o75557, 0o26227, 0o71747, 0o71717, 0o55711, 0o74717, 0o74757, 0o71111, 0o75757,
            0o75717,
        ];
        let (x0, y0) = (p.x.round() as i64, p.y.round() as i64);
        for (k, d) in n.to_string().bytes().enumerate() {
            let bits = DIGITS[usize::from(d - b'0')];
            for row in 0..5 {
                let line = (bits >> (3 * (4 - row))) & 0o7;
                for col in 0..3 {
                    if line & (4 >> col) != 0 {
                        for yy in 0..s {
                            for xx in 0..s {
                                let x = x0 + (k as i64 * 4 + col) * s + xx;
                                self.put(x, y0 + row * s + yy, c);
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The floor grid (0.5 m squares, 3 m either side, 0.5 to 10 m ahead);
/// the segments that land in the image.
pub fn floor_grid(cv: &mut Canvas<'_>, cam: &Camera) -> usize {
    let Some(floor) = cam.floor else { return 0 };
    // world = R cam, so cam = R^T world; the floor is world y = -height.
    let to_cam = floor.camera_to_world().transpose();
    let h = floor.camera_height;
    let point = |x: f64, z: f64| to_cam * DVec3::new(x, -h, -z);
    let mut drawn = 0;
    let mut seg = |cv: &mut Canvas<'_>, a: DVec3, b: DVec3| {
        if a.z > 0.2 && b.z > 0.2 && cv.line(cam.project_raw(a), cam.project_raw(b), 1, GRID) {
            drawn += 1;
        }
    };
    let xs: Vec<f64> = (-6..=6).map(|i| f64::from(i) * 0.5).collect();
    let zs: Vec<f64> = (1..=20).map(|i| f64::from(i) * 0.5).collect();
    for &x in &xs {
        for w in zs.windows(2) {
            seg(cv, point(x, w[0]), point(x, w[1]));
        }
    }
    for &z in &zs {
        for w in xs.windows(2) {
            seg(cv, point(w[0], z), point(w[1], z));
        }
    }
    drawn
}

/// Draws one frame's detections and fitted skeletons (and the grid).
pub fn draw(cv: &mut Canvas<'_>, cam: &Camera, dets: &[DetPerson], poses: &PoseFrame) -> Drawn {
    let mut d = Drawn {
        grid_segments: floor_grid(cv, cam),
        ..Drawn::default()
    };
    for p in dets {
        for k in &p.keypoints {
            if k[2] >= 0.1 {
                cv.disc(DVec2::new(k[0], k[1]), 1, DETECTION);
            }
        }
        d.detections += 1;
    }
    for person in &poses.persons {
        let c = colour(person.id);
        let joints: Vec<DVec2> = (person.keypoints3d.iter())
            .map(|j| cam.project_raw(DVec3::from_array(*j)))
            .collect();
        let mut any = false;
        for &(a, b) in &BONES {
            any |= cv.line(joints[a], joints[b], 2, c);
        }
        for j in &joints {
            cv.disc(*j, 2, c);
        }
        if any {
            d.skeletons += 1;
        }
        let top = joints.iter().fold(f64::INFINITY, |m, j| m.min(j.y));
        cv.number(
            DVec2::new(joints[NOSE].x - 4.0, top - 14.0),
            person.id,
            2,
            c,
        );
    }
    d
}

/// Where `mocapd render` puts the drawn frames (`--out`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Output {
    /// A folder (created) of frame_000123.png files.
    Pngs(PathBuf),
    /// One YUV4MPEG2 stream in a file (its folder must exist).
    Y4m(PathBuf),
    /// That stream on stdout (`-`).
    Stdout,
}

impl Output {
    /// `-` is stdout, a path ending in `.y4m` a stream file, anything else
    /// a folder of PNGs.
    pub fn from_arg(arg: &Path) -> Output {
        let bytes = arg.as_os_str().as_encoded_bytes();
        if bytes == b"-" {
            Output::Stdout
        } else if bytes.len() >= 4 && bytes[bytes.len() - 4..].eq_ignore_ascii_case(b".y4m") {
            Output::Y4m(arg.to_path_buf())
        } else {
            Output::Pngs(arg.to_path_buf())
        }
    }

    /// For messages: the path, or `<stdout>`.
    pub fn name(&self) -> String {
        match self {
            Output::Pngs(p) | Output::Y4m(p) => p.display().to_string(),
            Output::Stdout => "<stdout>".into(),
        }
    }
}

/// An open output: a PNG folder or a Y4M stream.
enum Sink {
    Pngs(PathBuf),
    Y4m(y4m_out::Y4mWriter<Box<dyn Write>>),
}

impl Sink {
    /// Creates the folder, or the stream with its header (`w` x `h`, `rate`
    /// frames per second as a fraction).
    fn open(out: &Output, w: u32, h: u32, rate: (u64, u64)) -> Result<Sink, Error> {
        let cannot = |e| Error::io(format!("render: cannot create {}", out.name()), e);
        let stream: Box<dyn Write> = match out {
            Output::Pngs(dir) => {
                std::fs::create_dir_all(dir).map_err(cannot)?;
                return Ok(Sink::Pngs(dir.clone()));
            }
            Output::Y4m(path) => {
                Box::new(BufWriter::new(std::fs::File::create(path).map_err(cannot)?))
            }
            Output::Stdout => Box::new(BufWriter::with_capacity(1 << 16, std::io::stdout().lock())),
        };
        let writer = y4m_out::Y4mWriter::new(stream, w, h, rate);
        Ok(Sink::Y4m(writer.map_err(|e| writing(out.name(), e))?))
    }

    fn frame(&mut self, frame: &Frame, out: &Output) -> Result<(), Error> {
        match self {
            Sink::Pngs(dir) => {
                let path = dir.join(format!("frame_{:06}.png", frame.index));
                image::save_buffer(
                    &path,
                    &frame.rgb,
                    frame.width,
                    frame.height,
                    image::ExtendedColorType::Rgb8,
                )
                .map_err(|e| writing(path.display(), std::io::Error::other(e)))
            }
            Sink::Y4m(w) => w.frame(&frame.rgb).map_err(|e| writing(out.name(), e)),
        }
    }

    fn finish(self, out: &Output) -> Result<(), Error> {
        match self {
            Sink::Pngs(_) => Ok(()),
            Sink::Y4m(w) => w.finish().map(drop).map_err(|e| writing(out.name(), e)),
        }
    }
}

fn writing(what: impl std::fmt::Display, e: std::io::Error) -> Error {
    Error::io(format!("render: writing {what}"), e)
}

/// `mocapd render`: every `every`-th frame of `uri` through the detector
/// and the stage, drawn, to `out`: one PNG per drawn frame, or one Y4M
/// stream at the source's rate divided by `every`.
pub fn run(cfg: &Config, uri: &str, out: &Output, every: u64) -> Result<(u64, Drawn), Error> {
    let fps = cfg.source.as_ref().map_or(30.0, |s| s.fps);
    let mut src = source::open(uri, fps)?;
    let cam = Camera::from_config(&cfg.camera);
    // Opened before the detector loads, so a wrong --out fails at once.
    let rate = src.rate().unwrap_or_else(|| source::rate_of(fps));
    let rate = y4m_out::stream_rate(rate, every);
    let mut sink = Sink::open(out, cam.width, cam.height, rate)?;
    let mut det = Detector::new(&cfg.detector)?;
    let mut stage = Stage::new(cfg);
    let (mut frame, mut persons) = (Frame::default(), Vec::new());
    let (mut written, mut total) = (0, Drawn::default());
    while src.next_frame(&mut frame)? {
        if (frame.width, frame.height) != (cam.width, cam.height) {
            return Err(Error::Config(crate::config::ConfigError::Invalid {
                path: uri.into(),
                problems: vec![format!(
                    "frames are {}x{} but [camera] width x height is {}x{}",
                    frame.width, frame.height, cam.width, cam.height
                )],
            }));
        }
        persons.clear();
        det.detect(&frame, &mut persons)?;
        let poses = stage.process(frame.index, frame.t, &persons).clone();
        if frame.index % every != 0 {
            continue;
        }
        let mut cv = Canvas {
            width: frame.width,
            height: frame.height,
            rgb: &mut frame.rgb,
        };
        let d = draw(&mut cv, &cam, &persons, &poses);
        total.grid_segments += d.grid_segments;
        total.detections += d.detections;
        total.skeletons += d.skeletons;
        sink.frame(&frame, out)?;
        written += 1;
    }
    sink.finish(out)?;
    Ok((written, total))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_and_digits_land_where_asked() {
        let mut px = vec![0u8; 3 * 20 * 10];
        let mut cv = Canvas {
            width: 20,
            height: 10,
            rgb: &mut px,
        };
        assert!(cv.line(DVec2::new(0.0, 0.0), DVec2::new(19.0, 9.0), 1, [9, 9, 9]));
        assert!(!cv.line(
            DVec2::new(-50.0, -5.0),
            DVec2::new(-40.0, -5.0),
            1,
            [9, 9, 9]
        ));
        assert!(!cv.line(DVec2::new(f64::NAN, 0.0), DVec2::ZERO, 1, [9, 9, 9]));
        let at = |px: &[u8], x: usize, y: usize| px[3 * (y * 20 + x)];
        assert_eq!((at(&px, 0, 0), at(&px, 19, 9), at(&px, 19, 0)), (9, 9, 0));
        let mut cv = Canvas {
            width: 20,
            height: 10,
            rgb: &mut px,
        };
        cv.number(DVec2::new(10.0, 2.0), 1, 1, [7, 7, 7]);
        // "1" is 010/110/010/010/111: its top-middle pixel is set, top-left not.
        assert_eq!((at(&px, 11, 2), at(&px, 10, 2), at(&px, 10, 6)), (7, 0, 7));
    }

    #[test]
    fn the_floor_grid_is_drawn_only_with_a_floor_plane() {
        let text = "[camera]\nwidth = 640\nheight = 480\nhfov_deg = 60.0\n";
        let mut px = vec![0u8; 3 * 640 * 480];
        let cam = Camera::from_config(&Config::from_toml(text, "t").unwrap().camera);
        let mut cv = Canvas {
            width: 640,
            height: 480,
            rgb: &mut px,
        };
        assert_eq!(floor_grid(&mut cv, &cam), 0);
        let with = format!("{text}height_m = 1.5\npitch_deg = 15.0\n");
        let cam = Camera::from_config(&Config::from_toml(&with, "t").unwrap().camera);
        let n = floor_grid(&mut cv, &cam);
        assert!(n > 100, "{n} segments");
        // The floor is below the horizon: the top rows stay black.
        assert!(px[..3 * 640 * 40].iter().all(|&b| b == 0));
        assert!(px[3 * 640 * 400..].iter().any(|&b| b != 0));
    }
}
