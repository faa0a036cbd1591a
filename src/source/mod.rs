//! Frames in: the sources named by a URI (interfaces.md): `y4m:PATH` or
//! `y4m:-` (a YUV4MPEG2 stream), `images:DIR` (the JPEG and PNG files of a
//! folder in name order), `v4l2:/dev/videoN` (a camera, `v4l2::open`, which
//! needs the camera size and format from the config).
//! Every source fills a caller-owned RGB frame, so buffers are reused.

pub mod images;
pub mod pixel;
pub mod v4l2;
pub mod y4m;

use std::path::Path;

/// One RGB8 frame (interleaved, row-major, no padding).
#[derive(Debug, Clone, Default)]
pub struct Frame {
    /// 0-based index in the stream.
    pub index: u64,
    /// Seconds since the first frame.
    pub t: f64,
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

/// Why frames could not be read; each names the source and, where it
/// applies, the frame.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    #[error("{uri}: {message}")]
    Unsupported { uri: String, message: String },
    #[error("{uri}: {message}")]
    BadData { uri: String, message: String },
    #[error("{uri}: {source}")]
    Io { uri: String, source: std::io::Error },
    /// A live source (a camera) stopped delivering: unplugged, stalled or
    /// reset. The daemon logs "camera lost", retries with backoff and
    /// resumes; it is never fatal for a live source.
    #[error("{uri}: camera lost: {message}")]
    Lost { uri: String, message: String },
}

/// A stream of frames; `Send` so the daemon's capture thread can own it.
pub trait FrameSource: Send {
    /// Reads the next frame into `frame`; false at the end of the stream.
    fn next_frame(&mut self, frame: &mut Frame) -> Result<bool, SourceError>;

    /// Frames the source read but could not deliver (a camera's damaged
    /// frames), so far.
    fn skipped_frames(&self) -> u64 {
        0
    }

    /// The frame rate as a fraction (frames, seconds), when the source has
    /// one: a Y4M header's `F` exactly (30000:1001), an image folder's fps.
    fn rate(&self) -> Option<(u64, u64)> {
        None
    }
}

/// `fps` as a fraction to a thousandth of a frame (29.97 is 29970:1000);
/// for rates that come as a decimal, not a Y4M `F` fraction.
pub fn rate_of(fps: f64) -> (u64, u64) {
    ((fps * 1000.0).round().max(1.0) as u64, 1000)
}

/// Opens the source named by `uri`; `fps` times an image folder's frames.
pub fn open(uri: &str, fps: f64) -> Result<Box<dyn FrameSource>, SourceError> {
    let unsupported = |message: String| SourceError::Unsupported {
        uri: uri.to_string(),
        message,
    };
    match uri.split_once(':') {
        Some(("y4m", "-")) => Ok(Box::new(y4m::Y4mSource::new(
            std::io::BufReader::new(std::io::stdin()),
            uri,
        )?)),
        Some(("y4m", path)) => {
            let f = std::fs::File::open(path).map_err(|source| SourceError::Io {
                uri: uri.to_string(),
                source,
            })?;
            Ok(Box::new(y4m::Y4mSource::new(
                std::io::BufReader::new(f),
                uri,
            )?))
        }
        Some(("images", dir)) => Ok(Box::new(images::ImageFolder::new(
            Path::new(dir),
            fps,
            uri,
        )?)),
        Some(("v4l2", _)) => Err(unsupported(
            "a V4L2 camera needs the [camera] size and [source] format of a config: it is opened by the daemon (source::v4l2::open), not here; use y4m: or images:".into(),
        )),
        _ => Err(unsupported(
            "not a source: use y4m:PATH, y4m:- (stdin), images:DIR or v4l2:/dev/videoN".into(),
        )),
    }
}
