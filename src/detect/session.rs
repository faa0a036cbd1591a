//! The ONNX Runtime session of the detector: finding and loading the shared
//! library (`ort` with `load-dynamic`), checking the model against its
//! manifest and its expected input/output, warm-up, and the inferences of
//! a frame (the full frame, then the tiles `tiles::TilePlan` chooses,
//! merged) with the timing of each stage.

use super::decode::{decode, MAX_PERSONS, PERSON_STRIDE};
use super::letterbox::{Letterbox, LetterboxError, Mapping};
use super::manifest;
use super::tiles::{self, Rect, TilePlan};
use crate::config::DetectorConfig;
use crate::formats::DetPerson;
use crate::source::Frame;
use ort::session::builder::GraphOptimizationLevel;
use ort::session::Session;
use ort::value::{TensorElementType, TensorRef, ValueType};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, thiserror::Error)]
pub enum DetectError {
    #[error("ONNX Runtime library not found: tried {tried} (set detector.ort_library or ORT_DYLIB_PATH, or run scripts/setup.sh)")]
    NoLibrary { tried: String },
    #[error("ONNX Runtime library {path}: {message}")]
    Library { path: String, message: String },
    #[error("model {path}: {message}")]
    Model { path: String, message: String },
    #[error("inference on frame {index}: {message}")]
    Inference { index: u64, message: String },
    #[error(transparent)]
    Letterbox(#[from] LetterboxError),
}

/// Time spent per stage of one frame (nanoseconds, over all its passes),
/// and what the passes found.
#[derive(Debug, Clone, Copy, Default)]
pub struct Timing {
    pub preprocess_ns: u64,
    pub inference_ns: u64,
    pub decode_ns: u64,
    /// Inferences run: 1, plus the tiles.
    pub passes: u32,
    /// Why tiles ran, if they did.
    pub tiled: Option<tiles::Why>,
    /// A pass returned as many persons as the model can (six), so someone
    /// may be missing: the full frame with no tiles after it, or a tile.
    pub saturated: bool,
}

/// Where libonnxruntime is looked for, in order: the config key,
/// ORT_DYLIB_PATH, then where scripts/setup.sh puts it.
pub fn library_candidates(cfg: &DetectorConfig) -> Vec<PathBuf> {
    if !cfg.ort_library.is_empty() {
        return vec![PathBuf::from(&cfg.ort_library)];
    }
    if let Some(p) = std::env::var_os("ORT_DYLIB_PATH").filter(|p| !p.is_empty()) {
        return vec![PathBuf::from(p)];
    }
    vec![
        PathBuf::from(".ort/libonnxruntime.so"),
        PathBuf::from("/usr/local/lib/mocapd/libonnxruntime.so"),
        PathBuf::from("/usr/lib/mocapd/libonnxruntime.so"),
    ]
}

/// `detector.providers` as ONNX Runtime execution providers, each one the
/// library was built without left out with a warning (the session then
/// falls back along the list, and to the CPU, as ONNX Runtime does when a
/// provider fails to start, e.g. no GPU).
fn providers(cfg: &DetectorConfig) -> Vec<ort::ep::ExecutionProviderDispatch> {
    use ort::ep::{ExecutionProvider, TensorRT, CUDA};
    let mut out = Vec::new();
    for name in &cfg.providers {
        let (available, ep) = match name.as_str() {
            "tensorrt" => (TensorRT::is_available(), TensorRT::default().build()),
            "cuda" => (CUDA::is_available(), CUDA::default().build()),
            _ => continue,
        };
        match available {
            Ok(true) => out.push(ep),
            Ok(false) => tracing::warn!(
                "detector: this ONNX Runtime library has no {name} execution provider (a GPU \
                 needs a build with it, e.g. NVIDIA's onnxruntime-gpu for Jetson); running \
                 on the next of detector.providers, or the CPU"
            ),
            Err(e) => tracing::warn!("detector: cannot ask ONNX Runtime for {name}: {e}"),
        }
    }
    out
}

/// The process's ONNX Runtime environment: `ort` allows one per process, so
/// the first detector's library stays loaded for the life of the process.
static ENVIRONMENT: std::sync::Mutex<Option<ort::environment::Environment>> =
    std::sync::Mutex::new(None);

/// Loads the shared library once per process and returns the environment.
fn environment(cfg: &DetectorConfig) -> Result<ort::environment::Environment, DetectError> {
    let mut slot = ENVIRONMENT.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(env) = slot.as_ref() {
        return Ok(env.clone());
    }
    let env = load_environment(cfg)?;
    *slot = Some(env.clone());
    Ok(env)
}

fn load_environment(cfg: &DetectorConfig) -> Result<ort::environment::Environment, DetectError> {
    let candidates = library_candidates(cfg);
    let Some(path) = candidates.iter().find(|p| p.is_file()) else {
        let tried = candidates
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ");
        return Err(DetectError::NoLibrary { tried });
    };
    let lib_err = |message: String| DetectError::Library {
        path: path.display().to_string(),
        message,
    };
    let builder = ort::init_from(path).map_err(|e| lib_err(e.to_string()))?;
    builder
        .with_name("mocapd")
        .build()
        .map_err(|e| lib_err(e.to_string()))
}

/// The detector: session, pre-processing buffers, thresholds.
pub struct Detector {
    session: Session,
    _env: ort::environment::Environment,
    letterbox: Letterbox,
    min_score: f64,
    model: String,
    plan: TilePlan,
    /// The tiles of the frame, and their detections, kept across frames.
    chosen: Vec<Rect>,
    extra: Vec<DetPerson>,
    tagged: Vec<(u8, DetPerson)>,
    carried: tiles::Carried,
    /// Frames seen (detect calls).
    frames: u64,
}

fn optimization(level: &str) -> GraphOptimizationLevel {
    match level {
        "disable" => GraphOptimizationLevel::Disable,
        "basic" => GraphOptimizationLevel::Level1,
        "extended" => GraphOptimizationLevel::Level2,
        _ => GraphOptimizationLevel::All,
    }
}

impl Detector {
    /// Loads the library and the model (checked against the manifest and its
    /// expected I/O), then runs the configured warm-up inferences.
    pub fn new(cfg: &DetectorConfig) -> Result<Detector, DetectError> {
        let model = Path::new(&cfg.model);
        let model_err = |message: String| DetectError::Model {
            path: cfg.model.clone(),
            message,
        };
        if !model.is_file() {
            return Err(model_err(
                "no such file (run scripts/setup.sh, or set detector.model)".into(),
            ));
        }
        let manifest_path = if cfg.manifest.is_empty() {
            model.with_file_name("MANIFEST")
        } else {
            PathBuf::from(&cfg.manifest)
        };
        manifest::verify(model, &manifest_path).map_err(model_err)?;
        let env = environment(cfg)?;
        let ort_err = |e: ort::Error| model_err(e.to_string());
        let session = Session::builder(&env)
            .map_err(ort_err)?
            .with_execution_providers(providers(cfg))
            .map_err(|e| model_err(e.to_string()))?
            .with_optimization_level(optimization(&cfg.optimization))
            .map_err(|e| model_err(e.to_string()))?
            .with_intra_threads(cfg.threads as usize)
            .map_err(|e| model_err(e.to_string()))?
            // x86 without VNNI (AVX2 only) runs an INT8 model's u8 x s8
            // products through 16-bit sums that saturate: our INT8 model then
            // scores nobody. This has ONNX Runtime turn the weights into u8
            // (u8 x u8 kernels, exact) on such CPUs only; no effect elsewhere.
            .with_precise_qmm()
            .map_err(|e| model_err(e.to_string()))?
            .commit_from_file(model)
            .map_err(ort_err)?;
        let (iw, ih) = cfg.input_dims();
        check_io(&session, (iw, ih)).map_err(model_err)?;
        let mut det = Detector {
            session,
            _env: env,
            letterbox: Letterbox::new(iw, ih),
            min_score: cfg.min_score,
            model: cfg.model.clone(),
            plan: TilePlan::new(cfg.tile_settings()),
            chosen: Vec::new(),
            extra: Vec::new(),
            tagged: Vec::new(),
            carried: tiles::Carried::default(),
            frames: 0,
        };
        let blank = Frame {
            width: iw,
            height: ih,
            rgb: vec![0; (iw * ih * 3) as usize],
            ..Frame::default()
        };
        let mut scratch = Vec::new();
        for _ in 0..cfg.warmup {
            det.detect(&blank, &mut scratch)?;
            scratch.clear();
        }
        Ok(det)
    }

