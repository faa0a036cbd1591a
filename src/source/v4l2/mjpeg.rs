//! MJPEG frames to RGB8 through `zune-jpeg` (a maintained, SIMD-accelerated
//! baseline and progressive decoder, already in the tree through `image`).
//!
//! Webcam MJPEG frames often carry no Huffman tables: the MJPEG convention
//! (OpenDML) omits them and means the example tables of the JPEG standard
//! (ITU-T T.81 Annex K.3). zune-jpeg fills them in only for frames marked
//! with an `AVI1` APP0 segment, so a frame whose header has no DHT segment is
//! decoded with those tables inserted after its SOI marker. The RGB buffer
//! and the scratch buffer for such frames are reused; zune-jpeg's own
//! per-frame working memory is its business (its API takes no buffers).

use zune_jpeg::zune_core::bytestream::ZCursor;
use zune_jpeg::zune_core::colorspace::ColorSpace;
use zune_jpeg::zune_core::options::DecoderOptions;
use zune_jpeg::JpegDecoder;

/// Bits (code counts per length 1..=16) and values of the four tables of
/// T.81 Annex K.3: luminance DC, chrominance DC, luminance AC, chrominance AC.
const DC_LUMA_BITS: [u8; 16] = [0, 1, 5, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0];
const DC_CHROMA_BITS: [u8; 16] = [0, 3, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0];
const DC_VALUES: [u8; 12] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11];
const AC_LUMA_BITS: [u8; 16] = [0, 2, 1, 3, 3, 2, 4, 3, 5, 5, 4, 4, 0, 0, 1, 0x7d];
const AC_LUMA_VALUES: [u8; 162] = [
    0x01, 0x02, 0x03, 0x00, 0x04, 0x11, 0x05, 0x12, 0x21, 0x31, 0x41, 0x06, 0x13, 0x51, 0x61, 0x07,
    0x22, 0x71, 0x14, 0x32, 0x81, 0x91, 0xa1, 0x08, 0x23, 0x42, 0xb1, 0xc1, 0x15, 0x52, 0xd1, 0xf0,
    0x24, 0x33, 0x62, 0x72, 0x82, 0x09, 0x0a, 0x16, 0x17, 0x18, 0x19, 0x1a, 0x25, 0x26, 0x27, 0x28,
    0x29, 0x2a, 0x34, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3a, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48, 0x49,
    0x4a, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5a, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68, 0x69,
    0x6a, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7a, 0x83, 0x84, 0x85, 0x86, 0x87, 0x88, 0x89,
    0x8a, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9a, 0xa2, 0xa3, 0xa4, 0xa5, 0xa6, 0xa7,
    0xa8, 0xa9, 0xaa, 0xb2, 0xb3, 0xb4, 0xb5, 0xb6, 0xb7, 0xb8, 0xb9, 0xba, 0xc2, 0xc3, 0xc4, 0xc5,
    0xc6, 0xc7, 0xc8, 0xc9, 0xca, 0xd2, 0xd3, 0xd4, 0xd5, 0xd6, 0xd7, 0xd8, 0xd9, 0xda, 0xe1, 0xe2,
    0xe3, 0xe4, 0xe5, 0xe6, 0xe7, 0xe8, 0xe9, 0xea, 0xf1, 0xf2, 0xf3, 0xf4, 0xf5, 0xf6, 0xf7, 0xf8,
    0xf9, 0xfa,
];
const AC_CHROMA_BITS: [u8; 16] = [0, 2, 1, 2, 4, 4, 3, 4, 7, 5, 4, 4, 0, 1, 2, 0x77];
const AC_CHROMA_VALUES: [u8; 162] = [
    0x00, 0x01, 0x02, 0x03, 0x11, 0x04, 0x05, 0x21, 0x31, 0x06, 0x12, 0x41, 0x51, 0x07, 0x61, 0x71,
    0x13, 0x22, 0x32, 0x81, 0x08, 0x14, 0x42, 0x91, 0xa1, 0xb1, 0xc1, 0x09, 0x23, 0x33, 0x52, 0xf0,
    0x15, 0x62, 0x72, 0xd1, 0x0a, 0x16, 0x24, 0x34, 0xe1, 0x25, 0xf1, 0x17, 0x18, 0x19, 0x1a, 0x26,
    0x27, 0x28, 0x29, 0x2a, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3a, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48,
    0x49, 0x4a, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5a, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68,
    0x69, 0x6a, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7a, 0x82, 0x83, 0x84, 0x85, 0x86, 0x87,
    0x88, 0x89, 0x8a, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9a, 0xa2, 0xa3, 0xa4, 0xa5,
    0xa6, 0xa7, 0xa8, 0xa9, 0xaa, 0xb2, 0xb3, 0xb4, 0xb5, 0xb6, 0xb7, 0xb8, 0xb9, 0xba, 0xc2, 0xc3,
    0xc4, 0xc5, 0xc6, 0xc7, 0xc8, 0xc9, 0xca, 0xd2, 0xd3, 0xd4, 0xd5, 0xd6, 0xd7, 0xd8, 0xd9, 0xda,
    0xe2, 0xe3, 0xe4, 0xe5, 0xe6, 0xe7, 0xe8, 0xe9, 0xea, 0xf2, 0xf3, 0xf4, 0xf5, 0xf6, 0xf7, 0xf8,
    0xf9, 0xfa,
];

