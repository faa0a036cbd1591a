//! YUV4MPEG2 (`.y4m`) streams from a file or a pipe (ffmpeg `-f yuv4mpegpipe`,
//! GStreamer `y4menc`): header parsing, 8-bit 4:2:0 / 4:2:2 / 4:4:4 / mono,
//! frames converted to RGB.
//!
//! Design: written by hand (the format is a text header and raw planes)
//! because the `y4m` crate reports a frame cut short as a clean end of
//! stream, and a truncated input must be reported with its frame number.

use super::pixel::{yuv_to_rgb, Chroma};
use super::{Frame, FrameSource, SourceError};
use std::io::{BufRead, ErrorKind};

const MAGIC: &[u8] = b"YUV4MPEG2";
/// Largest frame side accepted (protects against absurd headers).
const MAX_SIDE: usize = 16384;

#[derive(Debug)]
pub struct Y4mSource<R> {
    input: R,
    uri: String,
    width: usize,
    height: usize,
    chroma: Chroma,
    full_range: bool,
    fps: f64,
    /// The header's `F` as integers (30 fps when it has none).
    rate: (u64, u64),
    index: u64,
    line: Vec<u8>,
    planes: Vec<u8>,
}

impl<R: BufRead> Y4mSource<R> {
    /// Reads and checks the stream header.
    pub fn new(mut input: R, uri: &str) -> Result<Self, SourceError> {
        let bad = |message: String| SourceError::BadData {
            uri: uri.to_string(),
            message,
        };
        let mut line = Vec::new();
        input
            .read_until(b'\n', &mut line)
            .map_err(|source| SourceError::Io {
                uri: uri.to_string(),
                source,
            })?;
        if !line.starts_with(MAGIC) || line.last() != Some(&b'\n') {
            return Err(bad(
                "not a YUV4MPEG2 stream (the header must start with \"YUV4MPEG2 \")".into(),
            ));
        }
        let text = String::from_utf8_lossy(&line[MAGIC.len()..line.len() - 1]).into_owned();
        let (mut w, mut h, mut fps, mut chroma, mut full_range) = (0, 0, 30.0, Chroma::C420, false);
        let mut rate = (30, 1);
        for field in text.split_ascii_whitespace() {
            let (tag, value) = field.split_at(1);
            match tag {
                "W" => w = value.parse().map_err(|_| bad(format!("bad width {field:?} in the header")))?,
                "H" => h = value.parse().map_err(|_| bad(format!("bad height {field:?} in the header")))?,
                "F" => {
                    fps = parse_rate(value).ok_or_else(|| bad(format!("bad frame rate {field:?} in the header")))?;
                    rate = exact_rate(value).unwrap_or_else(|| super::rate_of(fps));
                }
                "C" => chroma = parse_chroma(value).ok_or_else(|| {
                    bad(format!(
                        "colour space {field:?} is not supported (8-bit C420jpeg, C420paldv, C420mpeg2, C420, C422, C444 or Cmono; convert with ffmpeg -pix_fmt yuv420p)"
                    ))
                })?,
                "I" if value != "p" && value != "?" => {
                    return Err(bad(format!("interlaced streams ({field}) are not supported")));
                }
                "X" if value.eq_ignore_ascii_case("COLORRANGE=FULL") => full_range = true,
                _ => {}
            }
        }
        if w == 0 || h == 0 || w > MAX_SIDE || h > MAX_SIDE {
            return Err(bad(format!(
                "frame size {w}x{h} in the header is missing or out of range"
            )));
        }
        Ok(Y4mSource {
            input,
            uri: uri.to_string(),
            width: w,
            height: h,
            chroma,
            full_range,
            fps,
            rate,
            index: 0,
            line,
            planes: vec![0; chroma.frame_len(w, h)],
        })
    }

    pub fn size(&self) -> (u32, u32) {
        (self.width as u32, self.height as u32)
    }

    pub fn fps(&self) -> f64 {
        self.fps
    }

    fn bad(&self, message: String) -> SourceError {
        SourceError::BadData {
            uri: self.uri.clone(),
            message: format!("frame {}: {message}", self.index),
        }
    }
}

fn parse_rate(v: &str) -> Option<f64> {
    let (n, d) = v.split_once(':')?;
    let (n, d): (f64, f64) = (n.parse().ok()?, d.parse().ok()?);
    (n > 0.0 && d > 0.0 && (n / d).is_finite()).then(|| n / d)
}

/// `F30000:1001` as the integers it holds (None for decimals).
fn exact_rate(v: &str) -> Option<(u64, u64)> {
    let (n, d) = v.split_once(':')?;
    Some((n.parse().ok()?, d.parse().ok()?))
}

