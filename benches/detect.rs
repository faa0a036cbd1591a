//! The detector bench: per-frame time of pre-processing (Y4M to RGB and the
//! letterbox), inference and decoding, median and p99, for each model at
//! input 256 and 320 with 1 and 2 intra-op threads; beside each, in the same
//! run, the same model on the same frames through onnxruntime's Python API
//! (benches/detect_python.py, what a user would otherwise write), tiles
//! off. Then the cost of tiled inference (`[detector] tiles`): ms a frame
//! with tiles off, auto (its periodic sweep), and always with 3 and 5
//! inferences a frame, at 640x480 and 1280x720 (the carphone clip scaled
//! by ffmpeg). Needs scripts/setup.sh. `cargo bench --bench detect`
//! (`-- tiles` for the tiles part alone).

use mocapd::bench::quantile;
use mocapd::config::DetectorConfig;
use mocapd::detect::tiles::TileMode;
use mocapd::detect::Detector;
use mocapd::source::{self, Frame};
use std::process::Command;
use std::time::Instant;

const FRAMES_PER_CLIP: usize = 100;
const CLIPS: [&str; 2] = [
    "target/clips/carphone_pristine.y4m",
    "target/clips/bikes.y4m",
];

struct Stages {
    pre: Vec<f64>,
    infer: Vec<f64>,
    decode: Vec<f64>,
}

/// The full-frame pass alone, as the Python runner does.
fn untiled(model: &str, size: u32, threads: u32) -> DetectorConfig {
    DetectorConfig {
        model: model.into(),
        input_size: size,
        threads,
        tiles: TileMode::Off,
        ..DetectorConfig::default()
    }
}

fn rust(model: &str, size: u32, threads: u32) -> Result<Stages, String> {
    run(&untiled(model, size, threads), &CLIPS, FRAMES_PER_CLIP)
}

/// `frames` frames of each of `clips` through the detector of `cfg`.
fn run(cfg: &DetectorConfig, clips: &[&str], frames: usize) -> Result<Stages, String> {
    let mut det = Detector::new(cfg).map_err(|e| e.to_string())?;
    let mut st = Stages {
        pre: vec![],
        infer: vec![],
        decode: vec![],
    };
    let mut frame = Frame::default();
    let mut persons = Vec::new();
    for clip in clips {
        let mut src = source::open(&format!("y4m:{clip}"), 30.0).map_err(|e| e.to_string())?;
        for _ in 0..frames {
            let t0 = Instant::now();
            if !src.next_frame(&mut frame).map_err(|e| e.to_string())? {
                break;
            }
            let convert = t0.elapsed().as_secs_f64() * 1e3;
            persons.clear();
            let t = det
                .detect(&frame, &mut persons)
                .map_err(|e| e.to_string())?;
            st.pre.push(convert + t.preprocess_ns as f64 / 1e6);
            st.infer.push(t.inference_ns as f64 / 1e6);
            st.decode.push(t.decode_ns as f64 / 1e6);
        }
    }
    Ok(st)
}

fn python(model: &str, size: u32, threads: u32) -> Result<Stages, String> {
    let out = Command::new(".venv/bin/python")
        .arg("benches/detect_python.py")
        .args([
            model,
            &size.to_string(),
            &threads.to_string(),
            &FRAMES_PER_CLIP.to_string(),
        ])
        .args(CLIPS)
        .output()
        .map_err(|e| format!("cannot run .venv/bin/python (run scripts/setup.sh): {e}"))?;
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).into_owned());
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).map_err(|e| e.to_string())?;
    let get = |k: &str| -> Vec<f64> {
        v[k].as_array()
            .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
            .unwrap_or_default()
    };
    Ok(Stages {
        pre: get("pre"),
        infer: get("infer"),
        decode: get("decode"),
    })
}

fn row(name: &str, size: u32, threads: u32, s: &Stages) -> f64 {
    let total: Vec<f64> = (0..s.pre.len())
        .map(|i| s.pre[i] + s.infer[i] + s.decode[i])
        .collect();
    let m = |v: &[f64]| quantile(v, 0.5);
    let p = |v: &[f64]| quantile(v, 0.99);
    println!(
        "{name:<14} {size:>4} {threads:>3} | {:>6.2} {:>6.2} | {:>6.2} {:>6.2} | {:>6.3} {:>6.3} | {:>6.2} {:>6.2} | {:>5.1} %",
        m(&s.pre),
        p(&s.pre),
        m(&s.infer),
        p(&s.infer),
        m(&s.decode),
        p(&s.decode),
        m(&total),
        p(&total),
        100.0 * m(&s.pre) / m(&s.infer)
    );
    m(&total)
}

