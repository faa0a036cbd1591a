//! The bundled motion capture: 40 CMU clips as COCO-17 keypoint tracks
//! (`data/mocap/*.tsv`, made from the BVH files by `cargo run --example
//! mocap_tracks`, format in `data/mocap/README.md`), compiled into the
//! binary so `mocapd sim` needs no files. This module owns the track
//! format (writing and reading it) and the catalogue: each clip's motion
//! class and whether it is a tuning clip or a held-out one.
//!
//! The held-out part is for reporting only: nothing is tuned on it, and
//! anything learned from clips (a pose prior) is to learn from the tuning
//! clips alone.

use super::mocap::{self, Motion};
use crate::coco::{NAMES, NUM_KEYPOINTS as K};
use glam::DVec3;
use std::fmt::Write as _;
use std::sync::OnceLock;

/// First line of a track file.
const MAGIC: &str = "# mocapd motion track 1";
/// The stature the tracks are stored at, metres.
pub const STORED_STATURE: f64 = 1.75;

/// What a clip's person does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Class {
    Walk,
    Run,
    Jump,
    Dance,
    /// Punching and swordplay.
    Strike,
    /// Bending over, scooping up, lifting.
    Bend,
    Basketball,
}

impl Class {
    pub const ALL: [Class; 7] = [
        Class::Walk,
        Class::Run,
        Class::Jump,
        Class::Dance,
        Class::Strike,
        Class::Bend,
        Class::Basketball,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Class::Walk => "walk",
            Class::Run => "run",
            Class::Jump => "jump",
            Class::Dance => "dance",
            Class::Strike => "strike",
            Class::Bend => "bend",
            Class::Basketball => "basketball",
        }
    }
}

/// Which part of the benchmark a clip belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Part {
    /// Free to tune on and to learn priors from.
    Tune,
    /// Never tuned on: reported beside the tuning part.
    Held,
}

impl Part {
    pub fn name(self) -> &'static str {
        match self {
            Part::Tune => "tune",
            Part::Held => "held-out",
        }
    }
}

/// A catalogue entry: seconds `span` of track `id` (one clip can give a
/// tuning span and a held-out one).
pub struct Clip {
    pub id: &'static str,
    pub class: Class,
    pub part: Part,
    pub span: (f64, f64),
    text: &'static str,
    /// The span's motion at the stored stature, parsed on first use.
    parsed: OnceLock<Motion>,
}

macro_rules! clip {
    ($id:literal, $class:ident, $part:ident) => {
        clip!($id, $class, $part, 0.0, f64::INFINITY)
    };
    ($id:literal, $class:ident, $part:ident, $from:expr, $to:expr) => {
        Clip {
            id: $id,
            class: Class::$class,
            part: Part::$part,
            span: ($from, $to),
            text: include_str!(concat!("../../data/mocap/", $id, ".tsv")),
            parsed: OnceLock::new(),
        }
    };
}

/// Held out: whole subjects where a class has several (walk: subject 7),
/// otherwise other trials, and the last part of the classes that have one
/// long clip (punch, bend). Left out: 03_01 and 03_02, walks on uneven
/// terrain whose feet step 10-30 cm onto and off things, so that on a
/// scene's flat floor the walker floated 13-14 cm above it for most of the
/// clip (their tracks stay in `data/mocap/`; the shipped pose prior was
/// learned with them, tuning clips both).
pub static CLIPS: [Clip; 40] = [
    clip!("02_01", Walk, Tune),
    clip!("05_01", Walk, Tune),
    clip!("08_01", Walk, Tune),
    clip!("08_07", Walk, Tune),
    clip!("08_11", Walk, Tune),
    clip!("07_01", Walk, Held),
    clip!("07_04", Walk, Held),
    clip!("08_05", Walk, Held),
    clip!("09_01", Run, Tune),
    clip!("09_03", Run, Tune),
    clip!("09_05", Run, Tune),
    clip!("09_08", Run, Tune),
    clip!("02_03", Run, Held),
    clip!("09_11", Run, Held),
    clip!("02_04", Jump, Tune),
    clip!("13_10", Jump, Tune),
    clip!("13_11", Jump, Tune),
    clip!("13_13", Jump, Tune),
    clip!("13_32", Jump, Tune),
    clip!("13_40", Jump, Tune),
    clip!("13_41", Jump, Tune),
    clip!("13_39", Jump, Held),
    clip!("13_42", Jump, Held),
    clip!("14_07", Jump, Held),
    clip!("05_02", Dance, Tune),
    clip!("05_10", Dance, Tune),
    clip!("05_12", Dance, Tune),
    clip!("05_20", Dance, Tune),
    clip!("05_06", Dance, Held),
    clip!("05_17", Dance, Held),
    clip!("02_05", Strike, Tune, 0.0, 9.0),
    clip!("02_05", Strike, Held, 9.0, f64::INFINITY),
    clip!("02_09", Strike, Held),
    clip!("02_06", Bend, Tune, 0.0, 11.0),
    clip!("02_06", Bend, Held, 11.0, f64::INFINITY),
    clip!("06_02", Basketball, Tune),
    clip!("06_06", Basketball, Tune),
    clip!("06_14", Basketball, Tune),
    clip!("06_10", Basketball, Held),
    clip!("06_15", Basketball, Held),
];

