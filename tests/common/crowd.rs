//! Crowd scenes made from real footage with ffmpeg, shared by tests/crowd.rs
//! and benches/crowd.rs (`#[path]`). Every scene repeats the carphone clip
//! (one man in each of its 120 frames, checked by eye, with the detector
//! agreeing on every frame) in a grid, so each cell holds exactly one real
//! person and the cells are the hand-checked boxes: a detection counts for
//! the cell its seen keypoints' centre lies in.
//!
//! - `mosaic`: consecutive frames side by side (ffmpeg's `tile`), full size;
//! - `far`: the same, each frame shrunk so the man is `person_px` tall,
//!   spread over a larger grey frame;
//! - `crowd`: one clip of 120 frames, nine copies of carphone each started
//!   13 frames later than the one before (the clip then runs backwards and
//!   mirrored, so no copy runs out), for the tracker.

#![allow(dead_code)] // each test crate uses part of it

use mocapd::formats::DetPerson;
use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// carphone's frame and frame count.
const W: u32 = 176;
const H: u32 = 144;
const FRAMES: u32 = 120;

/// A cell of a scene: where one person is (frame px).
#[derive(Debug, Clone, Copy)]
pub struct Cell {
    pub x: f64,
    pub y: f64,
    pub w: f64,
    pub h: f64,
}

/// A clip and where its people are (the same cells in every frame).
#[derive(Debug, Clone)]
pub struct Scene {
    pub name: String,
    pub path: PathBuf,
    pub width: u32,
    pub height: u32,
    pub frames: u32,
    pub cells: Vec<Cell>,
}

/// Makes `dir/name.y4m` of `frames` frames with the ffmpeg `filter` on
/// carphone: a `width` x `height` scene with people in `cells`.
fn scene(
    dir: &Path,
    name: &str,
    filter: &str,
    frames: u32,
    size: (u32, u32),
    cells: Vec<Cell>,
) -> Scene {
    let path = dir.join(format!("{name}.y4m"));
    let ok = Command::new("ffmpeg")
        .args(["-loglevel", "error", "-y", "-i"])
        .arg(Path::new(ROOT).join("target/clips/carphone_pristine.y4m"))
        .args(["-filter_complex", filter, "-frames:v", &frames.to_string()])
        .args(["-pix_fmt", "yuv420p"])
        .arg(&path)
        .status()
        .expect("ffmpeg runs (run scripts/setup.sh)")
        .success();
    assert!(ok, "ffmpeg made no {}", path.display());
    Scene {
        name: name.into(),
        path,
        width: size.0,
        height: size.1,
        frames,
        cells,
    }
}

/// `cols` x `rows` equal cells of `cw` x `ch`, `gap` px apart, the grid
/// centred in a `w` x `h` frame.
fn cells(cols: u32, rows: u32, (cw, ch): (u32, u32), gap: u32, (w, h): (u32, u32)) -> Vec<Cell> {
    let (gw, gh) = (cols * cw + (cols - 1) * gap, rows * ch + (rows - 1) * gap);
    let (x0, y0) = ((w - gw) / 2, (h - gh) / 2);
    (0..rows)
        .flat_map(|r| (0..cols).map(move |c| (c, r)))
        .map(|(c, r)| Cell {
            x: (x0 + c * (cw + gap)) as f64,
            y: (y0 + r * (ch + gap)) as f64,
            w: cw as f64,
            h: ch as f64,
        })
        .collect()
}

/// `cols` x `rows` consecutive carphone frames a frame, full size: as many
/// frames as the clip fills.
pub fn mosaic(dir: &Path, cols: u32, rows: u32) -> Scene {
    let size = (cols * W, rows * H);
    scene(
        dir,
        &format!("mosaic{}", cols * rows),
        &format!("tile={cols}x{rows}"),
        FRAMES / (cols * rows),
        size,
        cells(cols, rows, (W, H), 0, size),
    )
}

