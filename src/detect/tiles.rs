//! Tiled inference for crowds and far people. The model returns at most six
//! persons and sees the frame through its square input, so a crowd is cut
//! at six and a far person shrinks below what it was trained on. Tiles are
//! overlapping parts of the frame, each letterboxed into the input like a
//! frame of its own: a person is seen up to `cols` times larger, and each
//! tile finds up to six more.
//!
//! This module owns the geometry (`grid`), the choice of the tiles to run on
//! a frame (`TilePlan`: always, or only when the full-frame pass saturates,
//! sees small people, or a periodic scan is due, within a fixed number of
//! inferences a frame, rotating through the grid when it holds more), and
//! the merge of the tiles' detections with the full-frame pass (`merge`:
//! one detection per person, by keypoint similarity, the whole person
//! kept over one cut by a tile's edge), the removal of a person the
//! model returned twice in one pass (`dedupe`), and the tiles' last
//! detections carried over the frames of a sweep that skip them (`Carried`).

use super::decode::MAX_PERSONS;
use crate::coco::{bounds, boxes_overlap, oks};
use crate::formats::DetPerson;
use glam::DVec2;

/// A part of the frame, in frame pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    pub x: u32,
    pub y: u32,
    pub w: u32,
    pub h: u32,
}

/// `cols` x `rows` equal tiles covering a `w` x `h` frame, neighbours
/// overlapping by `overlap` (a fraction of the tile's side), row by row.
pub fn grid(w: u32, h: u32, cols: u32, rows: u32, overlap: f64) -> Vec<Rect> {
    let side = |len: u32, n: u32| {
        let n = n.max(1) as f64;
        ((len as f64 / (n - (n - 1.0) * overlap)).ceil() as u32).clamp(1, len)
    };
    let (tw, th) = (side(w, cols), side(h, rows));
    let at = |i: u32, n: u32, len: u32, t: u32| {
        if n <= 1 {
            0
        } else {
            ((i as f64 * (len - t) as f64 / (n - 1) as f64).round()) as u32
        }
    };
    let mut out = Vec::with_capacity((cols * rows) as usize);
    for r in 0..rows.max(1) {
        for c in 0..cols.max(1) {
            out.push(Rect {
                x: at(c, cols, w, tw),
                y: at(r, rows, h, th),
                w: tw,
                h: th,
            });
        }
    }
    out
}

/// When tiles run (`[detector] tiles`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TileMode {
    /// Never: the full-frame pass only.
    Off,
    /// The default: when the full-frame pass saturates (six persons), sees a person
    /// smaller than `tile_below_px`, found someone in tiles the frame
    /// before, or every `tile_every` frames.
    #[default]
    Auto,
    /// On every frame.
    Always,
}

/// The tile settings (`[detector]` keys, validated by the config).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TileSettings {
    pub mode: TileMode,
    pub cols: u32,
    pub rows: u32,
    pub overlap: f64,
    /// Inferences a frame at most, the full-frame pass included.
    pub max_inferences: u32,
    /// Auto: a periodic scan every this many frames (0 = none).
    pub every: u32,
    /// Auto: a person shorter than this in the full pass's input (px) is
    /// small.
    pub below_px: f64,
}

/// Why tiles ran on a frame (for the stats).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Why {
    Always,
    Saturated,
    Small,
    Found,
    Scan,
}

impl Why {
    pub const ALL: [Why; 5] = [
        Why::Always,
        Why::Saturated,
        Why::Small,
        Why::Found,
        Why::Scan,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Why::Always => "always",
            Why::Saturated => "saturated",
            Why::Small => "small",
            Why::Found => "found",
            Why::Scan => "scan",
        }
    }
}

/// How many frames ran tiles for each reason, e.g. "small 12, scan 8"
/// ("none" when no frame did).
pub fn why_counts(whys: impl Iterator<Item = Option<Why>>) -> String {
    let mut n = [0u64; Why::ALL.len()];
    for w in whys.flatten() {
        n[w as usize] += 1;
    }
    let parts: Vec<String> = Why::ALL
        .iter()
        .zip(n)
        .filter(|(_, k)| *k > 0)
        .map(|(w, k)| format!("{} {k}", w.name()))
        .collect();
    if parts.is_empty() {
        "none".into()
    } else {
        parts.join(", ")
    }
}

/// Chooses the tiles of each frame.
#[derive(Debug)]
pub struct TilePlan {
    s: TileSettings,
    /// The grid for the frame size it was made for.
    tiles: Vec<Rect>,
    size: (u32, u32),
    /// Where the rotation through the grid goes on.
    next: usize,
    since_scan: u32,
    /// Tiles found someone the full pass did not, last time they ran.
    found: bool,
    chosen: Vec<Rect>,
}

