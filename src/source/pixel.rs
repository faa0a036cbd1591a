//! Pixel-format conversion to interleaved RGB8: planar 8-bit Y'CbCr (4:2:0,
//! 4:2:2, 4:4:4, mono; Y4M), packed YUYV 4:2:2 and semi-planar NV12 (V4L2
//! cameras); BT.601 coefficients, limited (TV) or full range, in fixed-point
//! integer arithmetic. One function (`put`) holds the arithmetic; the layouts
//! differ only in where they find a pixel's Y, Cb and Cr. The way back,
//! interleaved RGB8 to planar Y'CbCr (`rgb_to_yuv`, for the Y4M stream of
//! `mocapd render`), is the inverse matrix built from the same BT.601 luma
//! weights and ranges.
//!
//! Design: kept scalar rather than taken from a SIMD crate, for now.
//! Measured here (x86-64, release, the other core busy): YUYV 640x480 in
//! 1.1-1.5 ms, 1280x720 in 3.4-3.7 ms; NV12 1.2-1.7 and 4.4-4.7 ms.
//! `yuvutils-rs` 0.8 (BT.601 limited, balanced mode) did the same in 0.1-0.2
//! and 0.3-0.7 ms, within 2 levels of these on natural images but up to 20
//! levels apart on out-of-gamut synthetic input, not yet explained. Against
//! the detector's ~24 ms a frame the scalar cost is small at VGA; on a Pi at
//! 720p it is worth revisiting with that difference understood.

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

/// BT.601 luma weights (Y' = KR R + KG G + KB B): every coefficient below,
/// both ways, is built from these.
const KR: f64 = 0.299;
const KB: f64 = 0.114;
const KG: f64 = 1.0 - KR - KB;

/// The spans of Y' and of Cb/Cr in 8 bits: limited (TV) range puts Y' in
/// 16..=235 and the chroma in 16..=240 around 128; full range uses 0..=255.
const LIMITED_SPAN: (f64, f64) = (219.0, 224.0);
const FULL_SPAN: (f64, f64) = (255.0, 255.0);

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

/// `v` x 2^16, rounded to nearest (halves away from zero).
const fn fix(v: f64) -> i32 {
    if v >= 0.0 {
        (v * 65536.0 + 0.5) as i32
    } else {
        -((-v * 65536.0 + 0.5) as i32)
    }
}

/// Y'CbCr -> RGB for the spans `(luma, chroma)` and the luma offset.
const fn to_rgb((luma, chroma): (f64, f64), y_off: i32) -> Coeffs {
    Coeffs {
        y_gain: fix(255.0 / luma),
        y_off,
        cr_r: fix(2.0 * (1.0 - KR) * 255.0 / chroma),
        cb_g: fix(2.0 * KB * (1.0 - KB) / KG * 255.0 / chroma),
        cr_g: fix(2.0 * KR * (1.0 - KR) / KG * 255.0 / chroma),
        cb_b: fix(2.0 * (1.0 - KB) * 255.0 / chroma),
    }
}

const LIMITED: Coeffs = to_rgb(LIMITED_SPAN, 16);
const FULL: Coeffs = to_rgb(FULL_SPAN, 0);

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
            let (cb, cr) = if chroma == Chroma::Mono {
                (128, 128)
            } else {
                let ccol = if chroma == Chroma::C444 { col } else { col / 2 };
                let i = crow * cw + ccol;
                (cb_plane[i], cr_plane[i])
            };
            let o = (row * w + col) * 3;
            put(c, y_plane[row * w + col], cb, cr, &mut rgb[o..o + 3]);
        }
    }
}

/// The one Y'CbCr -> RGB step every layout uses: writes `out[0..3]`.
#[inline(always)]
fn put(c: &Coeffs, y: u8, cb: u8, cr: u8, out: &mut [u8]) {
    let y = (y as i32 - c.y_off) * c.y_gain;
    let (cb, cr) = (cb as i32 - 128, cr as i32 - 128);
    out[0] = clamp8(y + c.cr_r * cr);
    out[1] = clamp8(y - c.cb_g * cb - c.cr_g * cr);
    out[2] = clamp8(y + c.cb_b * cb);
}

fn clamp8(v: i32) -> u8 {
    ((v + 32768) >> 16).clamp(0, 255) as u8
}

/// Fixed-point (x 2^16) RGB -> Y'CbCr rows (the R, G, B weights of Y', Cb
/// and Cr) and the luma offset: the inverse of `Coeffs` for the same spans.
struct ToYuv {
    y: [i32; 3],
    cb: [i32; 3],
    cr: [i32; 3],
    y_off: i32,
}

