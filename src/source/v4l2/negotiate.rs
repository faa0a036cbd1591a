//! Format negotiation without I/O: a camera described as plain data (its
//! formats, each with discrete or stepwise sizes and frame intervals) and the
//! options asked for give one mode (fourcc, size, frame interval), or one
//! sentence naming what the camera offers instead. The device shim fills the
//! same description from the driver, so the tests here run the code the
//! camera path runs.
//!
//! Design, the fallback order:
//! - Size: the exact `[camera]` size first, since the intrinsics are in its
//!   pixels. Failing that, a size of the same aspect ratio (the intrinsics
//!   scale exactly with it): the smallest one larger than asked, else the
//!   largest one smaller. Never another aspect ratio: that would need a crop
//!   the configuration does not describe.
//! - Format, with `auto`: the uncompressed ones (YUYV, then NV12) when they
//!   reach the frame rate asked at that size, as they cost no decoding and
//!   carry no compression artefacts; MJPEG when only it does (USB 2.0 cameras
//!   offer 720p and up at full rate only as MJPEG). When none reaches the
//!   rate, the fastest one (ties in that same order). A named format is that
//!   format or an error.
//! - Rate: the slowest interval that still reaches the rate asked (1 %
//!   tolerance, so 29.97 serves 30), else the fastest one offered. A size that
//!   lists no intervals keeps the rate asked and lets the driver decide.

use std::fmt;

/// A frame interval in seconds, `num / den`, as V4L2 gives it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Interval {
    pub num: u32,
    pub den: u32,
}

impl Interval {
    pub fn fps(self) -> f64 {
        if self.num == 0 {
            0.0
        } else {
            self.den as f64 / self.num as f64
        }
    }

    fn seconds(self) -> f64 {
        if self.den == 0 {
            f64::INFINITY
        } else {
            self.num as f64 / self.den as f64
        }
    }

    /// The interval of `fps` frames a second, exact for whole rates.
    fn of_fps(fps: f64) -> Interval {
        if fps.fract() == 0.0 && fps >= 1.0 && fps <= u32::MAX as f64 {
            return Interval {
                num: 1,
                den: fps as u32,
            };
        }
        Interval::of_seconds(1.0 / fps)
    }

    /// Seconds to a fraction in 100 ns units (UVC's), reduced.
    fn of_seconds(s: f64) -> Interval {
        let den = 10_000_000u32;
        let num = (s * den as f64).round().clamp(1.0, u32::MAX as f64) as u32;
        let g = gcd(num, den);
        Interval {
            num: num / g,
            den: den / g,
        }
    }
}

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 {
        a.max(1)
    } else {
        gcd(b, a % b)
    }
}

/// Frame sizes of a format, as VIDIOC_ENUM_FRAMESIZES gives them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Sizes {
    Discrete {
        width: u32,
        height: u32,
    },
    /// Also V4L2's "continuous" (steps of 1).
    Stepwise {
        min_width: u32,
        max_width: u32,
        step_width: u32,
        min_height: u32,
        max_height: u32,
        step_height: u32,
    },
}

impl Sizes {
    pub fn contains(&self, w: u32, h: u32) -> bool {
        match *self {
            Sizes::Discrete { width, height } => (width, height) == (w, h),
            Sizes::Stepwise {
                min_width,
                max_width,
                step_width,
                min_height,
                max_height,
                step_height,
            } => {
                let on = |v: u32, min: u32, max: u32, step: u32| {
                    (min..=max).contains(&v) && (v - min) % step.max(1) == 0
                };
                on(w, min_width, max_width, step_width)
                    && on(h, min_height, max_height, step_height)
            }
        }
    }
}

/// Frame intervals of one size, as VIDIOC_ENUM_FRAMEINTERVALS gives them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Intervals {
    Discrete(Interval),
    /// Also V4L2's "continuous".
    Stepwise {
        min: Interval,
        max: Interval,
        step: Interval,
    },
}

