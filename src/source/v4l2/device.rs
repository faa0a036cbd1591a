//! The thin shim over the `v4l` crate: open a capture node, describe it as
//! the plain data `negotiate` works on, set the chosen format and rate, and
//! stream through mmap buffers with a poll timeout. Everything that decides
//! lives in the I/O-free modules beside this one; this file only talks to
//! the driver and names the device in every error.
//!
//! Not run here: the machine has no /dev/video* (see mod.rs).

use super::negotiate::{DeviceDesc, FormatModes, Interval, Intervals, Mode, SizeModes, Sizes};
use std::io;
use std::path::Path;
use v4l::buffer::Type;
use v4l::capability::Flags as CapFlags;
use v4l::format::Quantization;
use v4l::frameinterval::FrameIntervalEnum;
use v4l::framesize::FrameSizeEnum;
use v4l::io::mmap::Stream;
use v4l::io::traits::{CaptureStream, Stream as _};
use v4l::video::capture::Parameters;
use v4l::video::Capture;
use v4l::{Device, Format, FourCC, Fraction};

/// The driver's identity of a node.
#[derive(Debug, Clone, Default)]
pub struct Identity {
    pub driver: String,
    pub card: String,
    pub bus: String,
    /// Video capture with streaming I/O (false for a UVC metadata node).
    pub capture: bool,
}

pub fn open_device(path: &Path) -> io::Result<(Device, Identity)> {
    let dev = Device::with_path(path)?;
    let caps = dev.query_caps()?;
    let id = Identity {
        capture: caps.capabilities.contains(CapFlags::VIDEO_CAPTURE)
            && caps.capabilities.contains(CapFlags::STREAMING),
        driver: caps.driver,
        card: caps.card,
        bus: caps.bus,
    };
    Ok((dev, id))
}

fn interval(f: Fraction) -> Interval {
    Interval {
        num: f.numerator,
        den: f.denominator,
    }
}

/// Reads the formats, sizes and intervals; a stepwise size range lists its
/// intervals at `want` when it holds that size, else at its largest size.
/// A query the driver refuses leaves that list empty.
pub fn describe(dev: &Device, want: Option<(u32, u32)>) -> io::Result<DeviceDesc> {
    let mut desc = DeviceDesc::default();
    for f in dev.enum_formats()? {
        let mut sizes = Vec::new();
        for fs in dev.enum_framesizes(f.fourcc).unwrap_or_default() {
            let (size, (w, h)) = match fs.size {
                FrameSizeEnum::Discrete(d) => (
                    Sizes::Discrete {
                        width: d.width,
                        height: d.height,
                    },
                    (d.width, d.height),
                ),
                FrameSizeEnum::Stepwise(s) => {
                    let size = Sizes::Stepwise {
                        min_width: s.min_width,
                        max_width: s.max_width,
                        step_width: s.step_width,
                        min_height: s.min_height,
                        max_height: s.max_height,
                        step_height: s.step_height,
                    };
                    let at = want
                        .filter(|&(w, h)| size.contains(w, h))
                        .unwrap_or((s.max_width, s.max_height));
                    (size, at)
                }
            };
            let intervals = dev
                .enum_frameintervals(f.fourcc, w, h)
                .unwrap_or_default()
                .into_iter()
                .map(|fi| match fi.interval {
                    FrameIntervalEnum::Discrete(d) => Intervals::Discrete(interval(d)),
                    FrameIntervalEnum::Stepwise(s) => Intervals::Stepwise {
                        min: interval(s.min),
                        max: interval(s.max),
                        step: interval(s.step),
                    },
                })
                .collect();
            sizes.push(SizeModes { size, intervals });
        }
        desc.formats.push(FormatModes {
            fourcc: f.fourcc.repr,
            description: f.description,
            sizes,
        });
    }
    Ok(desc)
}

/// What the driver settled on.
#[derive(Debug, Clone, Copy)]
pub struct Applied {
    pub stride: usize,
    pub full_range: bool,
    /// The interval the driver reports after setting it (None: not settable).
    pub interval: Option<Interval>,
}

