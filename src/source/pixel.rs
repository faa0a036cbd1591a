//! Pixel-format conversion: planar 8-bit Y'CbCr (4:2:0, 4:2:2, 4:4:4, mono)
//! to interleaved RGB8, BT.601 coefficients, limited (TV) or full range, in
//! fixed-point integer arithmetic.

/// Chroma subsampling of a planar Y'CbCr frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chroma {
    /// Luma only.
    Mono,
    /// Chroma halved horizontally and vertically.
    C420,
    /// Chroma halved horizontally.
    C422,
    C444,
}

impl Chroma {
    /// Bytes of one frame of `w` x `h` pixels (chroma sizes rounded up).
    pub fn frame_len(self, w: usize, h: usize) -> usize {
        let (cw, ch) = self.chroma_size(w, h);
        w * h + 2 * cw * ch
    }

    /// Size of each chroma plane.
    pub fn chroma_size(self, w: usize, h: usize) -> (usize, usize) {
        match self {
            Chroma::Mono => (0, 0),
            Chroma::C420 => (w.div_ceil(2), h.div_ceil(2)),
            Chroma::C422 => (w.div_ceil(2), h),
            Chroma::C444 => (w, h),
        }
    }
}

/// Fixed-point (x 2^16) BT.601 coefficients: luma gain and offset, Cr->R,
/// Cb->G, Cr->G, Cb->B.
struct Coeffs {
    y_gain: i32,
    y_off: i32,
    cr_r: i32,
    cb_g: i32,
    cr_g: i32,
    cb_b: i32,
}

const fn fix(v: f64) -> i32 {
    (v * 65536.0 + 0.5) as i32
}

const LIMITED: Coeffs = Coeffs {
    y_gain: fix(255.0 / 219.0),
    y_off: 16,
    cr_r: fix(1.402 * 255.0 / 224.0),
    cb_g: fix(0.344136 * 255.0 / 224.0),
    cr_g: fix(0.714136 * 255.0 / 224.0),
    cb_b: fix(1.772 * 255.0 / 224.0),
};

const FULL: Coeffs = Coeffs {
    y_gain: fix(1.0),
    y_off: 0,
    cr_r: fix(1.402),
    cb_g: fix(0.344136),
    cr_g: fix(0.714136),
    cb_b: fix(1.772),
};

/// Converts a planar frame (`data` = Y plane, then Cb, then Cr) to RGB8 in
/// `rgb` (resized to w*h*3). `full_range`: Y' in 0..=255 rather than 16..=235.
pub fn yuv_to_rgb(
    data: &[u8],
    w: usize,
    h: usize,
    chroma: Chroma,
    full_range: bool,
    rgb: &mut Vec<u8>,
) {
    assert_eq!(data.len(), chroma.frame_len(w, h), "plane sizes");
    rgb.resize(w * h * 3, 0);
    let c = if full_range { &FULL } else { &LIMITED };
    let (cw, ch) = chroma.chroma_size(w, h);
    let (y_plane, rest) = data.split_at(w * h);
    let (cb_plane, cr_plane) = rest.split_at(cw * ch);
    for row in 0..h {
        let crow = match chroma {
            Chroma::C420 => row / 2,
            _ => row,
        };
        for col in 0..w {
            let y = (y_plane[row * w + col] as i32 - c.y_off) * c.y_gain;
            let (cb, cr) = if chroma == Chroma::Mono {
                (0, 0)
            } else {
                let ccol = if chroma == Chroma::C444 { col } else { col / 2 };
                let i = crow * cw + ccol;
                (cb_plane[i] as i32 - 128, cr_plane[i] as i32 - 128)
            };
            let r = y + c.cr_r * cr;
            let g = y - c.cb_g * cb - c.cr_g * cr;
            let b = y + c.cb_b * cb;
            let o = (row * w + col) * 3;
            rgb[o] = clamp8(r);
            rgb[o + 1] = clamp8(g);
            rgb[o + 2] = clamp8(b);
        }
    }
}

fn clamp8(v: i32) -> u8 {
    ((v + 32768) >> 16).clamp(0, 255) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(y: u8, cb: u8, cr: u8, full: bool) -> [u8; 3] {
        let mut rgb = Vec::new();
        yuv_to_rgb(&[y, cb, cr], 1, 1, Chroma::C444, full, &mut rgb);
        [rgb[0], rgb[1], rgb[2]]
    }

    #[test]
    fn reference_colours() {
        // Limited range: black, white and the BT.601 primaries.
        assert_eq!(one(16, 128, 128, false), [0, 0, 0]);
        assert_eq!(one(235, 128, 128, false), [255, 255, 255]);
        let red = one(81, 90, 240, false);
        assert!(red[0] >= 253 && red[1] <= 2 && red[2] <= 2, "{red:?}");
        let green = one(145, 54, 34, false);
        assert!(
            green[0] <= 2 && green[1] >= 253 && green[2] <= 2,
            "{green:?}"
        );
        // Full range: Y passes straight through for grey.
        assert_eq!(one(100, 128, 128, true), [100, 100, 100]);
        let blue = one(29, 255, 107, true);
        assert!(blue[2] >= 253 && blue[0] <= 2, "{blue:?}");
    }

    #[test]
    fn subsampled_chroma_is_shared_by_its_block() {
        // 3x2 4:2:0 frame: chroma planes are 2x1.
        let (w, h) = (3, 2);
        let mut data = vec![128u8; Chroma::C420.frame_len(w, h)];
        assert_eq!(data.len(), 6 + 2 * 2);
        data[6] = 54; // Cb of the left block
        data[8] = 34; // Cr of the left block
        let mut rgb = Vec::new();
        yuv_to_rgb(&data, w, h, Chroma::C420, true, &mut rgb);
        // Pixels (0,0), (1,0), (0,1), (1,1) share the left block; (2,*) the right.
        assert_eq!(rgb[0..3], rgb[3..6]);
        assert_eq!(rgb[0..3], rgb[9..12]);
        assert_ne!(rgb[0..3], rgb[6..9]);
        assert_eq!(rgb[6..9], [128, 128, 128]);
        let mut mono = Vec::new();
        yuv_to_rgb(&[0, 255], 2, 1, Chroma::Mono, true, &mut mono);
        assert_eq!(mono, [0, 0, 0, 255, 255, 255]);
    }
}
