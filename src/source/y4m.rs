//! YUV4MPEG2 (`.y4m`) streams from a file or a pipe (ffmpeg `-f yuv4mpegpipe`,
//! GStreamer `y4menc`): header parsing, 8-bit 4:2:0 / 4:2:2 / 4:4:4 / mono,
//! frames converted to RGB; damaged frames skipped with the stream
//! resynchronised at the next `FRAME` header.
//!
//! Design: written by hand (the format is a text header and raw planes)
//! because the `y4m` crate reports a frame cut short as a clean end of
//! stream, and a truncated input must be reported with its frame number.
//!
//! Y4M has no checksum, so damage shows only as lost framing: bytes where a
//! `FRAME` header should be (garbage, a broken header), or a frame short of
//! its size, whose planes then swallow the next header. The first is
//! mended by scanning to the next header, the second by finding a header
//! inside the planes just read (`memchr::memmem`) and reading on from
//! there. Either is logged and the lost frames counted (`skipped_frames`;
//! their numbers are skipped too, so time stays true). A stream that never
//! realigns (more than `MAX_CORRUPT` frames' worth of bytes without a good
//! frame: frames
//! of another size than the header says) is an error, as is one that ends
//! inside a frame.

use super::pixel::{yuv_to_rgb, Chroma};
use super::{Frame, FrameSource, SourceError};
use memchr::memmem;
use std::io::{BufRead, ErrorKind, Read};

const MAGIC: &[u8] = b"YUV4MPEG2";
/// Largest frame side accepted (protects against absurd headers).
const MAX_SIDE: usize = 16384;
/// The start of every frame.
const FRAME: &[u8] = b"FRAME";
/// Longest `FRAME` header line read (the tag and its parameters).
const MAX_FRAME_HEADER: u64 = 256;
/// Frames' worth of damaged bytes, or frames each after damage, in a row
/// after which the stream is given up as not matching its header.
const MAX_CORRUPT: usize = 8;

#[derive(Debug)]
pub struct Y4mSource<R> {
    input: Input<R>,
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
    /// Frames lost to damage so far.
    skipped: u64,
    /// Damaged bytes since the last good frame.
    damaged: usize,
    /// Good frames in a row that each came after damage.
    resyncs: usize,
    header: memmem::Finder<'static>,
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
            input: Input {
                inner: input,
                back: Vec::new(),
                pos: 0,
            },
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
            skipped: 0,
            damaged: 0,
            resyncs: 0,
            header: memmem::Finder::new(FRAME),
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

impl<R: BufRead> Y4mSource<R> {
    fn io(&self, source: std::io::Error) -> SourceError {
        SourceError::Io {
            uri: self.uri.clone(),
            source,
        }
    }

    /// A frame with its header, in bytes.
    fn frame_bytes(&self) -> usize {
        self.planes.len() + FRAME.len() + 1
    }

    /// Reads the next `FRAME` header line, scanning past damaged bytes;
    /// false at a clean end of the stream.
    fn frame_header(&mut self) -> Result<bool, SourceError> {
        loop {
            self.line.clear();
            let n = (&mut self.input)
                .take(MAX_FRAME_HEADER)
                .read_until(b'\n', &mut self.line)
                .map_err(|e| self.io(e))?;
            if n == 0 {
                if self.damaged == 0 {
                    return Ok(false);
                }
                return Err(self.bad(format!(
                    "corrupt stream: the {} bytes after the last good frame hold no FRAME header",
                    self.damaged
                )));
            }
            if self.line.starts_with(FRAME) && self.line.last() == Some(&b'\n') {
                return Ok(true);
            }
            // Damage: go on from a header further in what was read, or
            // from a header cut by the read limit.
            let skip = match self.header.find(&self.line[1..]) {
                Some(k) => k + 1,
                None if n as u64 == MAX_FRAME_HEADER => n - partial_header(&self.line),
                None => n,
            };
            self.damaged += skip;
            self.input.unread(&self.line[skip..]);
            self.give_up_if_lost()?;
        }
    }