/// One size entry of a format with the intervals offered at it (for a
/// stepwise entry: at the size asked, or at its largest size).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SizeModes {
    pub size: Sizes,
    pub intervals: Vec<Intervals>,
}

/// One pixel format of a device.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FormatModes {
    pub fourcc: [u8; 4],
    /// The driver's description ("Motion-JPEG").
    pub description: String,
    pub sizes: Vec<SizeModes>,
}

/// What a capture device offers.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct DeviceDesc {
    pub formats: Vec<FormatModes>,
}

/// The pixel formats mocapd converts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pixel {
    Mjpeg,
    Yuyv,
    Nv12,
}

impl Pixel {
    /// The format a fourcc names; `JPEG` is MJPEG as some cameras spell it.
    pub fn of_fourcc(f: [u8; 4]) -> Option<Pixel> {
        match &f {
            b"MJPG" | b"JPEG" => Some(Pixel::Mjpeg),
            b"YUYV" => Some(Pixel::Yuyv),
            b"NV12" => Some(Pixel::Nv12),
            _ => None,
        }
    }
}

/// The format asked for in the config (`format = "auto"`, ...).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FormatPref {
    #[default]
    Auto,
    Mjpeg,
    Yuyv,
    Nv12,
}

impl FormatPref {
    fn order(self) -> &'static [Pixel] {
        match self {
            FormatPref::Auto => &[Pixel::Yuyv, Pixel::Nv12, Pixel::Mjpeg],
            FormatPref::Mjpeg => &[Pixel::Mjpeg],
            FormatPref::Yuyv => &[Pixel::Yuyv],
            FormatPref::Nv12 => &[Pixel::Nv12],
        }
    }
}

/// The mode chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mode {
    pub fourcc: [u8; 4],
    pub pixel: Pixel,
    pub width: u32,
    pub height: u32,
    /// None: the size lists no intervals; the driver keeps its own rate.
    pub interval: Option<Interval>,
    /// False when the size is a same-aspect fallback for the size asked.
    pub exact_size: bool,
}

impl Mode {
    /// Frames a second of the chosen interval (None: unknown).
    pub fn fps(&self) -> Option<f64> {
        self.interval.map(Interval::fps)
    }
}

pub fn fourcc_str(f: [u8; 4]) -> String {
    f.iter()
        .map(|&b| if b.is_ascii_graphic() { b as char } else { '?' })
        .collect::<String>()
        .trim_end()
        .to_string()
}

/// Best interval at one size for `fps` (non-positive or not finite: the
/// fastest). None when the size lists none.
fn best_interval(intervals: &[Intervals], fps: f64) -> Option<Interval> {
    let want = if fps.is_finite() && fps > 0.0 {
        fps
    } else {
        f64::INFINITY
    };
    let enough = |i: Interval| i.fps() >= want * 0.99;
    let mut best: Option<Interval> = None;
    let better = |new: Interval, old: Option<Interval>| match old {
        None => true,
        Some(old) => match (enough(new), enough(old)) {
            (true, true) => new.fps() < old.fps(),
            (true, false) => true,
            (false, true) => false,
            (false, false) => new.fps() > old.fps(),
        },
    };
    for iv in intervals {
        let cand = match *iv {
            Intervals::Discrete(i) => i,
            Intervals::Stepwise { min, max, .. } => {
                // min is the shortest interval (fastest rate). Inside the
                // range the rate asked is set as it is: drivers round it to
                // their own step.
                let t = 1.0 / want;
                if t < min.seconds() {
                    min
                } else if t > max.seconds() {
                    max
                } else {
                    Interval::of_fps(want)
                }
            }
        };
        if cand.num > 0 && cand.den > 0 && better(cand, best) {
            best = Some(cand);
        }
    }
    best
}