impl TilePlan {
    pub fn new(s: TileSettings) -> TilePlan {
        TilePlan {
            s,
            tiles: Vec::new(),
            size: (0, 0),
            next: 0,
            since_scan: 0,
            found: false,
            chosen: Vec::new(),
        }
    }

    /// The tiles to run on a `w` x `h` frame after the full-frame pass
    /// found `full` (its input scale `scale`, input px per frame px), and
    /// why; empty when none.
    pub fn choose(
        &mut self,
        w: u32,
        h: u32,
        full: &[DetPerson],
        scale: f64,
    ) -> (&[Rect], Option<Why>) {
        self.chosen.clear();
        self.since_scan = self.since_scan.saturating_add(1);
        let why = match self.s.mode {
            TileMode::Off => None,
            TileMode::Always => Some(Why::Always),
            TileMode::Auto => {
                let small = full.iter().any(|d| extent_px(d) * scale < self.s.below_px);
                if full.len() >= MAX_PERSONS {
                    Some(Why::Saturated)
                } else if small {
                    Some(Why::Small)
                } else if self.found {
                    Some(Why::Found)
                } else if self.s.every > 0 && self.since_scan >= self.s.every {
                    Some(Why::Scan)
                } else {
                    None
                }
            }
        };
        let budget = self.s.max_inferences.saturating_sub(1) as usize;
        if why.is_none() || budget == 0 {
            return (&self.chosen, None);
        }
        if self.size != (w, h) {
            self.tiles = grid(w, h, self.s.cols, self.s.rows, self.s.overlap);
            self.size = (w, h);
            self.next = 0;
        }
        let n = self.tiles.len();
        for i in 0..budget.min(n) {
            self.chosen.push(self.tiles[(self.next + i) % n]);
        }
        self.next = (self.next + budget.min(n)) % n;
        if why == Some(Why::Scan) && self.next == 0 {
            self.since_scan = 0;
        }
        (&self.chosen, why)
    }

    /// After the merge: whether the tiles added anyone the full pass missed.
    pub fn found(&mut self, added: bool) {
        self.found = added;
    }

    /// Frames a sweep of the whole grid takes (1 when every tile runs each
    /// frame).
    pub fn rotation(&self) -> u64 {
        let budget = self.s.max_inferences.saturating_sub(1).max(1) as usize;
        self.tiles.len().div_ceil(budget).max(1) as u64
    }
}

/// The last detections of each tile, carried to the frames of a sweep that
/// do not run it, so a person only a tile sees stays in every frame while
/// the grid is swept (a tracker would drop them on the frames between).
#[derive(Debug, Default)]
pub struct Carried {
    /// Per tile: when it last ran (the detector's frame count) and what it
    /// found.
    tiles: Vec<(Rect, u64, Vec<DetPerson>)>,
}

impl Carried {
    /// Forgets everything (tiles stopped, or the grid changed).
    pub fn clear(&mut self) {
        self.tiles.clear();
    }

    /// What `tile` found on frame `at`.
    pub fn keep(&mut self, tile: Rect, at: u64, dets: &[DetPerson]) {
        let i = match self.tiles.iter().position(|(r, _, _)| *r == tile) {
            Some(i) => i,
            None => {
                self.tiles.push((tile, at, Vec::new()));
                self.tiles.len() - 1
            }
        };
        let (_, when, kept) = &mut self.tiles[i];
        *when = at;
        kept.clear();
        kept.extend_from_slice(dets);
    }

    /// Adds to `dets[from..]` the persons of the tiles that did not run on
    /// frame `now` but ran within the last `within` frames, unless they are
    /// already there (the same person by `same_person`). Returns how many.
    pub fn add(&self, dets: &mut Vec<DetPerson>, from: usize, now: u64, within: u64) -> usize {
        let before = dets.len();
        for (_, when, kept) in &self.tiles {
            if *when >= now || now - when > within {
                continue;
            }
            for d in kept {
                if !dets[from..].iter().any(|k| same_person(k, d)) {
                    dets.push(d.clone());
                }
            }
        }
        dets.len() - before
    }
}

/// The size of a detection (frame px): the longer side of its seen
/// keypoints' box. The height alone would call a close face small (five
/// face keypoints span little height but much width); a far person is
/// small both ways.
fn extent_px(d: &DetPerson) -> f64 {
    seen_box(d).map_or(0.0, |(lo, hi)| (hi - lo).max_element())
}

