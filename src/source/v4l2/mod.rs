//! The live camera source, `v4l2:/dev/videoN` (or a /dev/v4l/by-id link):
//! format negotiation from the config with fallbacks (`negotiate`), mmap
//! streaming with a fixed buffer count and a poll timeout (`device`, the
//! thin shim over the `v4l` crate), conversion of YUYV and NV12 (`pixel`)
//! and MJPEG (`mjpeg`, a real decoder) into the caller's RGB frame, driver
//! timestamps as `Frame.t`; and `probe`, the listing behind `mocapd probe`.
//!
//! Lost cameras: an unplugged, reset or stalled camera (no frame within the
//! stall timeout) makes `next_frame` return `SourceError::Lost`, once and
//! then on every later call; the source never retries by itself. The
//! daemon's capture thread logs "camera lost", drops the source and calls
//! `open` again with backoff until the camera is back, so the process never
//! restarts. An `open` that fails while the camera is away is an ordinary
//! `Io` error (no such device, busy): retryable for that loop, a clear
//! sentence at start-up.
//!
//! What runs here and what does not: this machine has no /dev/video*, so
//! `open`, streaming and the driver queries are compiled and type-checked
//! but not run. Negotiation, pixel conversion, MJPEG decoding, the frame
//! clock, error classification and the probe text are I/O-free and tested
//! below and beside.

mod device;
pub mod mjpeg;
pub mod negotiate;

pub use negotiate::{
    DeviceDesc, FormatModes, FormatPref, Interval, Intervals, Mode, Pixel, SizeModes, Sizes,
};

use super::pixel::{nv12_to_rgb, yuyv_to_rgb};
use super::{Frame, FrameSource, SourceError};
use device::{describe_mode, Applied, Identity, MmapCapture};
use mjpeg::MjpegDecoder;
use std::fmt::Write as _;
use std::io;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What to ask of the camera (`[source]` and `[camera]` of the config).
#[derive(Debug, Clone, PartialEq)]
pub struct V4l2Options {
    /// Device path (`/dev/video0`, a /dev/v4l/by-id link); empty: taken from
    /// the URI after `v4l2:`.
    pub device: String,
    pub format: FormatPref,
    pub width: u32,
    pub height: u32,
    /// Frame rate asked; non-positive: the fastest the mode offers.
    pub fps: f64,
    /// mmap buffers requested (the driver may grant another count); 0: 4.
    pub buffers: u32,
}

/// The first frame may take a while (exposure settling after STREAMON).
const FIRST_FRAME_TIMEOUT: Duration = Duration::from_secs(5);
/// Later frames: this long, or ten frame intervals if that is longer.
const STALL_TIMEOUT: Duration = Duration::from_secs(2);
/// Consecutive corrupt frames after which the camera counts as lost.
const MAX_BAD_RUN: u32 = 30;

/// A V4L2 camera streaming into RGB frames.
pub struct V4l2Source {
    uri: String,
    capture: MmapCapture,
    _device: v4l::Device,
    mode: Mode,
    applied: Applied,
    decoder: MjpegDecoder,
    clock: FrameClock,
    started: Instant,
    stall: Duration,
    index: u64,
    bad_run: u32,
    skipped: u64,
    lost: Option<String>,
}

impl V4l2Source {
    /// The mode negotiated (its size is the frames' size; `exact_size`
    /// false means a same-aspect fallback for the size asked).
    pub fn mode(&self) -> &Mode {
        &self.mode
    }
}

fn io_error(uri: &str, kind: io::ErrorKind, message: String) -> SourceError {
    SourceError::Io {
        uri: uri.to_string(),
        source: io::Error::new(kind, message),
    }
}

/// The device path canonicalised (a by-id link resolved), or a sentence.
fn resolve(uri: &str, device: &str) -> Result<PathBuf, SourceError> {
    std::fs::canonicalize(device).map_err(|e| {
        let message = if e.kind() == io::ErrorKind::NotFound {
            format!("no camera at {device} (unplugged? `mocapd probe` lists the cameras)")
        } else {
            format!("cannot open the camera {device}: {e}")
        };
        io_error(uri, e.kind(), message)
    })
}

