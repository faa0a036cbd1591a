//! The JSONL wire formats of interfaces.md: detections (input of `fit`,
//! output of `detect`) and poses (output of `fit`, the MQTT `poses` payload),
//! with line-numbered validation of everything read.

use crate::coco::NUM_KEYPOINTS;
use serde::{Deserialize, Serialize};
use std::io::BufRead;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ImageSize {
    pub width: u32,
    pub height: u32,
}

/// `v` rounded to a multiple of 1 / `scale` (e.g. 1e4: 0.1 mm in metres),
/// as the JSON outputs write numbers.
pub fn round(v: f64, scale: f64) -> f64 {
    (v * scale).round() / scale
}

/// One COCO-17 keypoint per entry: `[u, v, c]` (detections) or `[x, y, z]`.
pub type Keypoints = [[f64; 3]; NUM_KEYPOINTS];

/// One detected person: score and COCO-17 keypoints `[u, v, c]` in raw pixels.
///
/// Design: fixed-size arrays, not a `Vec` per person, so the daemon's
/// detect -> track -> fit loop allocates nothing per frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetPerson {
    pub score: f64,
    #[serde(deserialize_with = "coco17")]
    pub keypoints: Keypoints,
}

/// Reads a JSON array of exactly 17 points, naming the count otherwise.
fn coco17<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Keypoints, D::Error> {
    let v: Vec<[f64; 3]> = Vec::deserialize(d)?;
    v.as_slice().try_into().map_err(|_| {
        serde::de::Error::custom(format!(
            "{} keypoints, expected {NUM_KEYPOINTS} (COCO-17)",
            v.len()
        ))
    })
}

/// One frame of the detections stream.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectionFrame {
    pub frame: u64,
    pub t: f64,
    pub image: ImageSize,
    pub persons: Vec<DetPerson>,
}

/// One tracked person of the poses stream.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PosePerson {
    pub id: u32,
    pub score: f64,
    pub height_m: f64,
    pub root: [f64; 3],
    #[serde(deserialize_with = "coco17")]
    pub keypoints3d: Keypoints,
    /// Optional (extension): this frame's 2D detection confidence of each
    /// COCO-17 point; 0 = not seen, so the point is posed by the priors
    /// alone (a seated driver's legs), not measured.
    #[serde(default)]
    pub keypoints_conf: [f64; NUM_KEYPOINTS],
    /// Optional (extension): standard uncertainty of `height_m`, m. The
    /// adult population's spread (0.092) while the stature is not measured
    /// (no floor plane, feet or eyes never seen), and in files written
    /// before the field existed; down to about 0.015 once many frames
    /// measured it.
    #[serde(default = "unmeasured_stature_sd")]
    pub height_sd_m: f64,
    /// Optional (extension): stream time the person was first detected, s.
    #[serde(default)]
    pub t_first_seen: f64,
}

/// `height_sd_m` of a stature nobody measured.
fn unmeasured_stature_sd() -> f64 {
    crate::body::anthropometry::ADULT_STATURE_SD_M
}

/// One frame of the poses stream; `count == persons.len()`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseFrame {
    pub frame: u64,
    pub t: f64,
    pub count: usize,
    pub persons: Vec<PosePerson>,
}

impl PoseFrame {
    /// Copies `other` into `self`, reusing `self`'s buffer (a derived
    /// `clone_from` would allocate a new one).
    pub fn copy_from(&mut self, other: &PoseFrame) {
        (self.frame, self.t, self.count) = (other.frame, other.t, other.count);
        self.persons.clear();
        self.persons.extend_from_slice(&other.persons);
    }
}

/// What is wrong with a line of a detections stream.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    #[error("{source_name}: cannot read line {line}: {err}")]
    Io {
        source_name: String,
        line: usize,
        err: std::io::Error,
    },
    #[error("{source_name} line {line}: {message}")]
    Bad {
        source_name: String,
        line: usize,
        message: String,
    },
}

/// Reads and validates a detections stream line by line.
pub struct DetectionReader<R> {
    input: R,
    name: String,
    line: usize,
    buf: String,
    last_t: Option<f64>,
    expect: Option<ImageSize>,
}

impl<R: BufRead> DetectionReader<R> {
    /// `name` is used in messages; `expect` is the camera's image size, which
    /// every frame must match.
    pub fn new(input: R, name: &str, expect: Option<ImageSize>) -> Self {
        DetectionReader {
            input,
            name: name.to_string(),
            line: 0,
            buf: String::new(),
            last_t: None,
            expect,
        }
    }

    fn bad(&self, message: String) -> InputError {
        InputError::Bad {
            source_name: self.name.clone(),
            line: self.line,
            message,
        }
    }

    /// The next frame, `Ok(None)` at the end; blank lines are skipped.
    pub fn next_frame(&mut self) -> Result<Option<DetectionFrame>, InputError> {
        loop {
            self.buf.clear();
            self.line += 1;
            let n = self
                .input
                .read_line(&mut self.buf)
                .map_err(|err| InputError::Io {
                    source_name: self.name.clone(),
                    line: self.line,
                    err,
                })?;
            if n == 0 {
                return Ok(None);
            }
            if !self.buf.trim().is_empty() {
                break;
            }
        }
        let f: DetectionFrame = serde_json::from_str(self.buf.trim())
            .map_err(|e| self.bad(format!("not a detections frame: {e}")))?;
        self.check(&f)?;
        self.last_t = Some(f.t);
        Ok(Some(f))
    }