    fn give_up_if_lost(&self) -> Result<(), SourceError> {
        if self.damaged > MAX_CORRUPT * self.frame_bytes() {
            return Err(self.bad(format!(
                "corrupt stream: {} bytes without a whole frame; are the frames {}x{} as the header says?",
                self.damaged, self.width, self.height
            )));
        }
        Ok(())
    }
}

/// How many bytes at the end of `line` could start a `FRAME` tag.
fn partial_header(line: &[u8]) -> usize {
    (1..FRAME.len())
        .rev()
        .find(|&k| line.ends_with(&FRAME[..k]))
        .unwrap_or(0)
}

impl<R: BufRead + Send> FrameSource for Y4mSource<R> {
    fn next_frame(&mut self, frame: &mut Frame) -> Result<bool, SourceError> {
        // Frames known lost (short ones) since the last good frame.
        let mut short = 0;
        loop {
            if !self.frame_header()? {
                return Ok(false);
            }
            match self.input.read_exact(&mut self.planes) {
                Ok(()) => {}
                Err(e) if e.kind() == ErrorKind::UnexpectedEof => {
                    return Err(self.bad(format!(
                        "truncated: the stream ends inside the frame's {} bytes",
                        self.planes.len()
                    )));
                }
                Err(e) => return Err(self.io(e)),
            }
            // A header inside the planes: this frame was short and the
            // next one starts there.
            if let Some(k) = self.header.find(&self.planes) {
                short += 1;
                self.damaged += self.line.len() + k;
                self.input.unread(&self.planes[k..]);
                self.give_up_if_lost()?;
                continue;
            }
            break;
        }
        if self.damaged > 0 {
            let lost = short.max((self.damaged + self.frame_bytes() / 2) / self.frame_bytes());
            tracing::warn!(
                "{}: damaged stream at frame {}: {} byte(s) skipped, {lost} frame(s) lost; resynchronised",
                self.uri,
                self.index,
                self.damaged
            );
            self.skipped += lost as u64;
            self.index += lost as u64;
            self.damaged = 0;
            self.resyncs += 1;
            if self.resyncs > MAX_CORRUPT {
                return Err(self.bad(format!(
                    "corrupt stream: {} frames in a row came after damage; are the frames {}x{} as the header says?",
                    self.resyncs, self.width, self.height
                )));
            }
        } else {
            self.resyncs = 0;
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

    fn skipped_frames(&self) -> u64 {
        self.skipped
    }

    fn rate(&self) -> Option<(u64, u64)> {
        Some(self.rate)
    }
}

/// The stream, with bytes given back: a header found in bytes already read
/// is read again from there.
#[derive(Debug)]
struct Input<R> {
    inner: R,
    back: Vec<u8>,
    pos: usize,
}

impl<R> Input<R> {
    /// Puts `bytes` back in front of what is still to be read.
    fn unread(&mut self, bytes: &[u8]) {
        if !bytes.is_empty() {
            self.back.drain(..self.pos);
            self.back.splice(0..0, bytes.iter().copied());
            self.pos = 0;
        }
    }

    fn advance(&mut self, n: usize) {
        self.pos += n;
        if self.pos >= self.back.len() {
            self.back.clear();
            self.pos = 0;
        }
    }
}

impl<R: Read> Read for Input<R> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        if self.pos < self.back.len() {
            let n = out.len().min(self.back.len() - self.pos);
            out[..n].copy_from_slice(&self.back[self.pos..self.pos + n]);
            self.advance(n);
            return Ok(n);
        }
        self.inner.read(out)
    }
}

impl<R: BufRead> BufRead for Input<R> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        if self.pos < self.back.len() {
            return Ok(&self.back[self.pos..]);
        }
        self.inner.fill_buf()
    }

    fn consume(&mut self, n: usize) {
        if self.pos < self.back.len() {
            self.advance(n);
        } else {
            self.inner.consume(n);
        }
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

    /// Four frames of W16 H16 4:4:4, each one grey level, `damage` applied
    /// to the bytes of frame 1 (its header included).
    fn damaged(damage: impl Fn(&mut Vec<u8>)) -> Vec<u8> {
        let mut v = b"YUV4MPEG2 W16 H16 C444\n".to_vec();
        for i in 0..4u8 {
            let mut f = b"FRAME\n".to_vec();
            f.extend(std::iter::repeat_n(16 + 50 * i, 16 * 16 * 3));
            if i == 1 {
                damage(&mut f);
            }
            v.extend(f);
        }
        v
    }

    /// (index, Y level) of each frame read, and the frames counted lost.
    fn levels(bytes: &[u8]) -> Result<(Vec<(u64, u8)>, u64), SourceError> {
        let mut src = Y4mSource::new(bytes, "y4m:test")?;
        let (mut out, mut f) = (Vec::new(), Frame::default());
        while src.next_frame(&mut f)? {
            let clean = damaged(|_| {});
            let mut reference = Y4mSource::new(&clean[..], "y4m:ref").unwrap();
            let mut r = Frame::default();
            // Which clean frame this one is, by its pixels.
            let level = (0..4u8)
                .find(|_| reference.next_frame(&mut r).unwrap() && r.rgb == f.rgb)
                .map_or(0, |i| 16 + 50 * i);
            out.push((f.index, level));
        }
        Ok((out, src.skipped_frames()))
    }

    #[test]
    fn damaged_frames_are_skipped_and_the_stream_resynchronised() {
        let all = [(0, 16), (1, 66), (2, 116), (3, 166)];
        let without_1 = vec![(0, 16), (2, 116), (3, 166)];
        assert_eq!(levels(&damaged(|_| {})).unwrap(), (all.to_vec(), 0));
        // Garbage before a header: nothing lost.
        let garbage = |f: &mut Vec<u8>| {
            f.splice(0..0, std::iter::repeat_n(b'x', 100));
        };
        assert_eq!(levels(&damaged(garbage)).unwrap(), (all.to_vec(), 0));
        // A broken header: that frame is lost.
        let broken = |f: &mut Vec<u8>| f[4] = b'X';
        assert_eq!(levels(&damaged(broken)).unwrap(), (without_1.clone(), 1));
        // A short frame swallows the next header, which is found in it.
        let short = |f: &mut Vec<u8>| f.truncate(f.len() - 5);
        assert_eq!(levels(&damaged(short)).unwrap(), (without_1.clone(), 1));
        // A header cut by the header read limit is still found.
        let n = MAX_FRAME_HEADER as usize - 2;
        let cut = |f: &mut Vec<u8>| {
            f.splice(0..0, std::iter::repeat_n(b'x', n));
        };
        assert_eq!(levels(&damaged(cut)).unwrap(), (all.to_vec(), 0));
    }

    #[test]
    fn a_stream_that_never_realigns_is_an_error() {
        let msg = |b: &[u8]| levels(b).unwrap_err().to_string();
        // Frames twice the size the header says.
        let twice = stream("YUV4MPEG2 W4 H2 C444\n", 20, 48);
        let e = msg(&twice);
        assert!(e.contains("as the header says"), "{e}");
        // Garbage to the end.
        let mut tail = damaged(|_| {});
        tail.extend(std::iter::repeat_n(b'x', 50));
        let e = msg(&tail);
        assert!(
            e.contains("frame 4") && e.contains("no FRAME header"),
            "{e}"
        );
    }
}