    pub fn model(&self) -> &str {
        &self.model
    }

    /// Appends the persons found in `frame` to `out`, in frame pixels: the
    /// full-frame pass, then the tiles the plan chooses, merged into it.
    pub fn detect(
        &mut self,
        frame: &Frame,
        out: &mut Vec<DetPerson>,
    ) -> Result<Timing, DetectError> {
        let mut timing = Timing::default();
        let start = out.len();
        let (map, n) = self.pass(frame, None, out, &mut timing)?;
        tiles::dedupe(out, start);
        let mut chosen = std::mem::take(&mut self.chosen);
        chosen.clear();
        let (tiles, why) = self
            .plan
            .choose(frame.width, frame.height, &out[start..], map.scale);
        chosen.extend_from_slice(tiles);
        timing.tiled = why;
        timing.saturated = n >= MAX_PERSONS && chosen.is_empty();
        self.frames += 1;
        if chosen.is_empty() {
            self.carried.clear();
        } else {
            let (mut extra, mut tagged) = (
                std::mem::take(&mut self.extra),
                std::mem::take(&mut self.tagged),
            );
            tagged.clear();
            for (i, &tile) in chosen.iter().enumerate() {
                extra.clear();
                let (_, n) = self.pass(frame, Some(tile), &mut extra, &mut timing)?;
                timing.saturated |= n >= MAX_PERSONS;
                self.carried.keep(tile, self.frames, &extra);
                tagged.extend(extra.drain(..).map(|d| (i as u8 + 1, d)));
            }
            let t = Instant::now();
            let added = tiles::merge(out, start, &mut tagged);
            self.plan.found(added > 0);
            let within = self.plan.rotation() - 1;
            self.carried.add(out, start, self.frames, within);
            timing.decode_ns += t.elapsed().as_nanos() as u64;
            (self.extra, self.tagged) = (extra, tagged);
        }
        self.chosen = chosen;
        Ok(timing)
    }