/// FP32 against INT8 on the same frames: for the best person of each frame
/// both find, the mean distance of keypoints both see (frame pixels), the
/// object keypoint similarity (the FP32 keypoints as truth, box area as
/// scale) and the person-score difference.
fn agreement(size: u32) -> Result<(), String> {
    let make = |model: &str| Detector::new(&untiled(model, size, 1)).map_err(|e| e.to_string());
    let mut fp32 = make("models/movenet_multipose_fp32.onnx")?;
    let mut int8 = make("models/movenet_multipose_int8.onnx")?;
    let (mut dists, mut oks, mut dscore, mut frames, mut both) = (vec![], vec![], vec![], 0, 0);
    let mut frame = Frame::default();
    for clip in CLIPS {
        let mut src = source::open(&format!("y4m:{clip}"), 30.0).map_err(|e| e.to_string())?;
        while src.next_frame(&mut frame).map_err(|e| e.to_string())? {
            frames += 1;
            let (mut a, mut b) = (Vec::new(), Vec::new());
            fp32.detect(&frame, &mut a).map_err(|e| e.to_string())?;
            int8.detect(&frame, &mut b).map_err(|e| e.to_string())?;
            let top = |v: &Vec<mocapd::formats::DetPerson>| {
                v.iter().max_by(|x, y| x.score.total_cmp(&y.score)).cloned()
            };
            let (Some(a), Some(b)) = (top(&a), top(&b)) else {
                continue;
            };
            if a.score < 0.3 {
                continue;
            }
            both += 1;
            dscore.push(b.score - a.score);
            let seen: Vec<usize> = (0..17)
                .filter(|&k| a.keypoints[k][2] > 0.3 && b.keypoints[k][2] > 0.3)
                .collect();
            let d = |k: usize| {
                ((a.keypoints[k][0] - b.keypoints[k][0]).powi(2)
                    + (a.keypoints[k][1] - b.keypoints[k][1]).powi(2))
                .sqrt()
            };
            if !seen.is_empty() {
                dists.push(seen.iter().map(|&k| d(k)).sum::<f64>() / seen.len() as f64);
            }
            if let Some((o, _)) = mocapd::coco::oks(&a.keypoints, &b.keypoints, 0.3) {
                oks.push(o);
            }
        }
    }
    println!(
        "FP32 vs INT8 at {size}: {both} of {frames} frames with a person (FP32 score > 0.3); keypoint distance median {:.2} px, p90 {:.2} px; OKS median {:.3}, mean {:.3}; INT8 - FP32 person score median {:+.3}",
        quantile(&dists, 0.5),
        quantile(&dists, 0.9),
        quantile(&oks, 0.5),
        oks.iter().sum::<f64>() / oks.len().max(1) as f64,
        quantile(&dscore, 0.5)
    );
    Ok(())
}

/// The carphone clip scaled to `w` x `h` (made once with ffmpeg).
fn scaled(w: u32, h: u32) -> Result<String, String> {
    let out = format!("target/clips/carphone_{w}x{h}.y4m");
    if !std::path::Path::new(&out).exists() {
        let ok = Command::new("ffmpeg")
            .args(["-loglevel", "error", "-y", "-i", CLIPS[0]])
            .args([
                "-vf",
                &format!("scale={w}:{h}"),
                "-pix_fmt",
                "yuv420p",
                &out,
            ])
            .status()
            .map_err(|e| format!("ffmpeg: {e}"))?
            .success();
        if !ok {
            return Err(format!("ffmpeg could not make {out}"));
        }
    }
    Ok(out)
}

/// ms a frame with tiles off, auto, and always at 3 and 5 inferences.
fn tiles() -> Result<(), String> {
    println!("-- tiles: FP32 256, 2 threads, 120 frames; total ms a frame, median and p99");
    for (w, h) in [(640, 480), (1280, 720)] {
        let clip = scaled(w, h)?;
        let mut base = None;
        for (name, mode, n) in [
            ("off", TileMode::Off, 1),
            ("auto", TileMode::Auto, 3),
            ("always, 3", TileMode::Always, 3),
            ("always, 5", TileMode::Always, 5),
        ] {
            let cfg = DetectorConfig {
                tiles: mode,
                max_inferences: n,
                ..untiled("models/movenet_multipose_fp32.onnx", 256, 2)
            };
            let s = run(&cfg, &[clip.as_str()], 120)?;
            let total: Vec<f64> = (0..s.pre.len())
                .map(|i| s.pre[i] + s.infer[i] + s.decode[i])
                .collect();
            let (m, p) = (quantile(&total, 0.5), quantile(&total, 0.99));
            let mean = total.iter().sum::<f64>() / total.len() as f64;
            let b = *base.get_or_insert(mean);
            println!(
                "{w:>4}x{h:<4} {name:<10} | median {m:>6.2} p99 {p:>6.2} mean {mean:>6.2} | mean / off {:.2}",
                mean / b
            );
        }
    }
    Ok(())
}

fn main() {
    std::env::set_current_dir(env!("CARGO_MANIFEST_DIR")).expect("project root");
    // `cargo bench --bench detect -- tiles`: the tiles part alone.
    let only_tiles = std::env::args().any(|a| a == "tiles");
    if !only_tiles {
        models();
    }
    if let Err(e) = tiles() {
        println!("tiles: failed: {e}");
    }
}

/// Each model at each size and thread count, against Python.
fn models() {
    println!("ms per frame, median and p99, {FRAMES_PER_CLIP} frames of each of {CLIPS:?}");
    println!(
        "{:<14} {:>4} {:>3} | {:>13} | {:>13} | {:>13} | {:>13} | pre/infer",
        "runner", "size", "thr", "preprocess", "inference", "decode", "total"
    );
    for size in [256, 320] {
        if let Err(e) = agreement(size) {
            println!("FP32 vs INT8 at {size}: failed: {e}");
        }
    }
    for model in [
        "models/movenet_multipose_fp32.onnx",
        "models/movenet_multipose_int8.onnx",
    ] {
        println!("-- {model}");
        for size in [256, 320] {
            for threads in [1, 2] {
                let ours = match rust(model, size, threads) {
                    Ok(s) => row("mocapd (Rust)", size, threads, &s),
                    Err(e) => {
                        println!("mocapd (Rust)  {size:>4} {threads:>3} | failed: {e}");
                        continue;
                    }
                };
                match python(model, size, threads) {
                    Ok(s) => {
                        let theirs = row("Python ort", size, threads, &s);
                        println!("{:<14} ours/Python total: {:.2}", "", ours / theirs);
                    }
                    Err(e) => println!(
                        "Python ort     {size:>4} {threads:>3} | failed: {}",
                        e.trim()
                    ),
                }
            }
        }
    }
}