/// The clips of a class in a part, in catalogue order.
pub fn of(class: Class, part: Part) -> Vec<&'static Clip> {
    (CLIPS.iter())
        .filter(|c| c.class == class && c.part == part)
        .collect()
}

impl Clip {
    /// The span's motion at `stature` metres.
    pub fn motion(&self, stature: f64) -> Motion {
        let m = self.parsed.get_or_init(|| {
            let m = read(self.text).unwrap_or_else(|e| panic!("data/mocap/{}.tsv: {e}", self.id));
            m.span(self.span.0, self.span.1)
        });
        m.scaled(stature)
    }
}

#[derive(Debug, thiserror::Error)]
#[error("line {line}: {what}")]
pub struct TrackError {
    pub line: usize,
    pub what: String,
}

/// The column names: `nose_x`, `nose_y`, `nose_z`, `left_eye_x`, ...
fn columns() -> Vec<String> {
    let axes = NAMES
        .iter()
        .flat_map(|n| ["x", "y", "z"].map(|a| format!("{n}_{a}")));
    axes.collect()
}

/// `m` as a track file: `header` lines (`key value`, e.g. the source) after
/// the format's own, then a line of column names and one line a frame of
/// millimetres.
pub fn write(m: &Motion, header: &[(&str, String)]) -> String {
    let mut out = format!(
        "{MAGIC}\n# rig {}\n# fps {}\n# stature {}\n",
        m.rig, m.fps, m.stature
    );
    for (k, v) in header {
        writeln!(out, "# {k} {v}").expect("a String takes writes");
    }
    out += &columns().join("\t");
    for f in &m.frames {
        let mm = f
            .iter()
            .flat_map(|p| p.to_array().map(|v| (v * 1000.0).round() as i64));
        let text: Vec<String> = mm.map(|v| v.to_string()).collect();
        out.push('\n');
        out += &text.join("\t");
    }
    out.push('\n');
    out
}