/// One sentence for an error of `doing` on `device` during set-up.
fn setup_error(uri: &str, device: &str, doing: &str, e: io::Error) -> SourceError {
    let message = match e.raw_os_error() {
        Some(libc::EBUSY) => format!(
            "the camera {device} is busy: another program is streaming from it (`fuser {device}` names it)"
        ),
        Some(libc::EACCES) | Some(libc::EPERM) => format!(
            "permission denied on the camera {device}: run as a member of the `video` group"
        ),
        Some(libc::ENODEV) | Some(libc::ENXIO) | Some(libc::ENOENT) => {
            format!("the camera {device} went away while {doing}")
        }
        _ => format!("the camera {device} failed while {doing}: {e}"),
    };
    io_error(uri, e.kind(), message)
}

/// Opens and configures the camera; streaming starts with the first frame.
pub fn open(uri: &str, opts: &V4l2Options) -> Result<V4l2Source, SourceError> {
    let device = if opts.device.is_empty() {
        uri.strip_prefix("v4l2:").unwrap_or(uri)
    } else {
        &opts.device
    };
    let path = resolve(uri, device)?;
    let (dev, id) =
        device::open_device(&path).map_err(|e| setup_error(uri, device, "opening it", e))?;
    let name = node_name(device, &path, &id);
    if !id.capture {
        return Err(SourceError::Unsupported {
            uri: uri.into(),
            message: format!(
                "{name} is not a video capture device with streaming I/O (a UVC camera's second node carries metadata only; `mocapd probe` lists the capture nodes)"
            ),
        });
    }
    let desc = device::describe(&dev, Some((opts.width, opts.height)))
        .map_err(|e| setup_error(uri, device, "listing its formats", e))?;
    let mode = negotiate::negotiate(&desc, opts.format, opts.width, opts.height, opts.fps)
        .map_err(|m| SourceError::Unsupported {
            uri: uri.into(),
            message: format!("{name}: {m}"),
        })?;
    let applied = device::apply(&dev, &mode).map_err(|e| match e {
        device::ApplyError::Io(e) => setup_error(uri, device, "setting its format", e),
        device::ApplyError::Refused(m) => SourceError::Unsupported {
            uri: uri.into(),
            message: format!("{name}: {m}"),
        },
    })?;
    let buffers = if opts.buffers == 0 { 4 } else { opts.buffers };
    let capture = MmapCapture::new(&dev, buffers, FIRST_FRAME_TIMEOUT)
        .map_err(|e| setup_error(uri, device, "mapping its buffers", e))?;
    let rate = applied.interval.or(mode.interval);
    let stall = rate.map_or(STALL_TIMEOUT, |iv| {
        STALL_TIMEOUT.max(Duration::from_secs_f64(10.0 / iv.fps().max(0.1)))
    });
    if !mode.exact_size {
        tracing::warn!(
            camera = %name,
            asked = %format!("{}x{}", opts.width, opts.height),
            got = %format!("{}x{}", mode.width, mode.height),
            "the camera does not offer the size asked; using one of the same aspect ratio"
        );
    }
    tracing::info!(camera = %name, mode = %describe_mode(&mode), buffers, "camera opened");
    Ok(V4l2Source {
        uri: uri.to_string(),
        capture,
        _device: dev,
        mode,
        applied,
        decoder: MjpegDecoder::default(),
        clock: FrameClock::default(),
        started: Instant::now(),
        stall,
        index: 0,
        bad_run: 0,
        skipped: 0,
        lost: None,
    })
}

fn node_name(device: &str, path: &Path, id: &Identity) -> String {
    let shown = if Path::new(device) == path {
        device.to_string()
    } else {
        format!("{device} ({})", path.display())
    };
    if id.card.is_empty() {
        shown
    } else {
        format!("{shown} \"{}\"", id.card)
    }
}

/// Converts one buffer of `mode` into `rgb`; the error is a phrase.
fn convert(
    mode: &Mode,
    applied: &Applied,
    data: &[u8],
    decoder: &mut MjpegDecoder,
    rgb: &mut Vec<u8>,
) -> Result<(), String> {
    let (w, h) = (mode.width as usize, mode.height as usize);
    match mode.pixel {
        negotiate::Pixel::Mjpeg => decoder
            .decode(data, mode.width, mode.height, rgb)
            .map(|_| ())
            .map_err(|e| format!("corrupt MJPEG frame: {e}")),
        negotiate::Pixel::Yuyv => {
            let stride = applied.stride.max(w.div_ceil(2) * 4);
            yuyv_to_rgb(data, w, h, stride, applied.full_range, rgb).map_err(|e| e.to_string())
        }
        negotiate::Pixel::Nv12 => {
            let stride = applied.stride.max(w.div_ceil(2) * 2);
            nv12_to_rgb(data, w, h, stride, applied.full_range, rgb).map_err(|e| e.to_string())
        }
    }
}