const fn to_yuv((luma, chroma): (f64, f64), y_off: i32) -> ToYuv {
    let (ys, cs) = (luma / 255.0, chroma / 255.0);
    // Cb = (B - Y') / (2 (1 - KB)), Cr = (R - Y') / (2 (1 - KR)).
    let (db, dr) = (2.0 * (1.0 - KB), 2.0 * (1.0 - KR));
    ToYuv {
        y: [fix(KR * ys), fix(KG * ys), fix(KB * ys)],
        cb: [fix(-KR / db * cs), fix(-KG / db * cs), fix(0.5 * cs)],
        cr: [fix(0.5 * cs), fix(-KG / dr * cs), fix(-KB / dr * cs)],
        y_off,
    }
}

const LIMITED_YUV: ToYuv = to_yuv(LIMITED_SPAN, 16);
const FULL_YUV: ToYuv = to_yuv(FULL_SPAN, 0);

/// One row of `ToYuv` applied to an RGB pixel (x 2^16, not rounded).
#[inline(always)]
fn dot(row: &[i32; 3], px: &[u8]) -> i64 {
    row.iter()
        .zip(px)
        .map(|(&k, &v)| i64::from(k) * i64::from(v))
        .sum()
}

/// `sum` / (`n` x 2^16) rounded, plus `off`, clamped to 8 bits.
fn round8(sum: i64, n: i64, off: i32) -> u8 {
    ((sum + n * 32768).div_euclid(n * 65536) + i64::from(off)).clamp(0, 255) as u8
}

/// Converts interleaved RGB8 (`rgb`, w*h*3 bytes) to a planar frame in `out`
/// (resized to `chroma.frame_len`): the Y plane, then Cb, then Cr, laid out
/// as `yuv_to_rgb` reads them. A subsampled chroma sample is the mean over
/// its block (2x2 for 4:2:0, 2x1 for 4:2:2, cut at odd edges); mono writes
/// only Y. `full_range`: Y' in 0..=255 rather than 16..=235.
pub fn rgb_to_yuv(
    rgb: &[u8],
    w: usize,
    h: usize,
    chroma: Chroma,
    full_range: bool,
    out: &mut Vec<u8>,
) {
    assert_eq!(rgb.len(), w * h * 3, "RGB size");
    let c = if full_range { &FULL_YUV } else { &LIMITED_YUV };
    out.resize(chroma.frame_len(w, h), 0);
    let (cw, ch) = chroma.chroma_size(w, h);
    let (y_plane, rest) = out.split_at_mut(w * h);
    let (cb_plane, cr_plane) = rest.split_at_mut(cw * ch);
    for (y, px) in y_plane.iter_mut().zip(rgb.chunks_exact(3)) {
        *y = round8(dot(&c.y, px), 1, c.y_off);
    }
    let (bw, bh) = match chroma {
        Chroma::C420 => (2, 2),
        Chroma::C422 => (2, 1),
        Chroma::C444 | Chroma::Mono => (1, 1),
    };
    for cy in 0..ch {
        for cx in 0..cw {
            let (mut cb, mut cr, mut n) = (0, 0, 0);
            for row in cy * bh..((cy + 1) * bh).min(h) {
                for col in cx * bw..((cx + 1) * bw).min(w) {
                    let px = &rgb[3 * (row * w + col)..3 * (row * w + col) + 3];
                    cb += dot(&c.cb, px);
                    cr += dot(&c.cr, px);
                    n += 1;
                }
            }
            cb_plane[cy * cw + cx] = round8(cb, n, 128);
            cr_plane[cy * cw + cx] = round8(cr, n, 128);
        }
    }
}

/// A camera buffer too short for the frame it should hold, or rows closer
/// together than one row of pixels.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{layout} buffer of {got} bytes with a row stride of {stride} cannot hold {w}x{h} \
     (needs {need} bytes and a stride of at least {min_stride})"
)]
pub struct ShortBuffer {
    pub layout: &'static str,
    pub w: usize,
    pub h: usize,
    pub stride: usize,
    pub min_stride: usize,
    pub got: usize,
    pub need: usize,
}