/// Chooses a mode for `width` x `height` at `fps` frames a second; the error
/// is one sentence naming what the device offers.
pub fn negotiate(
    desc: &DeviceDesc,
    pref: FormatPref,
    width: u32,
    height: u32,
    fps: f64,
) -> Result<Mode, String> {
    let order = pref.order();
    let usable: Vec<(&FormatModes, Pixel)> = order
        .iter()
        .flat_map(|&p| {
            desc.formats
                .iter()
                .filter(move |f| Pixel::of_fourcc(f.fourcc) == Some(p))
                .map(move |f| (f, p))
        })
        .collect();
    if usable.is_empty() {
        let wanted = match pref {
            FormatPref::Auto => "none of MJPEG, YUYV or NV12 (the formats mocapd converts)".into(),
            _ => format!("no {}", fourcc_str(fourcc_of(order[0]))),
        };
        return Err(format!(
            "the camera offers {wanted}; it offers {}",
            list_formats(desc)
        ));
    }
    let want_fps = if fps.is_finite() && fps > 0.0 {
        fps
    } else {
        f64::INFINITY
    };
    // Candidate sizes: the exact one, else same-aspect ones in fallback order.
    let mut sizes: Vec<(u32, u32)> = vec![(width, height)];
    let mut same_aspect: Vec<(u32, u32)> = usable
        .iter()
        .flat_map(|(f, _)| f.sizes.iter())
        .filter_map(|s| match s.size {
            Sizes::Discrete {
                width: w,
                height: h,
            } if (w as u64) * (height as u64) == (h as u64) * (width as u64)
                && (w, h) != (width, height) =>
            {
                Some((w, h))
            }
            _ => None,
        })
        .collect();
    same_aspect.sort_by_key(|&(w, _)| (w < width, if w > width { w } else { u32::MAX - w }));
    same_aspect.dedup();
    sizes.extend(same_aspect);
    for (w, h) in sizes {
        // (mode, reaches the rate, fps) for each usable format at this size.
        let mut best: Option<(Mode, bool, f64)> = None;
        for &(f, pixel) in &usable {
            let Some(entry) = f.sizes.iter().find(|s| s.size.contains(w, h)) else {
                continue;
            };
            let interval = best_interval(&entry.intervals, fps);
            let got = interval.map_or(want_fps, Interval::fps);
            let reaches = interval.is_none() || got >= want_fps * 0.99;
            let mode = Mode {
                fourcc: f.fourcc,
                pixel,
                width: w,
                height: h,
                interval: interval
                    .or_else(|| want_fps.is_finite().then(|| Interval::of_fps(want_fps))),
                exact_size: (w, h) == (width, height),
            };
            let take = match best {
                None => true,
                // Earlier formats win ties; a later one wins only by reaching
                // the rate where the earlier does not, or by being faster when
                // neither does.
                Some((_, b_reaches, b_fps)) => !b_reaches && (reaches || got > b_fps),
            };
            if take {
                best = Some((mode, reaches, got));
            }
        }
        if let Some((mode, _, _)) = best {
            return Ok(mode);
        }
    }
    Err(format!(
        "the camera offers no {width}x{height} mode (nor one of that aspect ratio) in {}; it offers {}",
        usable
            .iter()
            .map(|(f, _)| fourcc_str(f.fourcc))
            .collect::<Vec<_>>()
            .join(", "),
        list_formats(desc)
    ))
}

fn fourcc_of(p: Pixel) -> [u8; 4] {
    match p {
        Pixel::Mjpeg => *b"MJPG",
        Pixel::Yuyv => *b"YUYV",
        Pixel::Nv12 => *b"NV12",
    }
}