    fn check(&self, f: &DetectionFrame) -> Result<(), InputError> {
        if !f.t.is_finite() {
            return Err(self.bad(format!("frame {}: t = {} is not finite", f.frame, f.t)));
        }
        if let Some(prev) = self.last_t {
            if f.t < prev {
                return Err(self.bad(format!(
                    "frame {}: t = {} goes backwards (previous frame had t = {prev})",
                    f.frame, f.t
                )));
            }
        }
        if let Some(e) = self.expect {
            if e != f.image {
                return Err(self.bad(format!(
                    "frame {}: image is {}x{} but the camera config says {}x{}",
                    f.frame, f.image.width, f.image.height, e.width, e.height
                )));
            }
        }
        for (i, p) in f.persons.iter().enumerate() {
            let at = format!("frame {} persons[{i}]", f.frame);
            if !(p.score.is_finite() && (0.0..=1.0).contains(&p.score)) {
                return Err(self.bad(format!("{at}: score {} is not in [0, 1]", p.score)));
            }
            for (k, [u, v, c]) in p.keypoints.iter().enumerate() {
                if !(u.is_finite() && v.is_finite()) {
                    return Err(self.bad(format!(
                        "{at}.keypoints[{k}]: u, v = {u}, {v} are not finite"
                    )));
                }
                if !(c.is_finite() && (0.0..=1.0).contains(c)) {
                    return Err(self.bad(format!(
                        "{at}.keypoints[{k}]: confidence {c} is not in [0, 1]"
                    )));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kp() -> String {
        let one = "[1.0, 2.0, 0.5]";
        format!("[{}]", vec![one; 17].join(","))
    }

    fn read_all(text: &str) -> Result<Vec<DetectionFrame>, InputError> {
        let size = Some(ImageSize {
            width: 640,
            height: 480,
        });
        let mut r = DetectionReader::new(text.as_bytes(), "in.jsonl", size);
        let mut v = Vec::new();
        while let Some(f) = r.next_frame()? {
            v.push(f);
        }
        Ok(v)
    }

    fn frame(n: u64, t: f64, person: &str) -> String {
        format!("{{\"frame\":{n},\"t\":{t},\"image\":{{\"width\":640,\"height\":480}},\"persons\":[{person}]}}\n")
    }

    #[test]
    fn a_poses_line_without_height_sd_reads_as_unmeasured() {
        let kp3: Vec<[f64; 3]> = vec![[0.0, 0.0, 3.0]; NUM_KEYPOINTS];
        let line = serde_json::json!({"id": 1, "score": 0.8, "height_m": 1.7,
            "root": [0.0, 0.0, 3.0], "keypoints3d": kp3});
        let p: PosePerson = serde_json::from_value(line).unwrap();
        assert_eq!(
            p.height_sd_m,
            crate::body::anthropometry::ADULT_STATURE_SD_M
        );
        assert_eq!(
            (p.keypoints_conf, p.t_first_seen),
            ([0.0; NUM_KEYPOINTS], 0.0)
        );
    }

    #[test]
    fn reads_valid_frames_and_skips_blank_lines() {
        let p = format!("{{\"score\":0.9,\"keypoints\":{}}}", kp());
        let text = format!("{}\n{}", frame(0, 0.0, &p), frame(1, 0.033, ""));
        let v = read_all(&text).unwrap();
        assert_eq!(v.len(), 2);
        assert_eq!(v[0].persons[0].keypoints[3], [1.0, 2.0, 0.5]);
        assert!(v[1].persons.is_empty());
    }

    fn err(text: &str) -> String {
        read_all(text).unwrap_err().to_string()
    }

    #[test]
    fn bad_input_names_the_line_and_the_fault() {
        let good = format!("{{\"score\":0.9,\"keypoints\":{}}}", kp());
        let e = err(&format!("{}{{\"frame\": 1,", frame(0, 0.0, "")));
        assert!(
            e.contains("line 2") && e.contains("not a detections frame"),
            "{e}"
        );
        let e = err(&format!("{}{}", frame(0, 1.0, ""), frame(1, 0.5, "")));
        assert!(e.contains("line 2") && e.contains("backwards"), "{e}");
        let short = "{\"score\":0.9,\"keypoints\":[[1,2,0.5]]}";
        let e = err(&frame(0, 0.0, short));
        assert!(
            e.contains("line 1") && e.contains("1 keypoints, expected 17"),
            "{e}"
        );
        let e = err(&frame(0, 0.0, &good.replace("0.5]]", "1.5]]")));
        assert!(e.contains("keypoints[16]: confidence 1.5"), "{e}");
        let e = err(&frame(0, 0.0, &good.replace("0.9", "-0.1")));
        assert!(e.contains("score -0.1"), "{e}");
        let e = err(&frame(0, 0.0, &good).replace("640", "320"));
        assert!(
            e.contains("image is 320x480 but the camera config says 640x480"),
            "{e}"
        );
        // JSON has no NaN literal; a NaN or huge exponent is malformed or infinite.
        let e = err(&frame(
            0,
            0.0,
            &good.replace("[1.0, 2.0, 0.5]]", "[1e999, 2.0, 0.5]]"),
        ));
        assert!(
            e.contains("not finite") || e.contains("not a detections frame"),
            "{e}"
        );
        let e = err(&frame(
            0,
            0.0,
            &good.replace("[1.0, 2.0, 0.5]]", "[NaN, 2.0, 0.5]]"),
        ));
        assert!(e.contains("line 1"), "{e}");
    }
}