/// Checks that `rows` rows `stride` apart, the last `last` bytes long, fit in
/// `data`; `min_stride` is one row of pixels.
fn check_rows(
    layout: &'static str,
    data: &[u8],
    (w, h): (usize, usize),
    stride: usize,
    min_stride: usize,
    rows: usize,
    last: usize,
) -> Result<(), ShortBuffer> {
    let need = rows.saturating_sub(1) * stride.max(min_stride) + last;
    if stride < min_stride || data.len() < need {
        return Err(ShortBuffer {
            layout,
            w,
            h,
            stride,
            min_stride,
            got: data.len(),
            need,
        });
    }
    Ok(())
}

/// Packed 4:2:2 YUYV (bytes Y0 Cb Y1 Cr per pixel pair, V4L2 `YUYV`), rows
/// `stride` bytes apart (at least 4 x ceil(w/2)), to RGB8 in `rgb` (resized to
/// w*h*3). An odd width ignores the last pair's second luma sample.
pub fn yuyv_to_rgb(
    data: &[u8],
    w: usize,
    h: usize,
    stride: usize,
    full_range: bool,
    rgb: &mut Vec<u8>,
) -> Result<(), ShortBuffer> {
    let row_len = w.div_ceil(2) * 4;
    check_rows("YUYV", data, (w, h), stride, row_len, h, row_len)?;
    rgb.resize(w * h * 3, 0);
    if w == 0 {
        return Ok(());
    }
    let c = if full_range { &FULL } else { &LIMITED };
    for (row, out) in rgb.chunks_exact_mut(w * 3).enumerate() {
        let src = &data[row * stride..row * stride + row_len];
        for (pair, px) in src.chunks_exact(4).zip(out.chunks_mut(6)) {
            let (cb, cr) = (pair[1], pair[3]);
            put(c, pair[0], cb, cr, &mut px[0..3]);
            if px.len() == 6 {
                put(c, pair[2], cb, cr, &mut px[3..6]);
            }
        }
    }
    Ok(())
}