/// Why streaming stopped, as the phrase after "camera lost: ".
fn lost_message(e: &io::Error, timeout: Duration) -> String {
    if e.kind() == io::ErrorKind::TimedOut {
        return format!(
            "no frame for {:.1} s: the camera stalled",
            timeout.as_secs_f64()
        );
    }
    match e.raw_os_error() {
        Some(libc::ENODEV) | Some(libc::ENXIO) | Some(libc::ENOENT) => {
            "the device is gone (unplugged?)".into()
        }
        Some(libc::EIO) => "I/O error on the device (a USB reset or a failing cable?)".into(),
        Some(libc::ENOSPC) => {
            "not enough USB bandwidth to stream (another camera on the same bus? MJPEG or a smaller size needs less)".into()
        }
        _ => format!("streaming failed: {e}"),
    }
}

impl FrameSource for V4l2Source {
    /// Frames the driver flagged as damaged or that did not decode.
    fn skipped_frames(&self) -> u64 {
        self.skipped
    }

    fn next_frame(&mut self, frame: &mut Frame) -> Result<bool, SourceError> {
        let lost = |message: String| SourceError::Lost {
            uri: self.uri.clone(),
            message,
        };
        if let Some(m) = &self.lost {
            return Err(lost(format!("{m} (open the source again)")));
        }
        loop {
            let timeout = if self.clock.started() {
                self.stall
            } else {
                FIRST_FRAME_TIMEOUT
            };
            let buf = match self.capture.next() {
                Ok(buf) => buf,
                Err(e) => {
                    let m = lost_message(&e, timeout);
                    self.lost = Some(m.clone());
                    return Err(lost(m));
                }
            };
            let host = self.started.elapsed().as_secs_f64();
            let result = if buf.error {
                Err("the driver flagged the buffer as damaged".to_string())
            } else {
                convert(
                    &self.mode,
                    &self.applied,
                    buf.data,
                    &mut self.decoder,
                    &mut frame.rgb,
                )
            };
            let timestamp = buf.timestamp;
            match result {
                Ok(()) => {
                    self.bad_run = 0;
                    frame.index = self.index;
                    frame.t = self.clock.stamp(timestamp, host);
                    frame.width = self.mode.width;
                    frame.height = self.mode.height;
                    self.index += 1;
                    if self.index == 1 {
                        self.capture.set_timeout(self.stall);
                    }
                    return Ok(true);
                }
                Err(m) => {
                    self.skipped += 1;
                    self.bad_run += 1;
                    let m = format!("frame {}: {m}", self.index);
                    if self.bad_run == 1 {
                        tracing::warn!(camera = %self.uri, cause = %m, "frame skipped");
                    }
                    if self.bad_run >= MAX_BAD_RUN {
                        let m = format!("{MAX_BAD_RUN} bad frames in a row; the last: {m}");
                        self.lost = Some(m.clone());
                        return Err(lost(m));
                    }
                }
            }
        }
    }
}

/// Frame times in seconds since the first frame: from the driver's
/// timestamps (CLOCK_MONOTONIC for UVC and most drivers), from the host's
/// monotonic clock for a driver that gives none; never decreasing.
#[derive(Debug, Default, Clone)]
pub struct FrameClock {
    first: Option<(Option<f64>, f64)>,
    last: f64,
}

impl FrameClock {
    pub fn started(&self) -> bool {
        self.first.is_some()
    }

    /// `driver`: the buffer's timestamp, seconds; `host`: now, seconds.
    pub fn stamp(&mut self, driver: Option<f64>, host: f64) -> f64 {
        let (d0, h0) = *self.first.get_or_insert((driver, host));
        let t = match (driver, d0) {
            (Some(d), Some(d0)) => d - d0,
            _ => host - h0,
        };
        self.last = t.max(self.last);
        self.last
    }
}