/// Keypoints above this confidence count as seen (the merge, the size of a
/// person).
const SEEN: f64 = 0.3;
/// Two detections sharing at least this many seen keypoints at an OKS of
/// `SAME` or more are one person.
const SHARED: usize = 3;
const SAME: f64 = 0.5;

/// Whether `a` is a part of `b`: fewer seen keypoints, nearly all of them
/// inside `b`'s (a tile that saw a face of someone the frame saw whole).
fn part_of(a: &DetPerson, b: &DetPerson) -> bool {
    let (na, nb) = (seen(a), seen(b));
    if na == 0 || na >= nb {
        return false;
    }
    let Some((lo, hi)) = seen_box(b) else {
        return false;
    };
    let margin = 0.1 * (hi - lo);
    let (lo, hi) = (lo - margin, hi + margin);
    let inside = a
        .keypoints
        .iter()
        .filter(|k| k[2] > SEEN)
        .filter(|k| {
            let p = DVec2::new(k[0], k[1]);
            p.cmpge(lo).all() && p.cmple(hi).all()
        })
        .count();
    inside as f64 >= PART * na as f64
}

/// How many keypoints of `d` are seen.
fn seen(d: &DetPerson) -> usize {
    d.keypoints.iter().filter(|k| k[2] > SEEN).count()
}

/// The share of a part's keypoints that must lie in the whole's box.
const PART: f64 = 0.8;

/// The box (min, max) of a detection's seen keypoints.
fn seen_box(d: &DetPerson) -> Option<(DVec2, DVec2)> {
    bounds(
        d.keypoints
            .iter()
            .filter(|k| k[2] > SEEN)
            .map(|k| DVec2::new(k[0], k[1])),
    )
}

/// Whether the seen boxes of `a` and `b` overlap by at least `OVERLAP` of
/// the smaller one.
fn overlapping(a: &DetPerson, b: &DetPerson) -> bool {
    let (Some(p), Some(q)) = (seen_box(a), seen_box(b)) else {
        return false;
    };
    boxes_overlap(p, q, OVERLAP)
}

/// Seen boxes from different passes overlapping this much are one person.
const OVERLAP: f64 = 0.5;

/// Similar keypoints: at least `SHARED` seen by both at an OKS of `SAME`
/// or more, either way round (the scale is the first one's keypoint box).
/// Two people this alike are one, even within a pass: the model sometimes
/// returns a person twice, keypoints a few pixels apart.
fn similar(a: &DetPerson, b: &DetPerson) -> bool {
    let m = |a: &DetPerson, b: &DetPerson| oks(&a.keypoints, &b.keypoints, SEEN);
    [m(a, b), m(b, a)]
        .into_iter()
        .flatten()
        .any(|(o, n)| n >= SHARED && o >= SAME)
}

/// The same person, seen by two different passes? Similar keypoints, a
/// part of the other, or overlapping boxes.
fn same_person(a: &DetPerson, b: &DetPerson) -> bool {
    similar(a, b) || part_of(a, b) || part_of(b, a) || overlapping(a, b)
}

/// The better of two detections of one person: more seen keypoints (the
/// whole person over a part), then the higher score.
fn better(a: &DetPerson, b: &DetPerson) -> bool {
    (seen(a), a.score) > (seen(b), b.score)
}

/// Drops the repeats among `dets[from..]` (one pass's detections: similar
/// keypoints), keeping the better of each pair. Returns how many went.
pub fn dedupe(dets: &mut Vec<DetPerson>, from: usize) -> usize {
    let before = dets.len();
    let mut i = from;
    while i < dets.len() {
        if let Some(j) = (i + 1..dets.len()).find(|&j| similar(&dets[i], &dets[j])) {
            if better(&dets[j], &dets[i]) {
                dets.swap(i, j);
            }
            dets.remove(j);
        } else {
            i += 1;
        }
    }
    before - dets.len()
}