/// Semi-planar 4:2:0 NV12 (V4L2 `NV12`): a Y plane of `h` rows, then
/// ceil(h/2) rows of interleaved Cb Cr pairs, every row `stride` bytes apart
/// (at least w rounded up to even), to RGB8 in `rgb` (resized to w*h*3).
pub fn nv12_to_rgb(
    data: &[u8],
    w: usize,
    h: usize,
    stride: usize,
    full_range: bool,
    rgb: &mut Vec<u8>,
) -> Result<(), ShortBuffer> {
    let (cw, ch) = Chroma::C420.chroma_size(w, h);
    check_rows("NV12", data, (w, h), stride, 2 * cw, h + ch, 2 * cw)?;
    rgb.resize(w * h * 3, 0);
    if w == 0 {
        return Ok(());
    }
    let c = if full_range { &FULL } else { &LIMITED };
    let (y_plane, uv_plane) = data.split_at(stride * h);
    for (row, out) in rgb.chunks_exact_mut(w * 3).enumerate() {
        let ys = &y_plane[row * stride..row * stride + w];
        let uv = &uv_plane[(row / 2) * stride..(row / 2) * stride + 2 * cw];
        for ((px, y), uv) in out.chunks_mut(6).zip(ys.chunks(2)).zip(uv.chunks_exact(2)) {
            put(c, y[0], uv[0], uv[1], &mut px[0..3]);
            if px.len() == 6 {
                put(c, y[1], uv[0], uv[1], &mut px[3..6]);
            }
        }
    }
    Ok(())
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
    fn coefficients_from_the_luma_weights_are_the_published_ones() {
        // Built from KR and KB, the forward coefficients are the fixed-point
        // values of BT.601's rounded decimals.
        let published = |k: fn(f64) -> f64| {
            [
                fix(k(1.402)),
                fix(k(0.344136)),
                fix(k(0.714136)),
                fix(k(1.772)),
            ]
        };
        let row = |c: &Coeffs| [c.cr_r, c.cb_g, c.cr_g, c.cb_b];
        assert_eq!(row(&LIMITED), published(|v| v * 255.0 / 224.0));
        assert_eq!(row(&FULL), published(|v| v));
        assert_eq!((LIMITED.y_gain, FULL.y_gain), (fix(255.0 / 219.0), 65536));
    }

    fn yuv1(rgb: [u8; 3], full: bool) -> [u8; 3] {
        let mut out = Vec::new();
        rgb_to_yuv(&rgb, 1, 1, Chroma::C444, full, &mut out);
        [out[0], out[1], out[2]]
    }

    #[test]
    fn rgb_to_yuv_gives_the_reference_colours() {
        assert_eq!(yuv1([0, 0, 0], false), [16, 128, 128]);
        assert_eq!(yuv1([255, 255, 255], false), [235, 128, 128]);
        // The inverses of reference_colours' primaries.
        assert_eq!(yuv1([255, 0, 0], false), [81, 90, 240]);
        assert_eq!(yuv1([0, 255, 0], false), [145, 54, 34]);
        assert_eq!(yuv1([0, 0, 255], false), [41, 240, 110]);
        assert_eq!(yuv1([100, 100, 100], true), [100, 128, 128]);
        assert_eq!(yuv1([0, 0, 255], true), [29, 255, 107]);
    }

    #[test]
    fn rgb_to_yuv_and_back_is_within_two_levels() {
        let rgb = pattern(3 * 16 * 9, 7);
        for full in [false, true] {
            let (mut yuv, mut back) = (Vec::new(), Vec::new());
            rgb_to_yuv(&rgb, 16, 9, Chroma::C444, full, &mut yuv);
            assert_eq!(yuv.len(), 3 * 16 * 9);
            yuv_to_rgb(&yuv, 16, 9, Chroma::C444, full, &mut back);
            let worst = (rgb.iter().zip(&back))
                .map(|(&a, &b)| a.abs_diff(b))
                .max()
                .unwrap();
            assert!(worst <= 2, "full={full}: {worst} levels");
        }
    }

    #[test]
    fn rgb_to_yuv_subsamples_by_block_means() {
        // 3x2 to 4:2:0: chroma planes are 2x1; the left block is two red and
        // two blue pixels, the right one (cut at the edge) white over black.
        let (r, b, wh, k) = ([255, 0, 0], [0, 0, 255], [255; 3], [0; 3]);
        let rgb = [r, b, wh, b, r, k].concat();
        let mut out = Vec::new();
        rgb_to_yuv(&rgb, 3, 2, Chroma::C420, false, &mut out);
        assert_eq!(out.len(), Chroma::C420.frame_len(3, 2));
        assert_eq!(out[..6], [81, 41, 235, 41, 81, 16]);
        // Cb: mean of 90 and 240 (each twice); Cr: of 240 and 110. Grey: 128.
        assert_eq!(out[6..], [165, 128, 175, 128]);
        rgb_to_yuv(&rgb, 3, 2, Chroma::C422, false, &mut out);
        assert_eq!(out.len(), 6 + 2 * 2 * 2);
        rgb_to_yuv(&rgb, 3, 2, Chroma::Mono, false, &mut out);
        assert_eq!(out, [81, 41, 235, 41, 81, 16]);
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

    /// A deterministic byte pattern (a small LCG) for layout cross-checks.
    fn pattern(n: usize, seed: u32) -> Vec<u8> {
        let mut x = seed;
        (0..n)
            .map(|_| {
                x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                (x >> 24) as u8
            })
            .collect()
    }

    #[test]
    fn yuyv_known_colours_and_shared_chroma() {
        let mut rgb = Vec::new();
        // One row, 3 pixels (odd width): pairs (black | red), then a neutral pair
        // whose second luma is outside the image; 4 padding bytes of stride.
        let data = [16, 90, 235, 240, 128, 128, 99, 128, 7, 7, 7, 7];
        yuyv_to_rgb(&data, 3, 1, 12, false, &mut rgb).unwrap();
        assert_eq!(rgb.len(), 9);
        // Pixel 0: Y=16 with red chroma: R clips above 0, G and B at 0.
        assert!(rgb[0] > 100 && rgb[1] == 0 && rgb[2] == 0, "{rgb:?}");
        // Pixel 1 shares the pair's chroma: Y=235 with red chroma is pink-white.
        assert!(rgb[3] == 255 && rgb[4] < 200 && rgb[5] < 255, "{rgb:?}");
        // Pixel 2: Y=128 neutral -> limited-range mid grey.
        assert_eq!(rgb[6..9], [130, 130, 130]);
        let white = [235, 128, 235, 128];
        yuyv_to_rgb(&white, 2, 1, 4, false, &mut rgb).unwrap();
        assert_eq!(rgb, [255; 6]);
        let black = [16, 128, 16, 128, 16, 128, 16, 128];
        yuyv_to_rgb(&black, 2, 2, 4, false, &mut rgb).unwrap();
        assert_eq!(rgb, [0; 12]);
        let red = [81, 90, 81, 240];
        yuyv_to_rgb(&red, 2, 1, 4, false, &mut rgb).unwrap();
        assert!(rgb[0] >= 253 && rgb[1] <= 2 && rgb[2] <= 2, "{rgb:?}");
        assert_eq!(rgb[0..3], rgb[3..6]);
    }

    #[test]
    fn packed_layouts_match_the_planar_conversion() {
        // YUYV against planar 4:2:2 and NV12 against planar 4:2:0 on the same
        // samples, odd sizes and padded strides: the same arithmetic must give
        // the same bytes.
        let (w, h) = (7, 5);
        let (cw, ch) = (4, 3);
        let y = pattern(w * h, 1);
        let cb = pattern(cw * h, 2);
        let cr = pattern(cw * h, 3);
        let stride = cw * 4 + 3;
        let mut packed = vec![0u8; stride * h];
        for row in 0..h {
            for pair in 0..cw {
                let o = row * stride + pair * 4;
                packed[o] = y[row * w + 2 * pair];
                packed[o + 1] = cb[row * cw + pair];
                packed[o + 2] = if 2 * pair + 1 < w {
                    y[row * w + 2 * pair + 1]
                } else {
                    0
                };
                packed[o + 3] = cr[row * cw + pair];
            }
        }
        let planar = [&y[..], &cb[..], &cr[..]].concat();
        for full in [false, true] {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            yuv_to_rgb(&planar, w, h, Chroma::C422, full, &mut a);
            yuyv_to_rgb(&packed, w, h, stride, full, &mut b).unwrap();
            assert_eq!(a, b, "YUYV full={full}");
        }
        let (cb, cr) = (&cb[..cw * ch], &cr[..cw * ch]);
        let stride = w + 5;
        let mut nv12 = vec![0u8; stride * (h + ch)];
        for row in 0..h {
            nv12[row * stride..row * stride + w].copy_from_slice(&y[row * w..(row + 1) * w]);
        }
        for row in 0..ch {
            for col in 0..cw {
                let o = (h + row) * stride + 2 * col;
                nv12[o] = cb[row * cw + col];
                nv12[o + 1] = cr[row * cw + col];
            }
        }
        let planar = [&y[..], cb, cr].concat();
        for full in [false, true] {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            yuv_to_rgb(&planar, w, h, Chroma::C420, full, &mut a);
            nv12_to_rgb(&nv12, w, h, stride, full, &mut b).unwrap();
            assert_eq!(a, b, "NV12 full={full}");
        }
    }

    #[test]
    fn nv12_chroma_covers_its_2x2_block() {
        // 3x3: Y plane then 2 rows of 2 CbCr pairs (stride 4); only the
        // top-left block is red.
        let mut data = vec![81u8; 4 * 3];
        data.extend_from_slice(&[90, 240, 128, 128, 128, 128, 128, 128]);
        let mut rgb = Vec::new();
        nv12_to_rgb(&data, 3, 3, 4, false, &mut rgb).unwrap();
        let px = |x: usize, y: usize| rgb[(y * 3 + x) * 3..(y * 3 + x) * 3 + 3].to_vec();
        for (x, y) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            assert!(
                px(x, y)[0] >= 253 && px(x, y)[1] <= 2,
                "({x},{y}) {:?}",
                px(x, y)
            );
        }
        for (x, y) in [(2, 0), (2, 1), (0, 2), (1, 2), (2, 2)] {
            assert_eq!(px(x, y), [76, 76, 76], "({x},{y})");
        }
    }

    #[test]
    fn short_buffers_and_narrow_strides_are_errors_not_panics() {
        let mut rgb = vec![1, 2, 3];
        let e = yuyv_to_rgb(&[0; 15], 4, 2, 8, false, &mut rgb).unwrap_err();
        assert_eq!((e.need, e.got), (16, 15));
        assert!(e.to_string().contains("YUYV buffer of 15 bytes"), "{e}");
        let e = yuyv_to_rgb(&[0; 64], 4, 2, 6, false, &mut rgb).unwrap_err();
        assert_eq!(e.min_stride, 8);
        // 4x2 NV12 with stride 4: 8 bytes of Y and one 4-byte row of CbCr.
        assert!(nv12_to_rgb(&[0; 12], 4, 2, 4, false, &mut rgb).is_ok());
        let e = nv12_to_rgb(&[0; 11], 4, 2, 4, false, &mut rgb).unwrap_err();
        assert!(e.to_string().starts_with("NV12 buffer of 11 bytes"), "{e}");
        assert!(nv12_to_rgb(&[], 0, 0, 0, false, &mut rgb).is_ok());
        assert!(rgb.is_empty());
    }
}