/// The /dev/video* nodes, in number order.
fn video_nodes() -> Vec<PathBuf> {
    let mut nodes: Vec<(u32, PathBuf)> = std::fs::read_dir("/dev")
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .filter_map(|e| {
                    let name = e.file_name().to_string_lossy().into_owned();
                    let n = name.strip_prefix("video")?.parse().ok()?;
                    Some((n, e.path()))
                })
                .collect()
        })
        .unwrap_or_default();
    nodes.sort();
    nodes.into_iter().map(|(_, p)| p).collect()
}

/// The stable names (/dev/v4l/by-id, by-path) pointing at `node`.
fn aliases(node: &Path) -> Vec<String> {
    let mut out = Vec::new();
    for dir in ["/dev/v4l/by-id", "/dev/v4l/by-path"] {
        let Ok(rd) = std::fs::read_dir(dir) else {
            continue;
        };
        let mut names: Vec<String> = rd
            .filter_map(|e| e.ok())
            .filter(|e| std::fs::canonicalize(e.path()).ok().as_deref() == Some(node))
            .map(|e| e.path().display().to_string())
            .collect();
        names.sort();
        out.extend(names);
    }
    out
}

/// What one node said to the probe.
#[derive(Debug, Clone)]
pub enum ProbedNode {
    /// It would not open (permission, busy, gone): the reason.
    Failed(String),
    /// Not a capture node (a UVC metadata node, an output device).
    NotCapture { driver: String, card: String },
    Capture {
        driver: String,
        card: String,
        bus: String,
        desc: DeviceDesc,
    },
}

/// Lists the cameras (or the one named): driver and card, formats, sizes
/// and rates. No cameras is a text saying so, not an error; a named device
/// that does not exist is.
pub fn probe(device: Option<&str>) -> Result<String, SourceError> {
    let nodes = match device {
        Some(d) => vec![resolve(&format!("v4l2:{d}"), d)?],
        None => video_nodes(),
    };
    if nodes.is_empty() {
        return Ok("no V4L2 devices found (no /dev/video*): is a camera plugged in and its driver loaded?\n".into());
    }
    let mut text = String::new();
    for node in nodes {
        let probed = match device::open_device(&node) {
            Err(e) => ProbedNode::Failed(e.to_string()),
            Ok((_, id)) if !id.capture => ProbedNode::NotCapture {
                driver: id.driver,
                card: id.card,
            },
            Ok((dev, id)) => match device::describe(&dev, None) {
                Ok(desc) => ProbedNode::Capture {
                    driver: id.driver,
                    card: id.card,
                    bus: id.bus,
                    desc,
                },
                Err(e) => ProbedNode::Failed(format!("cannot list its formats: {e}")),
            },
        };
        text.push_str(&probe_text(
            &node.display().to_string(),
            &aliases(&node),
            &probed,
        ));
    }
    Ok(text)
}

