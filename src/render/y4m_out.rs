//! The YUV4MPEG2 stream `mocapd render --out PATH.y4m` (or `--out -`, to
//! stdout) writes: its header, the frame rate it states, and each drawn RGB
//! frame converted to planar Y'CbCr (`source::pixel::rgb_to_yuv`, BT.601
//! limited range) behind a `FRAME` line. What reads it: ffplay, ffmpeg (to
//! encode an MP4, which mocapd does not write itself) and our own
//! `source::y4m::Y4mSource`.

use crate::source::pixel::{rgb_to_yuv, Chroma};
use std::io::{self, Write};

/// 4:4:4, not 4:2:0: the overlay is 1- and 2-pixel lines, dots and digits in
/// saturated colours, which 4:2:0 would average with the picture around
/// them over 2x2 blocks (a grid line's grey and a joint's colour bleeding
/// into the frame). Every drawn pixel keeps its own colour, no chroma siting
/// is implied, and the stream reads back to the PNG snapshot's pixels within
/// rounding. The cost is 3 bytes a pixel instead of 1.5, on a pipe or a
/// disk, not a network; an encoder is told `-pix_fmt yuv420p` when a player
/// needs 4:2:0 (README).
const CHROMA: Chroma = Chroma::C444;
const HEADER_CHROMA: &str = "C444";

/// A Y4M writer for frames of one size; the header goes out in `new`.
pub struct Y4mWriter<W: Write> {
    out: W,
    width: usize,
    height: usize,
    planes: Vec<u8>,
}

impl<W: Write> Y4mWriter<W> {
    /// Writes the header: `width` x `height`, progressive, square pixels,
    /// `rate` frames per second as (frames, seconds).
    pub fn new(mut out: W, width: u32, height: u32, (num, den): (u64, u64)) -> io::Result<Self> {
        writeln!(
            out,
            "YUV4MPEG2 W{width} H{height} F{num}:{den} Ip A1:1 {HEADER_CHROMA}"
        )?;
        Ok(Y4mWriter {
            out,
            width: width as usize,
            height: height as usize,
            planes: Vec::new(),
        })
    }

    /// One frame: `rgb` is width x height interleaved RGB8.
    pub fn frame(&mut self, rgb: &[u8]) -> io::Result<()> {
        rgb_to_yuv(
            rgb,
            self.width,
            self.height,
            CHROMA,
            false,
            &mut self.planes,
        );
        self.out.write_all(b"FRAME\n")?;
        self.out.write_all(&self.planes)
    }

    /// Flushes, and gives the output back.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// The stream's rate when every `every`-th frame of a `num`:`den` source is
/// written, reduced (30000:1001 every 10 is 3000:1001). Readers take the
/// two as 32-bit integers, so a denominator beyond that is capped (a rate
/// below one frame in 68 years).
pub fn stream_rate((num, den): (u64, u64), every: u64) -> (u64, u64) {
    let (num, den) = (
        u128::from(num.max(1)),
        u128::from(den.max(1)) * u128::from(every),
    );
    let g = gcd(num, den);
    let cap = u128::from(i32::MAX as u32);
    ((num / g).min(cap) as u64, (den / g).min(cap) as u64)
}

fn gcd(mut a: u128, mut b: u128) -> u128 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::y4m::Y4mSource;
    use crate::source::{Frame, FrameSource};

    #[test]
    fn rates_are_divided_and_reduced() {
        assert_eq!(stream_rate((30000, 1001), 10), (3000, 1001));
        assert_eq!(stream_rate((25, 1), 1), (25, 1));
        assert_eq!(stream_rate((30, 1), 4), (15, 2));
        assert_eq!(stream_rate((29970, 1000), 3), (999, 100));
        assert_eq!(stream_rate((1, 1), u64::MAX).1, i32::MAX as u64);
    }

    #[test]
    fn a_frame_round_trips_through_our_reader() {
        // A 7x5 frame (odd sides) of saturated and mid colours, including the
        // overlay's own.
        let (w, h) = (7usize, 5usize);
        let colours = [
            [255, 0, 0],
            [64, 200, 255],
            [150, 150, 150],
            [0, 0, 0],
            [255; 3],
        ];
        let rgb: Vec<u8> = (0..w * h)
            .flat_map(|i| {
                let c: [u8; 3] = colours[i % colours.len()];
                [c[0], c[1].wrapping_add(i as u8), c[2]]
            })
            .collect();
        let mut wr = Y4mWriter::new(Vec::new(), w as u32, h as u32, (3000, 1001)).unwrap();
        wr.frame(&rgb).unwrap();
        wr.frame(&rgb).unwrap();
        let bytes = wr.finish().unwrap();
        let header = b"YUV4MPEG2 W7 H5 F3000:1001 Ip A1:1 C444\n";
        assert!(bytes.starts_with(header));
        assert_eq!(bytes.len(), header.len() + 2 * (6 + 3 * w * h));

        let mut src = Y4mSource::new(&bytes[..], "y4m:test").unwrap();
        assert_eq!((src.size(), src.rate()), ((7, 5), Some((3000, 1001))));
        let mut f = Frame::default();
        for n in 0..2 {
            assert!(src.next_frame(&mut f).unwrap());
            assert_eq!((f.index, f.width, f.height), (n, 7, 5));
            let worst = (rgb.iter().zip(&f.rgb))
                .map(|(&a, &b)| a.abs_diff(b))
                .max()
                .unwrap();
            assert!(worst <= 2, "frame {n}: {worst} levels off");
        }
        assert!(!src.next_frame(&mut f).unwrap());
    }
}
