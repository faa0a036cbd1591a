//! BioVision Hierarchy (BVH) motion capture: parsing the HIERARCHY and
//! MOTION sections, and forward kinematics to each joint's position in the
//! file's world frame, frame by frame. The benchmark's real motion (the CMU
//! clips of `../shared/mocap/`) comes in through here; which joint is which
//! COCO keypoint is `mocap`'s business.
//!
//! Conventions, as the CMU exports use them: a joint's rotation channels
//! apply in the order listed (`Zrotation Xrotation Yrotation` is
//! Rz * Rx * Ry), in degrees; position channels (the root's) are added to
//! its offset; world = parent's world * (translation, rotation).

use glam::{DMat3, DVec3};

/// One degree of freedom of a joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    Xpos,
    Ypos,
    Zpos,
    Xrot,
    Yrot,
    Zrot,
}

impl Channel {
    fn parse(s: &str) -> Option<Channel> {
        Some(match s {
            "Xposition" => Channel::Xpos,
            "Yposition" => Channel::Ypos,
            "Zposition" => Channel::Zpos,
            "Xrotation" => Channel::Xrot,
            "Yrotation" => Channel::Yrot,
            "Zrotation" => Channel::Zrot,
            _ => return None,
        })
    }
}

/// A joint of the hierarchy.
#[derive(Debug, Clone)]
pub struct Joint {
    pub name: String,
    /// Index of the parent joint; None for the root.
    pub parent: Option<usize>,
    pub offset: DVec3,
    pub channels: Vec<Channel>,
    /// Where this joint's channels start in a frame's values.
    pub first: usize,
}

/// A parsed BVH file.
#[derive(Debug, Clone)]
pub struct Bvh {
    /// Parents before children, in file order.
    pub joints: Vec<Joint>,
    /// Seconds a frame, as the file says.
    pub frame_time: f64,
    /// Values per frame (all joints' channels).
    pub stride: usize,
    values: Vec<f64>,
}

#[derive(Debug, thiserror::Error)]
#[error("BVH line {line}: {message}")]
pub struct BvhError {
    pub line: usize,
    pub message: String,
}

/// Whitespace-separated tokens with their line numbers.
struct Tokens<'a> {
    words: std::iter::Peekable<Box<dyn Iterator<Item = (usize, &'a str)> + 'a>>,
    line: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Tokens<'a> {
        let it: Box<dyn Iterator<Item = (usize, &'a str)>> = Box::new(
            text.lines()
                .enumerate()
                .flat_map(|(n, l)| l.split_whitespace().map(move |w| (n + 1, w))),
        );
        Tokens {
            words: it.peekable(),
            line: 1,
        }
    }

    fn err<T>(&self, message: impl Into<String>) -> Result<T, BvhError> {
        Err(BvhError {
            line: self.line,
            message: message.into(),
        })
    }

    fn next(&mut self, what: &str) -> Result<&'a str, BvhError> {
        match self.words.next() {
            Some((n, w)) => {
                self.line = n;
                Ok(w)
            }
            None => self.err(format!("the file ends where {what} was expected")),
        }
    }

    fn expect(&mut self, word: &str) -> Result<(), BvhError> {
        let w = self.next(word)?;
        if w != word {
            return self.err(format!("expected {word}, found {w:?}"));
        }
        Ok(())
    }

    fn number(&mut self, what: &str) -> Result<f64, BvhError> {
        let w = self.next(what)?;
        match w.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => self.err(format!("{what}: {w:?} is not a number")),
        }
    }

    fn vec3(&mut self, what: &str) -> Result<DVec3, BvhError> {
        Ok(DVec3::new(
            self.number(what)?,
            self.number(what)?,
            self.number(what)?,
        ))
    }
}