/// Largest frame side the decoder accepts (protects against absurd headers).
const MAX_SIDE: usize = 16384;
const SOI: u8 = 0xd8;
const SOS: u8 = 0xda;
const DHT: u8 = 0xc4;

/// One DHT segment (marker, length, four tables) holding the Annex K tables.
fn standard_dht() -> Vec<u8> {
    let tables: [(u8, &[u8; 16], &[u8]); 4] = [
        (0x00, &DC_LUMA_BITS, &DC_VALUES),
        (0x01, &DC_CHROMA_BITS, &DC_VALUES),
        (0x10, &AC_LUMA_BITS, &AC_LUMA_VALUES),
        (0x11, &AC_CHROMA_BITS, &AC_CHROMA_VALUES),
    ];
    let body: usize = tables.iter().map(|(_, b, v)| 1 + b.len() + v.len()).sum();
    let mut seg = vec![0xff, DHT];
    seg.extend_from_slice(&((body + 2) as u16).to_be_bytes());
    for (class_id, bits, values) in tables {
        debug_assert_eq!(
            bits.iter().map(|&b| b as usize).sum::<usize>(),
            values.len()
        );
        seg.push(class_id);
        seg.extend_from_slice(bits);
        seg.extend_from_slice(values);
    }
    seg
}

/// Walks the header segments up to the start of scan: whether the frame
/// carries its own Huffman tables.
fn has_huffman_tables(data: &[u8]) -> Result<bool, String> {
    if data.len() < 4 || data[0] != 0xff || data[1] != SOI {
        return Err(format!(
            "not a JPEG ({} bytes without the SOI marker it must start with)",
            data.len()
        ));
    }
    let mut i = 2;
    loop {
        // Markers may be preceded by 0xff fill bytes.
        while data.get(i) == Some(&0xff) && data.get(i + 1) == Some(&0xff) {
            i += 1;
        }
        let (Some(&0xff), Some(&m)) = (data.get(i), data.get(i + 1)) else {
            return Err(format!("corrupt header: no marker at byte {i}"));
        };
        match m {
            SOS => return Ok(false),
            DHT => return Ok(true),
            0x01 | 0xd0..=0xd7 => i += 2,
            _ => {
                let len = match (data.get(i + 2), data.get(i + 3)) {
                    (Some(&a), Some(&b)) => u16::from_be_bytes([a, b]) as usize,
                    _ => return Err(format!("truncated header at byte {i}")),
                };
                if len < 2 {
                    return Err(format!("corrupt header: segment length {len} at byte {i}"));
                }
                i += 2 + len;
            }
        }
    }
}

/// Decodes MJPEG frames of one size into RGB8, reusing its buffers.
#[derive(Debug)]
pub struct MjpegDecoder {
    dht: Vec<u8>,
    scratch: Vec<u8>,
}

impl Default for MjpegDecoder {
    fn default() -> Self {
        MjpegDecoder {
            dht: standard_dht(),
            scratch: Vec::new(),
        }
    }
}