/// Merges `extra` (the tiles' detections in frame pixels, each with the
/// number of its pass, 1 and up) into `dets[from..]` (the full-frame pass,
/// pass 0). Detections of one pass are merged only when their keypoints are
/// similar (the model keeps people apart within a pass, but now and then
/// returns one twice); across passes, one that matches a kept one
/// (similar keypoints, a part of it, or an overlapping box) is the same
/// person, and the one with more seen keypoints stays (the whole person
/// over a part cut by a tile's edge), the higher score on a tie. Returns
/// how many persons `extra` added.
pub fn merge(dets: &mut Vec<DetPerson>, from: usize, extra: &mut [(u8, DetPerson)]) -> usize {
    // Wholes first, so a part meets the whole it belongs to.
    extra.sort_by(|(_, a), (_, b)| {
        (seen(b), b.score)
            .partial_cmp(&(seen(a), a.score))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    // The pass of each kept detection (the full frame's are 0).
    let mut pass = [0u8; 128];
    let full = dets.len();
    for (p, e) in extra.iter() {
        let kept = &dets[from..];
        let same = kept.iter().enumerate().position(|(i, d)| {
            (pass.get(i).is_none_or(|&q| q != *p) && same_person(d, e)) || similar(d, e)
        });
        match same {
            Some(i) if better(e, &kept[i]) => {
                dets[from + i] = e.clone();
                if let Some(q) = pass.get_mut(i) {
                    *q = *p;
                }
            }
            Some(_) => {}
            None => {
                if let Some(q) = pass.get_mut(dets.len() - from) {
                    *q = *p;
                }
                dets.push(e.clone());
            }
        }
    }
    dets.len() - full
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_covers_the_frame_with_overlapping_tiles() {
        let g = grid(640, 480, 2, 2, 0.25);
        assert_eq!(g.len(), 4);
        // 2 tiles with a quarter overlap span 1.75 tiles.
        assert_eq!((g[0].w, g[0].h), (366, 275));
        assert_eq!((g[1].x, g[1].y), (640 - 366, 0));
        assert_eq!((g[3].x + g[3].w, g[3].y + g[3].h), (640, 480));
        let overlap = g[0].x + g[0].w - g[1].x;
        assert!(overlap as f64 >= 0.25 * 366.0 - 1.0, "{overlap}");
        let one = grid(176, 144, 1, 1, 0.25);
        assert_eq!(
            one,
            [Rect {
                x: 0,
                y: 0,
                w: 176,
                h: 144
            }]
        );
        let wide = grid(1280, 720, 3, 2, 0.2);
        assert_eq!(wide.len(), 6);
        assert!(wide.iter().all(|r| r.x + r.w <= 1280 && r.y + r.h <= 720));
        assert_eq!(wide[2].x + wide[2].w, 1280);
    }

    /// A standing person: 17 keypoints in a column at `x`, from `top`, `h`
    /// px tall, keypoints `from..` seen.
    fn person(x: f64, top: f64, h: f64, from: usize, score: f64) -> DetPerson {
        DetPerson {
            score,
            keypoints: std::array::from_fn(|k| {
                let c = if k >= from { 0.9 } else { 0.0 };
                [x + (k % 2) as f64 * h * 0.15, top + h * k as f64 / 16.0, c]
            }),
        }
    }

    #[test]
    fn merging_keeps_one_detection_per_person_the_whole_one() {
        let mut dets = vec![person(100.0, 50.0, 160.0, 0, 0.6)];
        // The same man from a tile (slightly off), a part of him cut by a
        // tile's edge, and someone new far away.
        let mut extra = vec![
            (1, person(102.0, 51.0, 158.0, 9, 0.7)),
            (2, person(101.0, 50.0, 160.0, 0, 0.5)),
            (2, person(400.0, 80.0, 40.0, 0, 0.4)),
        ];
        assert_eq!(merge(&mut dets, 0, &mut extra), 1);
        assert_eq!(dets.len(), 2);
        assert_eq!(dets[0].score, 0.6, "the whole one of the full pass stays");
        // A part in the full pass is replaced by the whole from a tile.
        let mut dets = vec![person(100.0, 50.0, 160.0, 10, 0.8)];
        let mut extra = vec![(1, person(101.0, 50.0, 160.0, 0, 0.5))];
        assert_eq!(merge(&mut dets, 0, &mut extra), 0);
        assert_eq!((dets.len(), dets[0].score), (1, 0.5));
        // A person the model returned twice in one pass is one.
        let mut dets = vec![person(300.0, 50.0, 160.0, 0, 0.6)];
        let mut again = person(304.0, 53.0, 158.0, 0, 0.5);
        let mut extra = vec![(1, again.clone()), (1, person(301.0, 50.0, 160.0, 0, 0.4))];
        assert_eq!(merge(&mut dets, 0, &mut extra), 0);
        again.score = 0.7;
        let mut full = vec![
            person(300.0, 50.0, 160.0, 0, 0.6),
            again,
            person(90.0, 50.0, 160.0, 0, 0.6),
        ];
        assert_eq!(dedupe(&mut full, 0), 1);
        assert_eq!(
            (full.len(), full[0].score),
            (2, 0.7),
            "the better one stays"
        );
        // Two people side by side in one pass stay two.
        let mut pair = vec![
            person(100.0, 50.0, 160.0, 0, 0.6),
            person(160.0, 50.0, 160.0, 0, 0.6),
        ];
        assert_eq!(dedupe(&mut pair, 0), 0);
        // Two people side by side stay two.
        let mut dets = vec![person(100.0, 50.0, 160.0, 0, 0.6)];
        let mut extra = vec![(1, person(160.0, 50.0, 160.0, 0, 0.6))];
        assert_eq!(merge(&mut dets, 0, &mut extra), 1);
    }

    #[test]
    fn a_tile_s_people_are_carried_over_the_frames_it_is_skipped() {
        let tile = Rect {
            x: 0,
            y: 0,
            w: 300,
            h: 300,
        };
        let (far, near) = (
            person(100.0, 50.0, 60.0, 0, 0.4),
            person(250.0, 50.0, 160.0, 0, 0.6),
        );
        let mut c = Carried::default();
        c.keep(tile, 1, &[far.clone(), near.clone()]);
        // Frame 2, the tile skipped: the one the full pass missed is added.
        let mut dets = vec![near.clone()];
        assert_eq!(c.add(&mut dets, 0, 2, 1), 1);
        assert_eq!(dets[1].score, 0.4);
        // Not on the frame it ran, nor once the sweep is over.
        let mut dets = vec![near.clone()];
        assert_eq!(c.add(&mut dets, 0, 1, 1), 0);
        assert_eq!(c.add(&mut dets, 0, 3, 1), 0);
        // A tile that ran again replaces what it found.
        c.keep(tile, 3, &[]);
        assert_eq!(c.add(&mut dets, 0, 4, 1), 0);
        c.keep(tile, 4, &[far]);
        c.clear();
        assert_eq!(c.add(&mut dets, 0, 5, 1), 0);
        let mut p = TilePlan::new(settings(TileMode::Always, 3));
        p.choose(640, 480, &[], 0.4);
        assert_eq!(p.rotation(), 2, "four tiles, two a frame");
    }

    fn settings(mode: TileMode, max_inferences: u32) -> TileSettings {
        TileSettings {
            mode,
            cols: 2,
            rows: 2,
            overlap: 0.25,
            max_inferences,
            every: 10,
            below_px: 48.0,
        }
    }

    #[test]
    fn tiles_run_when_needed_within_the_inference_budget() {
        let big = vec![person(100.0, 50.0, 300.0, 0, 0.6)];
        let mut p = TilePlan::new(settings(TileMode::Auto, 3));
        // A big person alone: nothing, until the periodic scan is due.
        let runs: Vec<usize> = (0..12)
            .map(|_| p.choose(640, 480, &big, 0.4).0.len())
            .collect();
        assert_eq!(runs[..9], [0; 9]);
        assert_eq!(runs[9], 2, "the scan, two tiles a frame");
        assert_eq!(runs[10], 2, "and the other two");
        assert_eq!(runs[11], 0, "then it waits again");
        // Six persons: saturated; a small person: small.
        let six = vec![big[0].clone(); 6];
        assert_eq!(p.choose(640, 480, &six, 0.4).1, Some(Why::Saturated));
        let far = vec![person(100.0, 50.0, 100.0, 0, 0.6)];
        assert_eq!(p.choose(640, 480, &far, 0.4).1, Some(Why::Small));
        // A close face: five keypoints, short but wide, is not small.
        let mut face = person(100.0, 50.0, 300.0, 12, 0.6);
        for (k, kp) in face.keypoints.iter_mut().take(5).enumerate() {
            *kp = [100.0 + 40.0 * k as f64, 60.0 + 4.0 * (k % 2) as f64, 0.9];
        }
        for kp in face.keypoints.iter_mut().skip(5) {
            kp[2] = 0.0;
        }
        assert_eq!(p.choose(640, 480, &[face], 0.4).1, None);
        // Found someone in tiles: the tiles go on.
        p.found(true);
        assert_eq!(p.choose(640, 480, &big, 0.4).1, Some(Why::Found));
        // The budget caps the tiles; off and a budget of 1 run none.
        let mut all = TilePlan::new(settings(TileMode::Always, 9));
        assert_eq!(all.choose(640, 480, &[], 0.4).0.len(), 4);
        let mut off = TilePlan::new(settings(TileMode::Off, 9));
        assert!(off.choose(640, 480, &six, 0.4).0.is_empty());
        let mut one = TilePlan::new(settings(TileMode::Always, 1));
        assert!(one.choose(640, 480, &six, 0.4).0.is_empty());
    }
}