/// `cols` x `rows` consecutive carphone frames a frame, each shrunk so the
/// man (who fills carphone's height) is `person_px` tall, the cells spread
/// evenly over a grey `width` x `height` frame.
pub fn far(dir: &Path, cols: u32, rows: u32, person_px: u32, (width, height): (u32, u32)) -> Scene {
    let ch = person_px & !1;
    let cw = (ch * W / H) & !1;
    let gap = ((width - cols * cw) / cols).min((height - rows * ch) / rows) & !1;
    let cells = cells(cols, rows, (cw, ch), gap, (width, height));
    let (x0, y0) = (cells[0].x as u32, cells[0].y as u32);
    scene(
        dir,
        &format!("far{person_px}"),
        &format!(
            "scale={cw}:{ch},tile={cols}x{rows}:padding={gap}:color=gray,\
             pad={width}:{height}:{x0}:{y0}:color=gray"
        ),
        FRAMES / (cols * rows),
        (width, height),
        cells,
    )
}

/// Nine people for 120 frames: carphone nine times in a 3x3 grid, the k-th
/// copy 13 k frames on (running on backwards and mirrored where the clip
/// ends), so no two cells show the same frame.
pub fn crowd(dir: &Path) -> Scene {
    let mut f =
        String::from("[0]split=2[a][b];[b]reverse,hflip[r];[a][r]concat=n=2:v=1:a=0,split=9");
    for k in 0..9 {
        f += &format!("[p{k}]");
    }
    for k in 0..9 {
        let s = 13 * k;
        f += &format!(
            ";[p{k}]trim=start_frame={s}:end_frame={},setpts=PTS-STARTPTS[c{k}]",
            s + FRAMES
        );
    }
    f += ";";
    for k in 0..9 {
        f += &format!("[c{k}]");
    }
    f += "xstack=inputs=9:grid=3x3";
    let size = (3 * W, 3 * H);
    scene(
        dir,
        "crowd9",
        &f,
        FRAMES,
        size,
        cells(3, 3, (W, H), 0, size),
    )
}

/// Detections with at least this score count.
pub const MIN_SCORE: f64 = 0.25;

/// A frame's detections against the cells.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tally {
    /// People in view (cells), and those found.
    pub people: usize,
    pub found: usize,
    /// More than one detection in a cell (a person seen twice, e.g. at a
    /// tile's seam).
    pub duplicates: usize,
    /// Detections in no cell.
    pub strays: usize,
}

impl std::ops::AddAssign for Tally {
    fn add_assign(&mut self, o: Tally) {
        self.people += o.people;
        self.found += o.found;
        self.duplicates += o.duplicates;
        self.strays += o.strays;
    }
}

impl std::iter::Sum for Tally {
    fn sum<I: Iterator<Item = Tally>>(it: I) -> Tally {
        it.fold(Tally::default(), |mut all, t| {
            all += t;
            all
        })
    }
}

impl Tally {
    pub fn recall(&self) -> f64 {
        self.found as f64 / self.people.max(1) as f64
    }
}

/// The centre of a detection's seen keypoints (all of them when none is).
fn centre(d: &DetPerson) -> (f64, f64) {
    let seen: Vec<&[f64; 3]> = d.keypoints.iter().filter(|k| k[2] > 0.3).collect();
    let pts: Vec<&[f64; 3]> = if seen.is_empty() {
        d.keypoints.iter().collect()
    } else {
        seen
    };
    let n = pts.len() as f64;
    (
        pts.iter().map(|k| k[0]).sum::<f64>() / n,
        pts.iter().map(|k| k[1]).sum::<f64>() / n,
    )
}

/// One frame's detections (score >= MIN_SCORE) against the scene's cells.
pub fn tally(scene: &Scene, persons: &[DetPerson]) -> Tally {
    let mut per_cell = vec![0usize; scene.cells.len()];
    let mut t = Tally {
        people: scene.cells.len(),
        ..Tally::default()
    };
    for d in persons.iter().filter(|d| d.score >= MIN_SCORE) {
        let (x, y) = centre(d);
        match scene
            .cells
            .iter()
            .position(|c| (c.x..c.x + c.w).contains(&x) && (c.y..c.y + c.h).contains(&y))
        {
            Some(i) => per_cell[i] += 1,
            None => t.strays += 1,
        }
    }
    t.found = per_cell.iter().filter(|&&n| n > 0).count();
    t.duplicates = per_cell.iter().map(|&n| n.saturating_sub(1)).sum();
    t
}
