//! Pre-processing for the detector: letterboxing a frame into the model's
//! input, square or wide (aspect kept, placed top-left, the rest padded black),
//! resized with SIMD by `fast_image_resize` (bilinear interpolation without
//! antialiasing, as models/common.py calibrated the INT8 model), into the
//! model's int32 RGB tensor; a tile (a part of the frame) the same way.
//! Every buffer is kept across frames.

use super::tiles::Rect;
use crate::source::Frame;
use fast_image_resize::images::{Image, ImageRef};
use fast_image_resize::{FilterType, PixelType, ResizeAlg, ResizeOptions, Resizer};

/// How frame pixels map into the model input: `input = frame * scale + pad`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mapping {
    pub scale: f64,
    pub pad_x: f64,
    pub pad_y: f64,
}

impl Mapping {
    /// The frame pixel of a model-input pixel.
    pub fn to_frame(&self, x: f64, y: f64) -> (f64, f64) {
        ((x - self.pad_x) / self.scale, (y - self.pad_y) / self.scale)
    }
}

/// Letterboxes frames into a `width` x `height` input.
pub struct Letterbox {
    width: u32,
    height: u32,
    resizer: Resizer,
    options: ResizeOptions,
    resized: Vec<u8>,
    /// The model input, NHWC int32 RGB, `width * height * 3` values.
    pub input: Vec<i32>,
}

#[derive(Debug, thiserror::Error)]
pub enum LetterboxError {
    #[error("frame {index}: {width}x{height} with {len} bytes is not an RGB8 image")]
    BadFrame {
        index: u64,
        width: u32,
        height: u32,
        len: usize,
    },
    #[error("frame {index}: resize failed: {message}")]
    Resize { index: u64, message: String },
}

impl Letterbox {
    /// The model's input, `width` x `height` (multiples of 32, validated
    /// by the config).
    pub fn new(width: u32, height: u32) -> Letterbox {
        Letterbox {
            width,
            height,
            resizer: Resizer::new(),
            options: ResizeOptions::new()
                .resize_alg(ResizeAlg::Interpolation(FilterType::Bilinear)),
            resized: Vec::new(),
            input: vec![0; (width * height * 3) as usize],
        }
    }

    /// The input's width and height.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Fills `self.input` from `frame`, placed at the top-left of the input
    /// (padding bottom and right), as the models were calibrated.
    pub fn prepare(&mut self, frame: &Frame) -> Result<Mapping, LetterboxError> {
        self.prepare_region(frame, None)
    }