/// Reads a track file written by [`write`].
pub fn read(text: &str) -> Result<Motion, TrackError> {
    let err = |line: usize, what: String| TrackError { line, what };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    match lines.next() {
        Some((_, MAGIC)) => {}
        _ => return Err(err(1, format!("not a motion track (want \"{MAGIC}\")"))),
    }
    let (mut rig, mut fps, mut stature) = (None, None, None);
    let mut frames = Vec::new();
    let cols = columns();
    for (n, line) in lines {
        if let Some(h) = line.strip_prefix("# ") {
            let (k, v) = h.split_once(' ').unwrap_or((h, ""));
            let num = || {
                (v.parse::<f64>().ok())
                    .filter(|x| *x > 0.0 && x.is_finite())
                    .ok_or_else(|| err(n, format!("{k} \"{v}\" is not a positive number")))
            };
            match k {
                "rig" => {
                    rig = Some(
                        mocap::rig_name(v).ok_or_else(|| err(n, format!("unknown rig \"{v}\"")))?,
                    )
                }
                "fps" => fps = Some(num()?),
                "stature" => stature = Some(num()?),
                _ => {}
            }
            continue;
        }
        if line.starts_with("nose_x") {
            if line.split('\t').ne(cols.iter().map(String::as_str)) {
                return Err(err(n, format!("columns are not {}", cols.join(" "))));
            }
            continue;
        }
        let v: Result<Vec<f64>, _> = line.split('\t').map(str::parse::<f64>).collect();
        match v {
            Ok(v) if v.len() == 3 * K => frames.push(std::array::from_fn(|k| {
                DVec3::new(v[3 * k], v[3 * k + 1], v[3 * k + 2]) / 1000.0
            })),
            _ => {
                return Err(err(
                    n,
                    format!("want {} whole millimetres separated by tabs", 3 * K),
                ))
            }
        }
    }
    let missing = |k: &str| err(0, format!("no \"# {k}\" line"));
    if frames.is_empty() {
        return Err(err(0, "no frames".into()));
    }
    Ok(Motion {
        rig: rig.ok_or_else(|| missing("rig"))?,
        fps: fps.ok_or_else(|| missing("fps"))?,
        stature: stature.ok_or_else(|| missing("stature"))?,
        frames,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_track_reads_back_what_was_written_to_the_millimetre() {
        let m = mocap::tests::cmu_walk(1.75);
        let text = write(&m, &[("clip", "02_01".into())]);
        let back = read(&text).unwrap();
        assert_eq!(
            (back.rig, back.fps, back.stature),
            (m.rig, m.fps, m.stature)
        );
        assert_eq!(back.frames.len(), m.frames.len());
        for (a, b) in back.frames.iter().zip(&m.frames) {
            assert!(a
                .iter()
                .zip(b)
                .all(|(p, q)| (*p - *q).abs().max_element() <= 0.0005));
        }
        // The bundled track of the same clip is this one.
        let bundled = CLIPS.iter().find(|c| c.id == "02_01").unwrap();
        assert_eq!(read(bundled.text).unwrap().frames, back.frames);
    }

    #[test]
    fn bad_tracks_are_named_by_line() {
        let m = mocap::tests::cmu_walk(1.75);
        let good = write(&m, &[]);
        let e = read("hello\n").unwrap_err();
        assert!(e.to_string().contains("not a motion track"), "{e}");
        let cut = good.replacen("\t", " ", 60);
        let e = read(&cut).unwrap_err().to_string();
        assert!(e.contains("line 5:") || e.contains("line 6:"), "{e}");
        let e = read(&good.replace("# rig cgspeed Daz", "# rig Mixamo"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2: unknown rig \"Mixamo\""), "{e}");
        let e = read(&good.replace("# fps 30", "# fps -3"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3: fps \"-3\""), "{e}");
        let header_only: String = good.lines().take(5).map(|l| format!("{l}\n")).collect();
        assert!(read(&header_only)
            .unwrap_err()
            .to_string()
            .contains("no frames"));
    }

    #[test]
    fn every_bundled_clip_reads_and_every_class_has_both_parts() {
        for c in &CLIPS {
            let m = c.motion(1.6);
            let s = m.frames.len() as f64 / m.fps;
            assert!(m.fps == 30.0 && s > 0.9, "{} lasts {s} s", c.id);
            let low = (m.frames.iter())
                .map(|f| f[15].y.min(f[16].y))
                .fold(9.0, f64::min);
            let ankle = crate::body::BodyDims::from_stature(1.6).ankle_height;
            assert!((low - ankle).abs() < 0.002, "{}: lowest ankle {low}", c.id);
        }
        for class in Class::ALL {
            for part in [Part::Tune, Part::Held] {
                assert!(
                    !of(class, part).is_empty(),
                    "{} {}",
                    class.name(),
                    part.name()
                );
            }
        }
        // Every walker stands on the scene's floor: the lower ankle, while
        // it stays still, within 3 cm of ankle height in 90 % of such
        // frames (uneven-terrain walks rose 23-30 cm, tilted floors 4-6).
        let dims = crate::body::BodyDims::from_stature(1.75);
        for c in CLIPS.iter().filter(|c| c.class == Class::Walk) {
            let m = c.motion(1.75).with_body(&dims);
            let mut lifts: Vec<f64> = mocap::stance_ankles(&m.frames, m.fps)
                .map(|(_, p)| p.y - dims.ankle_height)
                .collect();
            lifts.sort_by(f64::total_cmp);
            let p90 = lifts[lifts.len() * 9 / 10];
            assert!(p90 < 0.03, "{}: stance ankles {p90} m up", c.id);
        }
        // No span is in both parts.
        for a in CLIPS.iter().filter(|c| c.part == Part::Held) {
            for b in CLIPS
                .iter()
                .filter(|c| c.part == Part::Tune && c.id == a.id)
            {
                assert!(b.span.1 <= a.span.0 || a.span.1 <= b.span.0, "{}", a.id);
            }
        }
    }
}