impl Bvh {
    pub fn parse(text: &str) -> Result<Bvh, BvhError> {
        let mut t = Tokens::new(text);
        t.expect("HIERARCHY")?;
        t.expect("ROOT")?;
        let mut joints = Vec::new();
        let mut stride = 0;
        joint(&mut t, None, &mut joints, &mut stride)?;
        t.expect("MOTION")?;
        t.expect("Frames:")?;
        let n = t.number("the frame count")?;
        if n < 1.0 || n.fract() != 0.0 {
            return t.err(format!("Frames: {n} is not a positive whole number"));
        }
        t.expect("Frame")?;
        t.expect("Time:")?;
        let frame_time = t.number("the frame time")?;
        if frame_time <= 0.0 {
            return t.err(format!("Frame Time: {frame_time} must be positive"));
        }
        let n = n as usize;
        let mut values = Vec::with_capacity(n * stride);
        for f in 0..n {
            for _ in 0..stride {
                values.push(t.number(&format!("a value of frame {f}"))?);
            }
        }
        if let Some((line, w)) = t.words.next() {
            return Err(BvhError {
                line,
                message: format!("{w:?} after the {n} frames the header announced"),
            });
        }
        Ok(Bvh {
            joints,
            frame_time,
            stride,
            values,
        })
    }

    pub fn frames(&self) -> usize {
        self.values.len() / self.stride.max(1)
    }