    /// `prepare` of a part of the frame (a tile), letterboxed the same way;
    /// the mapping gives frame pixels.
    pub fn prepare_region(
        &mut self,
        frame: &Frame,
        region: Option<Rect>,
    ) -> Result<Mapping, LetterboxError> {
        let (fw, fh) = (frame.width, frame.height);
        if fw == 0 || fh == 0 || frame.rgb.len() != (fw as usize) * (fh as usize) * 3 {
            return Err(LetterboxError::BadFrame {
                index: frame.index,
                width: fw,
                height: fh,
                len: frame.rgb.len(),
            });
        }
        let r = region.unwrap_or(Rect {
            x: 0,
            y: 0,
            w: fw,
            h: fh,
        });
        let (w, h) = (
            r.w.min(fw - r.x.min(fw)).max(1),
            r.h.min(fh - r.y.min(fh)).max(1),
        );
        let (iw, ih) = (self.width, self.height);
        // The side that fills the input first sets the scale.
        let across = w as f64 * ih as f64 >= h as f64 * iw as f64;
        let scale = if across {
            iw as f64 / w as f64
        } else {
            ih as f64 / h as f64
        };
        let rw = ((w as f64 * scale).round() as u32).clamp(1, iw);
        let rh = ((h as f64 * scale).round() as u32).clamp(1, ih);
        self.resized.resize((rw * rh * 3) as usize, 0);
        let resize_err = |e: &dyn std::fmt::Display| LetterboxError::Resize {
            index: frame.index,
            message: e.to_string(),
        };
        let src = ImageRef::new(fw, fh, &frame.rgb, PixelType::U8x3).map_err(|e| resize_err(&e))?;
        let mut dst = Image::from_slice_u8(rw, rh, &mut self.resized, PixelType::U8x3)
            .map_err(|e| resize_err(&e))?;
        let options = if region.is_some() {
            self.options
                .crop(r.x as f64, r.y as f64, w as f64, h as f64)
        } else {
            self.options
        };
        self.resizer
            .resize(&src, &mut dst, &options)
            .map_err(|e| resize_err(&e))?;
        let (ox, oy) = (0, 0);
        self.input.fill(0);
        for row in 0..rh {
            let src_row = &self.resized[(row * rw * 3) as usize..((row + 1) * rw * 3) as usize];
            let start = (((row + oy) * iw + ox) * 3) as usize;
            for (d, &v) in self.input[start..start + src_row.len()]
                .iter_mut()
                .zip(src_row)
            {
                *d = v as i32;
            }
        }
        // Exact along the side that fills the input.
        let scale = if across {
            rw as f64 / w as f64
        } else {
            rh as f64 / h as f64
        };
        // input = (frame - region origin) * scale + offset
        Ok(Mapping {
            scale,
            pad_x: ox as f64 - r.x as f64 * scale,
            pad_y: oy as f64 - r.y as f64 * scale,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(w: u32, h: u32) -> Frame {
        let mut rgb = Vec::with_capacity((w * h * 3) as usize);
        for y in 0..h {
            for x in 0..w {
                rgb.extend_from_slice(&[(x % 256) as u8, (y % 256) as u8, 200]);
            }
        }
        Frame {
            index: 4,
            t: 0.0,
            width: w,
            height: h,
            rgb,
        }
    }

    #[test]
    fn wide_frames_are_placed_top_left_with_a_band_below() {
        let mut lb = Letterbox::new(256, 256);
        let m = lb.prepare(&frame(640, 320)).unwrap();
        assert!((m.scale - 0.4).abs() < 1e-12);
        assert_eq!((m.pad_x, m.pad_y), (0.0, 0.0));
        let at = |x: u32, y: u32| &lb.input[((y * 256 + x) * 3) as usize..][..3];
        assert_eq!(at(128, 10)[2], 200, "image at the top");
        assert_eq!(at(128, 127)[2], 200, "image down to row 127");
        assert_eq!(at(128, 128), [0, 0, 0], "black band below");
        assert_eq!(at(128, 250), [0, 0, 0]);
        // A frame pixel maps to the input and back.
        let (u, v) = m.to_frame(100.0 * m.scale + m.pad_x, 50.0 * m.scale + m.pad_y);
        assert!((u - 100.0).abs() < 1e-9 && (v - 50.0).abs() < 1e-9);
        // The gradient in red follows x: input x 128 is frame x 320.
        assert!((at(128, 60)[0] - 320 % 256).abs() <= 2, "{:?}", at(128, 60));
    }

    #[test]
    fn tall_frames_pad_right_and_bad_frames_are_named() {
        let mut lb = Letterbox::new(320, 320);
        let m = lb.prepare(&frame(144, 176)).unwrap();
        assert_eq!((m.pad_x, m.pad_y), (0.0, 0.0));
        let at = |x: u32, y: u32| &lb.input[((y * 320 + x) * 3) as usize..][..3];
        assert_eq!(at(100, 100)[2], 200);
        assert_eq!(at(300, 100), [0, 0, 0], "band on the right");
        let mut bad = frame(10, 10);
        bad.rgb.truncate(7);
        let e = lb.prepare(&bad).unwrap_err().to_string();
        assert!(e.contains("frame 4") && e.contains("10x10"), "{e}");
    }

    #[test]
    fn a_tile_is_letterboxed_and_maps_back_to_frame_pixels() {
        let mut lb = Letterbox::new(256, 256);
        let f = frame(640, 480);
        let r = Rect {
            x: 300,
            y: 100,
            w: 320,
            h: 240,
        };
        let m = lb.prepare_region(&f, Some(r)).unwrap();
        assert!((m.scale - 0.8).abs() < 1e-12, "{m:?}");
        // The tile's corner is the input's, and input pixels map into the tile.
        let (u, v) = m.to_frame(0.0, 0.0);
        assert!((u - 300.0).abs() < 1e-9 && (v - 100.0).abs() < 1e-9);
        let (u, v) = m.to_frame(128.0, 96.0);
        assert!((u - 460.0).abs() < 1e-9 && (v - 220.0).abs() < 1e-9);
        // Red follows frame x: input x 128 is frame x 460.
        let at = |x: u32, y: u32| &lb.input[((y * 256 + x) * 3) as usize..][..3];
        assert!((at(128, 96)[0] - 460 % 256).abs() <= 2, "{:?}", at(128, 96));
        assert_eq!(at(128, 200), [0, 0, 0], "band below the 4:3 tile");
    }

    #[test]
    fn a_wide_input_takes_a_wide_frame_whole() {
        // 1280x720 into 448x256: the height fills it (0.3556), 455 > 448 wide
        // would not fit, so the width sets it: 0.35, 252 rows.
        let mut lb = Letterbox::new(448, 256);
        let m = lb.prepare(&frame(1280, 720)).unwrap();
        assert!((m.scale - 0.35).abs() < 1e-12, "{m:?}");
        assert_eq!(lb.input.len(), 448 * 256 * 3);
        let at = |x: u32, y: u32| &lb.input[((y * 448 + x) * 3) as usize..][..3];
        assert_eq!(at(447, 100)[2], 200, "the frame spans the width");
        assert_eq!(at(200, 251)[2], 200);
        assert_eq!(at(200, 253), [0, 0, 0], "a thin band below");
        // A square input would see it at 0.2.
        let mut sq = Letterbox::new(256, 256);
        assert!((sq.prepare(&frame(1280, 720)).unwrap().scale - 0.2).abs() < 1e-12);
        // A tall frame in the wide input: the height sets the scale.
        let m = lb.prepare(&frame(200, 400)).unwrap();
        assert!((m.scale - 0.64).abs() < 1e-12, "{m:?}");
    }
}