/// "MJPG 1280x720, 640x480; YUYV 640x480" (or "no formats").
fn list_formats(desc: &DeviceDesc) -> String {
    if desc.formats.is_empty() {
        return "no formats at all".into();
    }
    desc.formats
        .iter()
        .map(|f| {
            let sizes: Vec<String> = f.sizes.iter().map(|s| s.size.to_string()).collect();
            if sizes.is_empty() {
                fourcc_str(f.fourcc)
            } else {
                format!("{} {}", fourcc_str(f.fourcc), sizes.join(", "))
            }
        })
        .collect::<Vec<_>>()
        .join("; ")
}

impl fmt::Display for Sizes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Sizes::Discrete { width, height } => write!(f, "{width}x{height}"),
            Sizes::Stepwise {
                min_width,
                max_width,
                step_width,
                min_height,
                max_height,
                step_height,
            } => write!(
                f,
                "{min_width}x{min_height} to {max_width}x{max_height} in steps of {step_width}x{step_height}"
            ),
        }
    }
}

impl fmt::Display for Intervals {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let r = |i: Interval| {
            let v = i.fps();
            if (v - v.round()).abs() < 0.005 {
                format!("{}", v.round())
            } else {
                format!("{v:.2}")
            }
        };
        match *self {
            Intervals::Discrete(i) => write!(f, "{}", r(i)),
            Intervals::Stepwise { min, max, .. } => write!(f, "{} to {}", r(max), r(min)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn iv(num: u32, den: u32) -> Intervals {
        Intervals::Discrete(Interval { num, den })
    }

    fn size(width: u32, height: u32, fps: &[u32]) -> SizeModes {
        SizeModes {
            size: Sizes::Discrete { width, height },
            intervals: fps.iter().map(|&f| iv(1, f)).collect(),
        }
    }

    fn format(fourcc: &[u8; 4], sizes: Vec<SizeModes>) -> FormatModes {
        FormatModes {
            fourcc: *fourcc,
            description: String::from_utf8_lossy(fourcc).into_owned(),
            sizes,
        }
    }

    /// A USB 2.0 webcam in the manner of a Logitech C920: YUYV fast only at
    /// small sizes, MJPEG at 30 fps up to 1080p, H.264 we do not read.
    fn webcam() -> DeviceDesc {
        DeviceDesc {
            formats: vec![
                format(
                    b"YUYV",
                    vec![
                        size(640, 480, &[30, 15]),
                        size(1280, 720, &[10, 5]),
                        size(1920, 1080, &[5]),
                    ],
                ),
                format(
                    b"MJPG",
                    vec![
                        size(640, 480, &[30, 15]),
                        size(1280, 720, &[30, 24, 15]),
                        size(1600, 1200, &[15]),
                        size(1920, 1080, &[30]),
                    ],
                ),
                format(b"H264", vec![size(1920, 1080, &[30])]),
            ],
        }
    }

    /// A CSI bridge: NV12 only, any even size up to 5 MP, any rate 2..=90.
    fn csi() -> DeviceDesc {
        DeviceDesc {
            formats: vec![format(
                b"NV12",
                vec![SizeModes {
                    size: Sizes::Stepwise {
                        min_width: 32,
                        max_width: 2592,
                        step_width: 2,
                        min_height: 32,
                        max_height: 1944,
                        step_height: 2,
                    },
                    intervals: vec![Intervals::Stepwise {
                        min: Interval { num: 1, den: 90 },
                        max: Interval { num: 1, den: 2 },
                        step: Interval {
                            num: 1,
                            den: 10_000_000,
                        },
                    }],
                }],
            )],
        }
    }

    fn pick(d: &DeviceDesc, pref: FormatPref, w: u32, h: u32, fps: f64) -> Mode {
        negotiate(d, pref, w, h, fps).unwrap_or_else(|e| panic!("{e}"))
    }

    fn what(m: &Mode) -> (String, u32, u32, Option<(u32, u32)>, bool) {
        (
            fourcc_str(m.fourcc),
            m.width,
            m.height,
            m.interval.map(|i| (i.num, i.den)),
            m.exact_size,
        )
    }

    #[test]
    fn auto_prefers_raw_formats_and_takes_mjpeg_when_the_rate_needs_it() {
        let d = webcam();
        let m = pick(&d, FormatPref::Auto, 640, 480, 30.0);
        assert_eq!(what(&m), ("YUYV".into(), 640, 480, Some((1, 30)), true));
        assert_eq!(m.pixel, Pixel::Yuyv);
        // YUYV tops out at 10 fps at 720p: MJPEG reaches 30.
        let m = pick(&d, FormatPref::Auto, 1280, 720, 30.0);
        assert_eq!(what(&m), ("MJPG".into(), 1280, 720, Some((1, 30)), true));
        // 10 fps asked: YUYV reaches it and wins.
        let m = pick(&d, FormatPref::Auto, 1280, 720, 10.0);
        assert_eq!(what(&m), ("YUYV".into(), 1280, 720, Some((1, 10)), true));
        // 20 fps asked: the slowest interval that reaches it (24), not 30.
        let m = pick(&d, FormatPref::Auto, 1280, 720, 20.0);
        assert_eq!(what(&m), ("MJPG".into(), 1280, 720, Some((1, 24)), true));
        // Nothing reaches 60: the fastest mode, MJPEG's 30.
        let m = pick(&d, FormatPref::Auto, 1280, 720, 60.0);
        assert_eq!(what(&m), ("MJPG".into(), 1280, 720, Some((1, 30)), true));
        // Raw formats tie at the rate: YUYV before NV12.
        let mut both = webcam();
        both.formats
            .push(format(b"NV12", vec![size(640, 480, &[30])]));
        assert_eq!(
            pick(&both, FormatPref::Auto, 640, 480, 30.0).pixel,
            Pixel::Yuyv
        );
    }

    #[test]
    fn a_named_format_is_kept_or_refused_with_what_the_camera_offers() {
        let d = webcam();
        let m = pick(&d, FormatPref::Mjpeg, 640, 480, 30.0);
        assert_eq!(what(&m), ("MJPG".into(), 640, 480, Some((1, 30)), true));
        // YUYV at 1080p: only 5 fps, kept because the format was named.
        let m = pick(&d, FormatPref::Yuyv, 1920, 1080, 30.0);
        assert_eq!(what(&m), ("YUYV".into(), 1920, 1080, Some((1, 5)), true));
        let e = negotiate(&d, FormatPref::Nv12, 640, 480, 30.0).unwrap_err();
        assert!(
            e.starts_with("the camera offers no NV12; it offers YUYV 640x480"),
            "{e}"
        );
        assert!(
            e.contains("MJPG 640x480, 1280x720") && e.contains("H264 1920x1080"),
            "{e}"
        );
    }

    #[test]
    fn sizes_fall_back_to_the_same_aspect_ratio_only() {
        let d = webcam();
        // 1024x768 (4:3) is not offered: 1600x1200 is the smallest larger 4:3.
        let m = pick(&d, FormatPref::Auto, 1024, 768, 15.0);
        assert_eq!(what(&m), ("MJPG".into(), 1600, 1200, Some((1, 15)), false));
        // 320x240 (4:3): nothing smaller, nothing between: 640x480, raw.
        let m = pick(&d, FormatPref::Auto, 320, 240, 30.0);
        assert_eq!(what(&m), ("YUYV".into(), 640, 480, Some((1, 30)), false));
        // 2560x1440 (16:9): only smaller ones, the largest first.
        let m = pick(&d, FormatPref::Auto, 2560, 1440, 30.0);
        assert_eq!(what(&m), ("MJPG".into(), 1920, 1080, Some((1, 30)), false));
        // 800x500 (16:10) has no size of its aspect ratio: one sentence.
        let e = negotiate(&d, FormatPref::Auto, 800, 500, 30.0).unwrap_err();
        assert!(
            e.starts_with("the camera offers no 800x500 mode (nor one of that aspect ratio) in YUYV, MJPG; it offers YUYV 640x480, 1280x720, 1920x1080; MJPG"),
            "{e}"
        );
    }

    #[test]
    fn stepwise_sizes_and_rates() {
        let d = csi();
        let m = pick(&d, FormatPref::Auto, 1280, 720, 30.0);
        assert_eq!(what(&m), ("NV12".into(), 1280, 720, Some((1, 30)), true));
        // A fractional rate inside the range: 100 ns units, reduced.
        let m = pick(&d, FormatPref::Nv12, 640, 480, 12.5);
        assert_eq!(m.interval, Some(Interval { num: 2, den: 25 }));
        // Faster than the sensor: clamped to its fastest.
        let m = pick(&d, FormatPref::Auto, 640, 480, 200.0);
        assert_eq!(m.interval, Some(Interval { num: 1, den: 90 }));
        // Non-positive: the fastest.
        assert_eq!(pick(&d, FormatPref::Auto, 640, 480, 0.0).fps(), Some(90.0));
        // Off the step grid (odd width): no exact size, no discrete fallback.
        let e = negotiate(&d, FormatPref::Auto, 641, 480, 30.0).unwrap_err();
        assert!(
            e.contains("no 641x480 mode") && e.contains("32x32 to 2592x1944 in steps of 2x2"),
            "{e}"
        );
    }

    #[test]
    fn rates_tolerate_ntsc_and_unlisted_intervals() {
        let ntsc = DeviceDesc {
            formats: vec![format(
                b"YUYV",
                vec![SizeModes {
                    size: Sizes::Discrete {
                        width: 640,
                        height: 480,
                    },
                    intervals: vec![iv(1001, 30000), iv(1, 15)],
                }],
            )],
        };
        let m = pick(&ntsc, FormatPref::Auto, 640, 480, 30.0);
        assert_eq!(
            m.interval,
            Some(Interval {
                num: 1001,
                den: 30000
            })
        );
        // A size without listed intervals keeps the rate asked.
        let bare = DeviceDesc {
            formats: vec![format(b"MJPG", vec![size(640, 480, &[])])],
        };
        assert_eq!(
            pick(&bare, FormatPref::Auto, 640, 480, 25.0).interval,
            Some(Interval { num: 1, den: 25 })
        );
        assert_eq!(pick(&bare, FormatPref::Auto, 640, 480, 0.0).interval, None);
    }

    #[test]
    fn cameras_without_a_usable_format() {
        let d = DeviceDesc {
            formats: vec![
                format(b"H264", vec![size(1920, 1080, &[30])]),
                format(b"GREY", vec![]),
            ],
        };
        let e = negotiate(&d, FormatPref::Auto, 1920, 1080, 30.0).unwrap_err();
        assert_eq!(
            e,
            "the camera offers none of MJPEG, YUYV or NV12 (the formats mocapd converts); it offers H264 1920x1080; GREY"
        );
        let e = negotiate(&DeviceDesc::default(), FormatPref::Mjpeg, 640, 480, 30.0).unwrap_err();
        assert_eq!(e, "the camera offers no MJPG; it offers no formats at all");
        assert_eq!(Pixel::of_fourcc(*b"JPEG"), Some(Pixel::Mjpeg));
    }

    #[test]
    fn format_names_deserialize_lowercase() {
        #[derive(serde::Deserialize)]
        struct T {
            f: Vec<FormatPref>,
        }
        let t: T = toml::from_str(r#"f = ["auto", "mjpeg", "yuyv", "nv12"]"#).unwrap();
        assert_eq!(
            t.f,
            [
                FormatPref::Auto,
                FormatPref::Mjpeg,
                FormatPref::Yuyv,
                FormatPref::Nv12
            ]
        );
        assert!(toml::from_str::<T>(r#"f = ["MJPEG"]"#).is_err());
    }
}