    pub fn find(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Every joint's world position at `frame` (< `frames()`), into `out`.
    pub fn positions(&self, frame: usize, out: &mut Vec<DVec3>) {
        let v = &self.values[frame * self.stride..(frame + 1) * self.stride];
        let mut rot: Vec<DMat3> = Vec::with_capacity(self.joints.len());
        out.clear();
        for j in &self.joints {
            let (mut local_t, mut local_r) = (j.offset, DMat3::IDENTITY);
            for (k, c) in j.channels.iter().enumerate() {
                let x = v[j.first + k];
                match c {
                    Channel::Xpos => local_t.x += x,
                    Channel::Ypos => local_t.y += x,
                    Channel::Zpos => local_t.z += x,
                    Channel::Xrot => local_r *= DMat3::from_rotation_x(x.to_radians()),
                    Channel::Yrot => local_r *= DMat3::from_rotation_y(x.to_radians()),
                    Channel::Zrot => local_r *= DMat3::from_rotation_z(x.to_radians()),
                }
            }
            let (p, r) = match j.parent {
                Some(i) => (out[i] + rot[i] * local_t, rot[i] * local_r),
                None => (local_t, local_r),
            };
            out.push(p);
            rot.push(r);
        }
    }
}

/// Parses a joint (after its ROOT or JOINT keyword) and its children.
fn joint(
    t: &mut Tokens,
    parent: Option<usize>,
    joints: &mut Vec<Joint>,
    stride: &mut usize,
) -> Result<(), BvhError> {
    let name = t.next("a joint name")?.to_string();
    t.expect("{")?;
    t.expect("OFFSET")?;
    let offset = t.vec3(&format!("{name}'s offset"))?;
    t.expect("CHANNELS")?;
    let n = t.number(&format!("{name}'s channel count"))?;
    if !(0.0..=6.0).contains(&n) || n.fract() != 0.0 {
        return t.err(format!("{name}: CHANNELS {n} must be 0 to 6"));
    }
    let mut channels = Vec::new();
    for _ in 0..n as usize {
        let w = t.next("a channel")?;
        match Channel::parse(w) {
            Some(c) => channels.push(c),
            None => return t.err(format!("{name}: {w:?} is not a channel")),
        }
    }
    let me = joints.len();
    joints.push(Joint {
        name,
        parent,
        offset,
        first: *stride,
        channels,
    });
    *stride += n as usize;
    loop {
        match t.next("JOINT, End Site or }")? {
            "JOINT" => joint(t, Some(me), joints, stride)?,
            "End" => {
                t.expect("Site")?;
                t.expect("{")?;
                t.expect("OFFSET")?;
                t.vec3("an end site's offset")?;
                t.expect("}")?;
            }
            "}" => return Ok(()),
            w => return t.err(format!("expected JOINT, End Site or }}, found {w:?}")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A root with an arm of two bones along x, the elbow bending about z.
    const ARM: &str = "HIERARCHY
ROOT hip
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT shoulder
  {
    OFFSET 10 0 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT elbow
    {
      OFFSET 5 0 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET 4 0 0
      }
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0083333
0 90 0 0 0 0 0 0 0 0 0 0
1 90 0 90 0 0 0 0 0 90 0 0
";

    #[test]
    fn forward_kinematics_follows_the_channels() {
        let b = Bvh::parse(ARM).unwrap();
        assert_eq!((b.joints.len(), b.stride, b.frames()), (3, 12, 2));
        assert_eq!(b.joints[2].parent, Some(1));
        assert!((b.frame_time - 0.0083333).abs() < 1e-12);
        let mut p = Vec::new();
        b.positions(0, &mut p);
        let near = |a: DVec3, b: [f64; 3]| (a - DVec3::from(b)).length() < 1e-9;
        assert!(near(p[0], [0.0, 90.0, 0.0]) && near(p[1], [10.0, 90.0, 0.0]));
        assert!(near(p[2], [15.0, 90.0, 0.0]), "{:?}", p[2]);
        // The root turned 90 degrees about z and moved 1 along x; the
        // elbow's own 90 degrees do not move the elbow.
        b.positions(1, &mut p);
        assert!(near(p[0], [1.0, 90.0, 0.0]), "{:?}", p[0]);
        assert!(near(p[1], [1.0, 100.0, 0.0]), "{:?}", p[1]);
        assert!(near(p[2], [1.0, 105.0, 0.0]), "{:?}", p[2]);
        assert_eq!(b.find("elbow"), Some(2));
    }

    #[test]
    fn bad_files_name_the_line_and_what_is_wrong() {
        let e = |s: &str| Bvh::parse(s).unwrap_err().to_string();
        assert!(
            e("HIERARCHY\nROOT").contains("line 2"),
            "{}",
            e("HIERARCHY\nROOT")
        );
        let bad = ARM.replace("Xrotation Yrotation\n  JOINT", "Xrotation Yrot\n  JOINT");
        assert!(e(&bad).contains("\"Yrot\" is not a channel"), "{}", e(&bad));
        let short = ARM.replace("1 90 0 90 0 0 0 0 0 90 0 0\n", "1 90 0\n");
        let m = e(&short);
        assert!(m.contains("line 25") && m.contains("frame 1"), "{m}");
        let nan = ARM.replace("Frame Time: 0.0083333", "Frame Time: x");
        assert!(e(&nan).contains("the frame time"), "{}", e(&nan));
        let extra = format!("{ARM}5\n");
        assert!(e(&extra).contains("after the 2 frames"), "{}", e(&extra));
    }

    /// CMU 02_01 (a walk, 120 fps, cm): a real file reads, and its motion
    /// is a person walking upright.
    #[test]
    fn a_real_cmu_walk_reads_and_walks() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/mocap/02_01.bvh");
        let b = Bvh::parse(&std::fs::read_to_string(path).unwrap()).unwrap();
        assert_eq!((b.joints.len(), b.frames()), (43, 344));
        assert_eq!(b.stride, 6 + 42 * 3);
        assert!((1.0 / b.frame_time - 120.0).abs() < 0.01);
        let j = |n: &str| b.find(n).unwrap_or_else(|| panic!("{n}"));
        let (hip, head, lfoot, rfoot) = (j("hip"), j("head"), j("lFoot"), j("rFoot"));
        let mut p = Vec::new();
        let (mut first, mut last, mut low, mut tall) = (DVec3::ZERO, DVec3::ZERO, f64::MAX, 0.0f64);
        // Frames 0-5 are the rest pose and the ramp into the motion.
        for f in 6..b.frames() {
            b.positions(f, &mut p);
            if f == 6 {
                first = p[hip];
            }
            last = p[hip];
            let foot = p[lfoot].y.min(p[rfoot].y);
            low = low.min(foot);
            assert!(p[head].y > p[hip].y + 40.0, "upright at frame {f}");
            tall = tall.max(p[head].y - foot);
        }
        // 2.8 s of walking: 2.5-5 m along the floor, the hip at a steady height.
        let walked = (last - first).with_y(0.0).length();
        assert!((250.0..500.0).contains(&walked), "{walked}");
        assert!((first.y - last.y).abs() < 10.0);
        // Ankle to the head joint: a grown man's 130-170 cm.
        assert!((130.0..170.0).contains(&tall), "{tall}");
        assert!(low.abs() < 20.0, "the feet near the floor: {low}");
    }
}