/// Why the format could not be set.
pub enum ApplyError {
    /// The ioctl failed (busy, gone, ...).
    Io(io::Error),
    /// The driver set something else than asked: the sentence.
    Refused(String),
}

/// Sets format and rate.
pub fn apply(dev: &Device, mode: &Mode) -> Result<Applied, ApplyError> {
    let asked = Format::new(mode.width, mode.height, FourCC::new(&mode.fourcc));
    let got = dev.set_format(&asked).map_err(ApplyError::Io)?;
    if (got.width, got.height, got.fourcc.repr) != (mode.width, mode.height, mode.fourcc) {
        return Err(ApplyError::Refused(format!(
            "asked for {}, the driver set {} {}x{}",
            describe_mode(mode),
            super::negotiate::fourcc_str(got.fourcc.repr),
            got.width,
            got.height
        )));
    }
    // A driver without VIDIOC_S_PARM keeps its own rate.
    let interval = match mode.interval {
        Some(iv) => dev
            .set_params(&Parameters::new(Fraction::new(iv.num, iv.den)))
            .ok()
            .map(|p| interval(p.interval)),
        None => None,
    };
    Ok(Applied {
        stride: got.stride as usize,
        full_range: matches!(got.quantization, Quantization::FullRange),
        interval,
    })
}

pub fn describe_mode(mode: &Mode) -> String {
    let fps = mode
        .fps()
        .map_or(String::new(), |f| format!(" at {f:.2} fps"));
    format!(
        "{} {}x{}{fps}",
        super::negotiate::fourcc_str(mode.fourcc),
        mode.width,
        mode.height
    )
}

/// One dequeued buffer: its bytes in use, the driver timestamp in seconds
/// (None when the driver gives none) and whether the driver flagged it bad.
pub struct Buffer<'a> {
    pub data: &'a [u8],
    pub timestamp: Option<f64>,
    pub error: bool,
}

/// An mmap stream; started on the first `next`.
pub struct MmapCapture {
    stream: Option<Stream<'static>>,
}

impl MmapCapture {
    pub fn new(dev: &Device, buffers: u32, timeout: std::time::Duration) -> io::Result<Self> {
        let mut stream = Stream::with_buffers(dev, Type::VideoCapture, buffers)?;
        stream.set_timeout(timeout);
        Ok(MmapCapture {
            stream: Some(stream),
        })
    }

    pub fn set_timeout(&mut self, timeout: std::time::Duration) {
        if let Some(s) = self.stream.as_mut() {
            s.set_timeout(timeout);
        }
    }

    /// The next filled buffer (the previous one goes back to the driver). A
    /// poll that times out is `ErrorKind::TimedOut`.
    pub fn next(&mut self) -> io::Result<Buffer<'_>> {
        let stream = self.stream.as_mut().expect("stream present until drop");
        let (data, meta) = CaptureStream::next(stream)?;
        let used = (meta.bytesused as usize).min(data.len());
        let ts = meta.timestamp.sec as f64 + meta.timestamp.usec as f64 * 1e-6;
        Ok(Buffer {
            data: &data[..used],
            timestamp: (ts > 0.0).then_some(ts),
            error: meta.flags.contains(v4l::buffer::Flags::ERROR),
        })
    }
}

impl Drop for MmapCapture {
    fn drop(&mut self) {
        // v4l's stream panics in its own drop when STREAMOFF fails with
        // anything but ENODEV; stop it here first and, should that fail
        // otherwise, leak the mappings rather than panic the capture thread.
        if let Some(mut stream) = self.stream.take() {
            match stream.stop() {
                Ok(()) => {}
                Err(e) if e.raw_os_error() == Some(libc::ENODEV) => {}
                Err(e) => {
                    tracing::warn!(cause = %e, "cannot stop the camera stream; leaving its buffers mapped");
                    std::mem::forget(stream);
                }
            }
        }
    }
}