/// The probe's text for one node.
pub fn probe_text(node: &str, aliases: &[String], probed: &ProbedNode) -> String {
    let mut t = String::new();
    let _ = writeln!(t, "{node}");
    for a in aliases {
        let _ = writeln!(t, "  also {a}");
    }
    match probed {
        ProbedNode::Failed(why) => {
            let _ = writeln!(t, "  cannot open: {why}");
        }
        ProbedNode::NotCapture { driver, card } => {
            let _ = writeln!(t, "  {card} ({driver}): not a video capture node");
        }
        ProbedNode::Capture {
            driver,
            card,
            bus,
            desc,
        } => {
            let _ = writeln!(t, "  {card} ({driver}, {bus})");
            if desc.formats.is_empty() {
                let _ = writeln!(t, "  no formats listed");
            }
            for f in &desc.formats {
                let use_as = match negotiate::Pixel::of_fourcc(f.fourcc) {
                    Some(negotiate::Pixel::Mjpeg) => "format = \"mjpeg\"",
                    Some(negotiate::Pixel::Yuyv) => "format = \"yuyv\"",
                    Some(negotiate::Pixel::Nv12) => "format = \"nv12\"",
                    None => "not supported by mocapd",
                };
                let _ = writeln!(
                    t,
                    "  {} ({}): {use_as}",
                    negotiate::fourcc_str(f.fourcc),
                    f.description
                );
                for s in &f.sizes {
                    let rates: Vec<String> = s.intervals.iter().map(|i| i.to_string()).collect();
                    let rates = if rates.is_empty() {
                        "rates not listed".to_string()
                    } else {
                        format!("{} fps", rates.join(", "))
                    };
                    let _ = writeln!(t, "    {}: {rates}", s.size);
                }
            }
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_times_come_from_the_driver_relative_to_the_first_frame() {
        let mut c = FrameClock::default();
        assert!(!c.started());
        assert_eq!(c.stamp(Some(1000.5), 3.0), 0.0);
        assert!(c.started());
        assert!((c.stamp(Some(1000.54), 9.0) - 0.04).abs() < 1e-9);
        // A timestamp that steps back never makes time run backwards.
        assert!((c.stamp(Some(1000.52), 9.1) - 0.04).abs() < 1e-9);
        // A driver without timestamps: the host's monotonic clock.
        let mut h = FrameClock::default();
        assert_eq!(h.stamp(None, 2.0), 0.0);
        assert!((h.stamp(None, 2.25) - 0.25).abs() < 1e-12);
    }

    #[test]
    fn streaming_errors_read_as_lost_cameras() {
        let t = Duration::from_secs(2);
        let timed_out = io::Error::new(io::ErrorKind::TimedOut, "VIDIOC_DQBUF");
        assert_eq!(
            lost_message(&timed_out, t),
            "no frame for 2.0 s: the camera stalled"
        );
        let gone = io::Error::from_raw_os_error(libc::ENODEV);
        assert_eq!(lost_message(&gone, t), "the device is gone (unplugged?)");
        let eio = io::Error::from_raw_os_error(libc::EIO);
        assert!(lost_message(&eio, t).starts_with("I/O error on the device"));
        let bandwidth = io::Error::from_raw_os_error(libc::ENOSPC);
        assert!(lost_message(&bandwidth, t).starts_with("not enough USB bandwidth"));
        let other = io::Error::from_raw_os_error(libc::EINVAL);
        assert!(lost_message(&other, t).starts_with("streaming failed: Invalid argument"));
        let e = SourceError::Lost {
            uri: "v4l2:/dev/video0".into(),
            message: lost_message(&gone, t),
        };
        assert_eq!(
            e.to_string(),
            "v4l2:/dev/video0: camera lost: the device is gone (unplugged?)"
        );
    }

    #[test]
    fn setup_errors_name_the_device_in_one_sentence() {
        let uri = "v4l2:/dev/video0";
        let busy = setup_error(
            uri,
            "/dev/video0",
            "setting its format",
            io::Error::from_raw_os_error(libc::EBUSY),
        );
        assert_eq!(
            busy.to_string(),
            "v4l2:/dev/video0: the camera /dev/video0 is busy: another program is streaming from it (`fuser /dev/video0` names it)"
        );
        let denied = setup_error(
            uri,
            "/dev/video0",
            "opening it",
            io::Error::from_raw_os_error(libc::EACCES),
        );
        assert!(denied.to_string().contains("`video` group"), "{denied}");
    }

    #[test]
    fn opening_what_is_not_a_camera_is_an_error_not_a_panic() {
        let opts = V4l2Options {
            device: String::new(),
            format: FormatPref::Auto,
            width: 640,
            height: 480,
            fps: 30.0,
            buffers: 4,
        };
        let e = open("v4l2:/dev/video-mocapd-none", &opts).err().unwrap();
        assert!(matches!(e, SourceError::Io { .. }));
        assert_eq!(
            e.to_string(),
            "v4l2:/dev/video-mocapd-none: no camera at /dev/video-mocapd-none (unplugged? `mocapd probe` lists the cameras)"
        );
        // /dev/null opens but answers no V4L2 ioctl: the driver query fails.
        let e = open("v4l2:/dev/null", &opts).err().unwrap();
        let m = e.to_string();
        assert!(
            m.starts_with("v4l2:/dev/null: the camera /dev/null failed while opening it"),
            "{m}"
        );
        // The device in the options wins over the URI.
        let named = V4l2Options {
            device: "/dev/v4l/by-id/usb-none-video-index0".into(),
            ..opts
        };
        let e = open("v4l2:/dev/video0", &named).err().unwrap();
        assert!(
            e.to_string()
                .contains("no camera at /dev/v4l/by-id/usb-none-video-index0"),
            "{e}"
        );
        assert!(probe(Some("/dev/video-mocapd-none")).is_err());
    }

    #[test]
    fn probe_lists_what_this_machine_has() {
        let text = probe(None).unwrap();
        if video_nodes().is_empty() {
            assert!(text.starts_with("no V4L2 devices found"), "{text}");
        } else {
            assert!(text.starts_with("/dev/video"), "{text}");
        }
    }

    #[test]
    fn probe_text_shows_formats_sizes_rates_and_stable_names() {
        let desc = DeviceDesc {
            formats: vec![
                FormatModes {
                    fourcc: *b"MJPG",
                    description: "Motion-JPEG".into(),
                    sizes: vec![SizeModes {
                        size: Sizes::Discrete {
                            width: 1280,
                            height: 720,
                        },
                        intervals: vec![
                            Intervals::Discrete(Interval { num: 1, den: 30 }),
                            Intervals::Discrete(Interval { num: 2, den: 15 }),
                        ],
                    }],
                },
                FormatModes {
                    fourcc: *b"H264",
                    description: "H.264".into(),
                    sizes: vec![SizeModes {
                        size: Sizes::Discrete {
                            width: 1920,
                            height: 1080,
                        },
                        intervals: vec![],
                    }],
                },
            ],
        };
        let node = ProbedNode::Capture {
            driver: "uvcvideo".into(),
            card: "HD Pro Webcam C920".into(),
            bus: "usb-0000:00:14.0-1".into(),
            desc,
        };
        let alias = ["/dev/v4l/by-id/usb-046d_HD_Pro_Webcam_C920-video-index0".to_string()];
        assert_eq!(
            probe_text("/dev/video0", &alias, &node),
            "/dev/video0\n  also /dev/v4l/by-id/usb-046d_HD_Pro_Webcam_C920-video-index0\n  \
             HD Pro Webcam C920 (uvcvideo, usb-0000:00:14.0-1)\n  \
             MJPG (Motion-JPEG): format = \"mjpeg\"\n    1280x720: 30, 7.50 fps\n  \
             H264 (H.264): not supported by mocapd\n    1920x1080: rates not listed\n"
        );
        let meta = ProbedNode::NotCapture {
            driver: "uvcvideo".into(),
            card: "HD Pro Webcam C920".into(),
        };
        assert!(probe_text("/dev/video1", &[], &meta).ends_with("not a video capture node\n"));
        let failed = ProbedNode::Failed("Permission denied (os error 13)".into());
        assert_eq!(
            probe_text("/dev/video2", &[], &failed),
            "/dev/video2\n  cannot open: Permission denied (os error 13)\n"
        );
    }

    #[test]
    fn buffers_convert_by_the_negotiated_format() {
        let mode = |pixel, width, height| Mode {
            fourcc: *b"XXXX",
            pixel,
            width,
            height,
            interval: None,
            exact_size: true,
        };
        let applied = Applied {
            stride: 0,
            full_range: false,
            interval: None,
        };
        let mut dec = MjpegDecoder::default();
        let mut rgb = Vec::new();
        // A driver reporting no stride: rows are packed.
        convert(
            &mode(Pixel::Yuyv, 2, 1),
            &applied,
            &[235, 128, 16, 128],
            &mut dec,
            &mut rgb,
        )
        .unwrap();
        assert_eq!(rgb, [255, 255, 255, 0, 0, 0]);
        convert(
            &mode(Pixel::Nv12, 2, 2),
            &applied,
            &[16, 16, 235, 235, 128, 128],
            &mut dec,
            &mut rgb,
        )
        .unwrap();
        assert_eq!(rgb, [0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255]);
        let e = convert(
            &mode(Pixel::Nv12, 2, 2),
            &applied,
            &[16; 5],
            &mut dec,
            &mut rgb,
        )
        .unwrap_err();
        assert!(e.starts_with("NV12 buffer of 5 bytes"), "{e}");
        let jpeg = include_bytes!("../../../tests/data/carphone_f30_422.jpg");
        convert(
            &mode(Pixel::Mjpeg, 176, 144),
            &applied,
            jpeg,
            &mut dec,
            &mut rgb,
        )
        .unwrap();
        assert_eq!(rgb.len(), 176 * 144 * 3);
        let e = convert(
            &mode(Pixel::Mjpeg, 176, 144),
            &applied,
            &jpeg[100..],
            &mut dec,
            &mut rgb,
        )
        .unwrap_err();
        assert!(e.starts_with("corrupt MJPEG frame: not a JPEG"), "{e}");
    }
}