    /// One inference on `region` (the whole frame when None): its persons
    /// appended to `out`, the mapping and how many it found.
    fn pass(
        &mut self,
        frame: &Frame,
        region: Option<Rect>,
        out: &mut Vec<DetPerson>,
        timing: &mut Timing,
    ) -> Result<(Mapping, usize), DetectError> {
        let t0 = Instant::now();
        let map = self.letterbox.prepare_region(frame, region)?;
        let (w, h) = self.letterbox.size();
        let t1 = Instant::now();
        let infer_err = |e: ort::Error| DetectError::Inference {
            index: frame.index,
            message: e.to_string(),
        };
        let input = TensorRef::from_array_view((
            [1usize, h as usize, w as usize, 3],
            &self.letterbox.input[..],
        ))
        .map_err(infer_err)?;
        let outputs = self.session.run(ort::inputs![input]).map_err(infer_err)?;
        let (_, data) = outputs[0].try_extract_tensor::<f32>().map_err(infer_err)?;
        let t2 = Instant::now();
        if data.len() < MAX_PERSONS * PERSON_STRIDE {
            return Err(DetectError::Inference {
                index: frame.index,
                message: format!(
                    "output holds {} values, expected {}",
                    data.len(),
                    MAX_PERSONS * PERSON_STRIDE
                ),
            });
        }
        let before = out.len();
        decode(data, (w, h), &map, self.min_score, out);
        let t3 = Instant::now();
        timing.preprocess_ns += (t1 - t0).as_nanos() as u64;
        timing.inference_ns += (t2 - t1).as_nanos() as u64;
        timing.decode_ns += (t3 - t2).as_nanos() as u64;
        timing.passes += 1;
        Ok((map, out.len() - before))
    }
}

/// The model must take one int32 [1, H, W, 3] input (H, W fixed to the
/// input's or dynamic) and give a float32 [1, 6, 56] output.
fn check_io(session: &Session, (w, h): (u32, u32)) -> Result<(), String> {
    let (inputs, outputs) = (session.inputs(), session.outputs());
    if inputs.len() != 1 || outputs.is_empty() {
        return Err(format!(
            "expected 1 input and an output, found {} inputs and {} outputs: not a MoveNet MultiPose model",
            inputs.len(),
            outputs.len()
        ));
    }
    let dims = |v: &ValueType| match v {
        ValueType::Tensor { ty, shape, .. } => {
            Some((*ty, shape.iter().copied().collect::<Vec<i64>>()))
        }
        _ => None,
    };
    let fits = |d: i64, want: i64| d == want || d < 0;
    match dims(inputs[0].dtype()) {
        Some((TensorElementType::Int32, s))
            if s.len() == 4 && fits(s[0], 1) && fits(s[1], h as i64) && fits(s[2], w as i64) && fits(s[3], 3) => {}
        other => {
            return Err(format!(
                "input {:?} is {other:?}, expected int32 [1, {h}, {w}, 3] (are detector.input_size and input_width right for this model?)",
                inputs[0].name()
            ))
        }
    }
    match dims(outputs[0].dtype()) {
        Some((TensorElementType::Float32, s))
            if s.len() == 3 && fits(s[0], 1) && fits(s[1], 6) && fits(s[2], 56) =>
        {
            Ok(())
        }
        other => Err(format!(
            "output {:?} is {other:?}, expected float32 [1, 6, 56]",
            outputs[0].name()
        )),
    }
}