impl MjpegDecoder {
    /// Decodes one frame, which must be `w` x `h`, into `rgb` (resized to
    /// w*h*3). Returns whether the standard Huffman tables had to be
    /// inserted. The error is a phrase for the caller to prefix with the
    /// frame ("corrupt header: ...", "the frame is 320x240, not 640x480").
    pub fn decode(
        &mut self,
        data: &[u8],
        w: u32,
        h: u32,
        rgb: &mut Vec<u8>,
    ) -> Result<bool, String> {
        let inserted = !has_huffman_tables(data)?;
        let input: &[u8] = if inserted {
            self.scratch.clear();
            self.scratch.extend_from_slice(&data[..2]);
            self.scratch.extend_from_slice(&self.dht);
            self.scratch.extend_from_slice(&data[2..]);
            &self.scratch
        } else {
            data
        };
        let options = DecoderOptions::default()
            .jpeg_set_out_colorspace(ColorSpace::RGB)
            .set_max_width(MAX_SIDE)
            .set_max_height(MAX_SIDE);
        let mut dec = JpegDecoder::new_with_options(ZCursor::new(input), options);
        dec.decode_headers().map_err(|e| format!("{e:?}"))?;
        let (fw, fh) = dec.dimensions().ok_or("no frame size in the header")?;
        if (fw, fh) != (w as usize, h as usize) {
            return Err(format!("the frame is {fw}x{fh}, not the {w}x{h} asked"));
        }
        let len = dec
            .output_buffer_size()
            .ok_or("no frame size in the header")?;
        if len != (w * h * 3) as usize {
            return Err(format!("decoder output of {len} bytes is not RGB {w}x{h}"));
        }
        rgb.resize(len, 0);
        dec.decode_into(rgb).map_err(|e| format!("{e:?}"))?;
        Ok(inserted)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Frame 30 of the carphone clip (real footage, 176x144), encoded by
    /// ffmpeg as 4:2:2 baseline JPEG with the standard tables
    /// (`-c:v mjpeg -pix_fmt yuvj422p -huffman default -q:v 6`).
    const CARPHONE: &[u8] = include_bytes!("../../../tests/data/carphone_f30_422.jpg");

    /// The file with its DHT segment removed, as a webcam sends MJPEG.
    fn strip_dht(data: &[u8]) -> Vec<u8> {
        let mut out = data[..2].to_vec();
        let mut i = 2;
        loop {
            let m = data[i + 1];
            if m == SOS {
                out.extend_from_slice(&data[i..]);
                return out;
            }
            let len = u16::from_be_bytes([data[i + 2], data[i + 3]]) as usize;
            if m != DHT {
                out.extend_from_slice(&data[i..i + 2 + len]);
            }
            i += 2 + len;
        }
    }

    fn mean(rgb: &[u8], ch: usize) -> f64 {
        rgb.chunks_exact(3).map(|p| p[ch] as f64).sum::<f64>() / (rgb.len() / 3) as f64
    }

    #[test]
    fn built_in_tables_are_the_standard_ones_ffmpeg_writes() {
        let at = CARPHONE.windows(2).position(|w| w == [0xff, DHT]).unwrap();
        let len = u16::from_be_bytes([CARPHONE[at + 2], CARPHONE[at + 3]]) as usize;
        assert_eq!(standard_dht(), &CARPHONE[at..at + 2 + len]);
    }

    #[test]
    fn decodes_real_footage_with_and_without_huffman_tables() {
        let mut dec = MjpegDecoder::default();
        let mut full = Vec::new();
        assert!(!dec.decode(CARPHONE, 176, 144, &mut full).unwrap());
        assert_eq!(full.len(), 176 * 144 * 3);
        // Reference: ffmpeg's own decode of the file to rgb24 has channel
        // means 101.7, 105.8, 102.0 (ffmpeg -i f.jpg -f rawvideo -pix_fmt rgb24).
        for (ch, want) in [(0, 101.7), (1, 105.8), (2, 102.0)] {
            let got = mean(&full, ch);
            assert!((got - want).abs() < 1.5, "channel {ch}: {got} vs {want}");
        }
        let stripped = strip_dht(CARPHONE);
        assert!(stripped.len() < CARPHONE.len() - 400);
        assert!(!has_huffman_tables(&stripped).unwrap());
        let mut rgb = vec![7u8; 10];
        assert!(
            dec.decode(&stripped, 176, 144, &mut rgb).unwrap(),
            "tables inserted"
        );
        assert_eq!(rgb, full, "same pixels as with the tables in the file");
        // Buffers are reused: a second frame keeps the RGB allocation.
        let ptr = rgb.as_ptr();
        dec.decode(&stripped, 176, 144, &mut rgb).unwrap();
        assert_eq!(rgb.as_ptr(), ptr);
    }

    #[test]
    fn corrupt_frames_are_errors_not_panics() {
        let mut dec = MjpegDecoder::default();
        let mut rgb = Vec::new();
        let e = dec
            .decode(b"\x00\x01garbage", 176, 144, &mut rgb)
            .unwrap_err();
        assert!(e.contains("not a JPEG"), "{e}");
        let e = dec.decode(&CARPHONE[..30], 176, 144, &mut rgb).unwrap_err();
        assert!(e.contains("truncated") || e.contains("corrupt"), "{e}");
        let e = dec.decode(CARPHONE, 320, 240, &mut rgb).unwrap_err();
        assert!(e.contains("176x144") && e.contains("320x240"), "{e}");
        // Every cut of the header and a damaged scan: an error or a frame, no panic.
        for cut in (4..CARPHONE.len()).step_by(97) {
            let _ = dec.decode(&CARPHONE[..cut], 176, 144, &mut rgb);
        }
        let mut bad = CARPHONE.to_vec();
        let n = bad.len();
        for b in &mut bad[n / 2..n / 2 + 64] {
            *b = 0xff;
        }
        let _ = dec.decode(&bad, 176, 144, &mut rgb);
    }
}