fn parse_chroma(v: &str) -> Option<Chroma> {
    Some(match v {
        "420jpeg" | "420paldv" | "420mpeg2" | "420" => Chroma::C420,
        "422" => Chroma::C422,
        "444" => Chroma::C444,
        "mono" => Chroma::Mono,
        _ => return None,
    })
}

impl<R: BufRead + Send> FrameSource for Y4mSource<R> {
    fn next_frame(&mut self, frame: &mut Frame) -> Result<bool, SourceError> {
        self.line.clear();
        let n = self
            .input
            .read_until(b'\n', &mut self.line)
            .map_err(|source| SourceError::Io {
                uri: self.uri.clone(),
                source,
            })?;
        if n == 0 {
            return Ok(false);
        }
        if !self.line.starts_with(b"FRAME") || self.line.last() != Some(&b'\n') {
            return Err(self.bad("corrupt stream: expected a FRAME header".into()));
        }
        match self.input.read_exact(&mut self.planes) {
            Ok(()) => {}
            Err(e) if e.kind() == ErrorKind::UnexpectedEof => {
                return Err(self.bad(format!(
                    "truncated: the stream ends inside the frame's {} bytes",
                    self.planes.len()
                )));
            }
            Err(source) => {
                return Err(SourceError::Io {
                    uri: self.uri.clone(),
                    source,
                })
            }
        }
        frame.index = self.index;
        frame.t = self.index as f64 / self.fps;
        frame.width = self.width as u32;
        frame.height = self.height as u32;
        yuv_to_rgb(
            &self.planes,
            self.width,
            self.height,
            self.chroma,
            self.full_range,
            &mut frame.rgb,
        );
        self.index += 1;
        Ok(true)
    }

    fn rate(&self) -> Option<(u64, u64)> {
        Some(self.rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stream(header: &str, frames: usize, frame_len: usize) -> Vec<u8> {
        let mut v = header.as_bytes().to_vec();
        for i in 0..frames {
            v.extend_from_slice(b"FRAME\n");
            v.extend(std::iter::repeat_n(16 + i as u8 * 100, frame_len));
        }
        v
    }

    fn read_all(bytes: &[u8]) -> Result<Vec<Frame>, SourceError> {
        let mut src = Y4mSource::new(bytes, "y4m:test")?;
        let mut out = Vec::new();
        let mut f = Frame::default();
        while src.next_frame(&mut f)? {
            out.push(f.clone());
        }
        Ok(out)
    }

    #[test]
    fn reads_420_frames_with_timing() {
        let bytes = stream(
            "YUV4MPEG2 W4 H2 F25:1 Ip A1:1 C420jpeg XYSCSS=420JPEG\n",
            2,
            8 + 2 * 2,
        );
        let src = Y4mSource::new(&bytes[..], "y4m:test").unwrap();
        assert_eq!((src.size(), src.fps()), ((4, 2), 25.0));
        assert_eq!(src.rate(), Some((25, 1)));
        let ntsc = Y4mSource::new(&b"YUV4MPEG2 W4 H2 F30000:1001\n"[..], "y4m:t").unwrap();
        assert_eq!(ntsc.rate(), Some((30000, 1001)));
        let decimal = Y4mSource::new(&b"YUV4MPEG2 W4 H2 F29.97:1\n"[..], "y4m:t").unwrap();
        assert_eq!(decimal.rate(), Some((29970, 1000)));
        let frames = read_all(&bytes).unwrap();
        assert_eq!(frames.len(), 2);
        assert_eq!((frames[1].index, frames[1].t), (1, 0.04));
        assert_eq!(frames[0].rgb.len(), 4 * 2 * 3);
        assert_eq!(frames[0].rgb[0], 0, "Y=16 and a low Cr give no red");
    }

    #[test]
    fn bad_streams_name_the_fault_and_the_frame() {
        let msg = |b: &[u8]| read_all(b).unwrap_err().to_string();
        assert!(msg(b"RIFF....").contains("not a YUV4MPEG2 stream"));
        let e = msg(b"YUV4MPEG2 W4 H2 F30:1 C420p10\n");
        assert!(e.contains("C420p10") && e.contains("not supported"), "{e}");
        assert!(msg(b"YUV4MPEG2 H2 F30:1\n").contains("frame size 0x2"));
        assert!(msg(b"YUV4MPEG2 W4 H2 It\n").contains("interlaced"));
        let mut cut = stream("YUV4MPEG2 W4 H2 C444\n", 3, 24);
        cut.truncate(cut.len() - 5);
        let e = msg(&cut);
        assert!(e.contains("frame 2") && e.contains("truncated"), "{e}");
        let mut junk = stream("YUV4MPEG2 W4 H2 C444\n", 1, 24);
        junk.extend_from_slice(b"GARBAGE\n");
        let e = msg(&junk);
        assert!(e.contains("frame 1") && e.contains("FRAME header"), "{e}");
    }
}
