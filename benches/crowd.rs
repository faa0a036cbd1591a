//! Crowds and far people (`cargo bench --bench crowd`, after
//! scripts/setup.sh): recall of real people against hand-checked boxes,
//! duplicates and strays, inferences and ms a frame, for each detector
//! setting, on scenes ffmpeg makes from the carphone clip
//! (tests/common/crowd.rs: one real man a cell, the cells are the boxes).
//!
//! Scenes: mosaics of 8 (4x2), 12 (4x3) and 16 (4x4) full-size people, and
//! 8 far people (4x2) shrunk to 40, 56 and 80 px tall on a 1280x720 grey
//! frame. Settings: tiles off, auto (the defaults: 2x2 grid, 3 inferences),
//! always on 2x2 (5 inferences), always on a grid as fine as the scene
//! needs (3x3 or 4x4, every tile each frame), and a wide input
//! (`input_width`: the frame's aspect at height 256) with tiles off and
//! auto. FP32 model, input 256, 2 threads. `found` is people with a detection (score >= 0.25) whose seen
//! keypoints' centre lies in their cell; `dup` a second one in a cell (a
//! person cut at a tile's seam and not merged); `stray` one in no cell.

#[path = "../tests/common/crowd.rs"]
mod crowd;

use crowd::{Scene, Tally};
use mocapd::config::DetectorConfig;
use mocapd::detect::tiles::TileMode;
use mocapd::detect::Detector;
use mocapd::source::{self, Frame};
use std::path::Path;
use std::time::Instant;

const OUT_DIR: &str = "target/bench-crowd";

/// A setting: its name and what it changes from the default detector.
struct Setting {
    name: String,
    mode: TileMode,
    grid: [u32; 2],
    inferences: u32,
    /// detector.input_width (0: square).
    width: u32,
}

fn s(name: &str, mode: TileMode, grid: [u32; 2], inferences: u32, width: u32) -> Setting {
    Setting {
        name: name.into(),
        mode,
        grid,
        inferences,
        width,
    }
}

/// The settings for a scene: tiles off, auto, always on 2x2 and on the
/// `fine` grid, and the wide input (the frame's aspect at height 256, in
/// multiples of 32) with tiles off and auto.
fn settings(scene: &Scene, fine: [u32; 2]) -> Vec<Setting> {
    let n = fine[0] * fine[1] + 1;
    let wide = ((256 * scene.width / scene.height) / 32 * 32).clamp(256, 1024);
    vec![
        s("off", TileMode::Off, [2, 2], 3, 0),
        s("auto 2x2/3", TileMode::Auto, [2, 2], 3, 0),
        s("always 2x2/5", TileMode::Always, [2, 2], 5, 0),
        s(
            &format!("always {}x{}/{n}", fine[0], fine[1]),
            TileMode::Always,
            fine,
            n,
            0,
        ),
        s(&format!("off, {wide}x256"), TileMode::Off, [2, 2], 3, wide),
        s(
            &format!("auto, {wide}x256"),
            TileMode::Auto,
            [2, 2],
            3,
            wide,
        ),
    ]
}

/// Runs `cfg` over the scene: the tally, inferences and ms a frame.
fn measure(scene: &Scene, cfg: &DetectorConfig) -> Result<(Tally, f64, f64), String> {
    let mut det = Detector::new(cfg).map_err(|e| e.to_string())?;
    let mut src =
        source::open(&format!("y4m:{}", scene.path.display()), 30.0).map_err(|e| e.to_string())?;
    let (mut frame, mut persons) = (Frame::default(), Vec::new());
    let (mut total, mut passes, mut ns, mut n) = (Tally::default(), 0u64, 0u128, 0u32);
    while src.next_frame(&mut frame).map_err(|e| e.to_string())? {
        persons.clear();
        let t = Instant::now();
        let timing = det
            .detect(&frame, &mut persons)
            .map_err(|e| e.to_string())?;
        ns += t.elapsed().as_nanos();
        passes += timing.passes as u64;
        total += crowd::tally(scene, &persons);
        n += 1;
    }
    if n != scene.frames {
        return Err(format!(
            "{}: {n} frames, expected {}",
            scene.name, scene.frames
        ));
    }
    Ok((total, passes as f64 / n as f64, ns as f64 / 1e6 / n as f64))
}

fn main() {
    std::env::set_current_dir(env!("CARGO_MANIFEST_DIR")).expect("project root");
    std::fs::create_dir_all(OUT_DIR).expect("creating target/bench-crowd");
    let d = Path::new(OUT_DIR);
    let scenes = [
        (crowd::mosaic(d, 4, 2), [3, 3]),
        (crowd::mosaic(d, 4, 3), [3, 3]),
        (crowd::mosaic(d, 4, 4), [4, 4]),
        (crowd::far(d, 4, 2, 40, (1280, 720)), [3, 3]),
        (crowd::far(d, 4, 2, 56, (1280, 720)), [3, 3]),
        (crowd::far(d, 4, 2, 80, (1280, 720)), [3, 3]),
    ];
    println!(
        "FP32, input 256, 2 threads; people = cells x frames; found, dup and stray over all frames"
    );
    println!(
        "{:<9} {:>9} {:>3} {:<16} | {:>6} {:>6} {:>6} {:>4} {:>5} | {:>5} {:>7}",
        "scene", "frame", "n", "tiles", "people", "found", "recall", "dup", "stray", "inf", "ms"
    );
    for (scene, fine) in &scenes {
        for st in settings(scene, *fine) {
            let cfg = DetectorConfig {
                tiles: st.mode,
                tile_grid: st.grid,
                max_inferences: st.inferences,
                input_width: st.width,
                ..DetectorConfig::default()
            };
            match measure(scene, &cfg) {
                Ok((t, inf, ms)) => println!(
                    "{:<9} {:>4}x{:<4} {:>3} {:<16} | {:>6} {:>6} {:>6.3} {:>4} {:>5} | {:>5.2} {:>7.1}",
                    scene.name,
                    scene.width,
                    scene.height,
                    scene.cells.len(),
                    st.name,
                    t.people,
                    t.found,
                    t.recall(),
                    t.duplicates,
                    t.strays,
                    inf,
                    ms
                ),
                Err(e) => println!("{} {}: failed: {e}", scene.name, st.name),
            }
        }
    }
}
