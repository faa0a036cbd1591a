//! The TOML configuration: serde structs with defaults, and `validate()` which
//! reports every problem with its key path (interfaces.md, "Config"). The
//! engine's tables (`[camera]`, `[tracking]`, `[fit]`, `[detector]`) are
//! here; the daemon's (`[source]`, `[pipeline]`, `[sinks.*]`) in `daemon`.
//!
//! Design: parsing (serde, unknown keys rejected) and validation (ranges and
//! cross-field rules) are separate so `check-config` can list every problem at
//! once instead of stopping at the first.

pub mod can;
pub mod daemon;
mod load;
pub mod log;
pub mod mqtt;
pub mod uart;

use crate::fit::PostureMode;
pub use can::CanSinkConfig;
pub use daemon::{JsonlSinkConfig, Pace, PipelineConfig, SinksConfig, SourceConfig};
pub use log::{LogConfig, LogFormat};
pub use mqtt::{BrokerUrl, MqttSinkConfig};
use serde::Deserialize;
use std::path::Path;
pub use uart::{UartMode, UartSinkConfig};

/// Why a config could not be used. Each problem names its key path.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read config {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("config {path}: {}", .problems.join("; "))]
    Invalid { path: String, problems: Vec<String> },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    pub camera: CameraConfig,
    #[serde(default)]
    pub tracking: TrackingConfig,
    #[serde(default)]
    pub fit: FitConfig,
    #[serde(default)]
    pub detector: DetectorConfig,
    /// The daemon's frames in (`mocapd run` needs it; others ignore it).
    pub source: Option<SourceConfig>,
    #[serde(default)]
    pub pipeline: PipelineConfig,
    #[serde(default)]
    pub sinks: SinksConfig,
    /// The log's level and format (`mocapd run`).
    #[serde(default)]
    pub log: LogConfig,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectorConfig {
    /// The ONNX model; relative paths are taken from the working directory.
    pub model: String,
    /// The manifest listing each model's sha256; "" = MANIFEST beside the model.
    pub manifest: String,
    /// Model input side in pixels (a multiple of 32); the input's height
    /// when `input_width` is set.
    pub input_size: u32,
    /// Model input width in pixels (a multiple of 32), for a wide input
    /// that takes wide frames at a larger scale; 0 = `input_size` (square).
    pub input_width: u32,
    /// Person score below which a detection is dropped.
    pub min_score: f64,
    /// ONNX Runtime intra-op threads.
    pub threads: u32,
    /// Graph optimisation: "disable", "basic", "extended" or "all".
    pub optimization: String,
    /// Inference runs on a blank frame at start-up.
    pub warmup: u32,
    /// Path of libonnxruntime; "" = ORT_DYLIB_PATH, then the setup's place.
    pub ort_library: String,
    /// Execution providers in order of preference: "tensorrt", "cuda",
    /// "cpu". One the library lacks is skipped with a warning; the CPU is
    /// always the last resort.
    pub providers: Vec<String>,
    /// Tiled inference for crowds and far people: "off", "auto", "always".
    pub tiles: crate::detect::tiles::TileMode,
    /// Tiles across and down.
    pub tile_grid: [u32; 2],
    /// Neighbouring tiles' overlap, a fraction of a tile's side.
    pub tile_overlap: f64,
    /// Inferences a frame at most, the full-frame pass included; a grid
    /// with more tiles is swept over several frames.
    pub max_inferences: u32,
    /// auto: a sweep of the tiles every this many frames (0 = none), for far
    /// people the full frame misses altogether.
    pub tile_every: u32,
    /// auto: tiles run while someone is shorter than this in the full
    /// frame's model input (px).
    pub tile_below_px: f64,
}

/// The execution providers `detector.providers` may name.
pub const PROVIDERS: [&str; 3] = ["tensorrt", "cuda", "cpu"];

impl Default for DetectorConfig {
    fn default() -> Self {
        DetectorConfig {
            model: "models/movenet_multipose_fp32.onnx".into(),
            manifest: String::new(),
            input_size: 256,
            input_width: 0,
            min_score: 0.2,
            threads: 2,
            optimization: "all".into(),
            warmup: 2,
            ort_library: String::new(),
            providers: vec!["cpu".into()],
            // Auto costs 1.09-1.15x the full pass alone on one large person
            // (cargo bench --bench detect -- tiles), mostly its sweep.
            tiles: crate::detect::tiles::TileMode::Auto,
            tile_grid: [2, 2],
            tile_overlap: 0.25,
            max_inferences: 3,
            tile_every: 30,
            tile_below_px: 48.0,
        }
    }
}

impl DetectorConfig {
    /// The model input's (width, height).
    pub fn input_dims(&self) -> (u32, u32) {
        let w = if self.input_width == 0 {
            self.input_size
        } else {
            self.input_width
        };
        (w, self.input_size)
    }

    /// The tile settings of this config.
    pub fn tile_settings(&self) -> crate::detect::tiles::TileSettings {
        crate::detect::tiles::TileSettings {
            mode: self.tiles,
            cols: self.tile_grid[0],
            rows: self.tile_grid[1],
            overlap: self.tile_overlap,
            max_inferences: self.max_inferences,
            every: self.tile_every,
            below_px: self.tile_below_px,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
    /// Width and height in pixels of the frames the keypoints refer to.
    pub width: u32,
    pub height: u32,
    pub fx: Option<f64>,
    pub fy: Option<f64>,
    pub cx: Option<f64>,
    pub cy: Option<f64>,
    /// Horizontal field of view instead of fx/fy/cx/cy (square pixels, centred).
    pub hfov_deg: Option<f64>,
    pub distortion: Option<DistortionConfig>,
    /// Optical centre above the floor, metres; enables the floor plane.
    pub height_m: Option<f64>,
    /// Positive = looking down.
    #[serde(default)]
    pub pitch_deg: f64,
    #[serde(default)]
    pub roll_deg: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistortionConfig {
    /// "opencv" (k1, k2, p1, p2[, k3]) or "fisheye" (k1, k2, k3, k4).
    pub model: String,
    pub coeffs: Vec<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackingConfig {
    /// false: every person gets the default skeleton (paper ablation).
    pub personalize_skeleton: bool,
    /// false: new skeletons start 3 m in front of the camera (paper ablation).
    pub localize_init: bool,
    /// Detection score a new person needs (the paper's alpha; 0.4 rather
    /// than the paper's 0.5, which keeps people seen from the chest up
    /// uncounted for many frames).
    pub birth_score: f64,
    /// Consecutive frames a candidate must be seen before it is confirmed.
    pub birth_frames: u32,
    /// Seconds of stream time a confirmed track may go unseen (missed or
    /// low-score) before it is deleted.
    pub death_s: f64,
    /// Legacy: consecutive missed frames instead of `death_s` (depends on the
    /// frame rate and on frames the daemon drops).
    pub death_frames: Option<u32>,
    /// Seconds a confirmed track hidden behind a nearer tracked person may
    /// go unseen (instead of `death_s`), kept by prediction and counted.
    pub occlusion_s: f64,
    /// Seconds after last seen that a standing confirmed track gone out of
    /// view, or lost in view past `death_s`, is held, unlisted and
    /// uncounted, to come back under its id; its `left` comes then. 0
    /// holds nobody.
    pub away_s: f64,
    /// A matched detection scoring below this counts as a miss for its track.
    pub keep_score: f64,
    /// Upper bound on simultaneous tracks (candidates included).
    pub max_persons: usize,
    /// Association gate: mean keypoint distance divided by the person's size.
    pub gate: f64,
    /// Upright frames over which a track's height is refined before it is
    /// frozen (seated, crouched or bent frames do not count).
    pub height_frames: u32,
    pub default_height_m: f64,
    pub min_height_m: f64,
    pub max_height_m: f64,
    /// Keypoint confidence below which a keypoint is ignored.
    pub min_keypoint_conf: f64,
}

impl Default for TrackingConfig {
    fn default() -> Self {
        TrackingConfig {
            personalize_skeleton: true,
            localize_init: true,
            birth_score: 0.4,
            birth_frames: 2,
            death_s: 0.25,
            death_frames: None,
            occlusion_s: 1.5,
            away_s: 3.0,
            keep_score: 0.25,
            max_persons: 8,
            gate: 1.0,
            height_frames: 20,
            default_height_m: 1.70,
            min_height_m: 1.40,
            max_height_m: 2.10,
            min_keypoint_conf: 0.1,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FitConfig {
    /// Gauss-Newton iterations per person per frame (fixed, bounded).
    pub iterations: u32,
    /// Iterations for the first fit of a new track.
    pub birth_iterations: u32,
    /// Kernel width multiplier at the first iteration of a frame's fit,
    /// narrowing to 1 by half the iterations (graduated non-convexity).
    pub anneal: f64,
    /// The same for a new track's first fit.
    pub birth_anneal: f64,
    /// Width of the Gaussian kernel as a fraction of the person's 2D torso length.
    pub sigma: f64,
    /// Smallest kernel width in pixels.
    pub sigma_min_px: f64,
    /// Joint-limit weight (the paper's w_L).
    pub w_limits: f64,
    /// Acceleration weight (the paper's w_A).
    pub w_accel: f64,
    /// The acceleration weight of the root's depth (along the optical
    /// axis), as a fraction of `w_accel`'s; a person partly behind a nearer
    /// one keeps at least the full weight.
    pub accel_depth: f64,
    /// Weight of the pull towards the neutral posture (`posture`).
    pub w_pose: f64,
    /// Weight of the foot-contact term (used when the floor plane is known).
    pub w_floor: f64,
    /// Weight of the learned pose prior (`data/pose_prior.tsv`, see
    /// `fit::prior`); 0 = off.
    pub w_prior: f64,
    /// "gauss-newton" (default) or "gradient" (the paper's plain gradient ascent).
    pub solver: String,
    /// The posture `w_pose` pulls towards: "auto" (default: standing, or
    /// seated while the legs show a seat), "standing" or "seated"
    /// (`fit::PostureMode`).
    pub posture: String,
}

impl FitConfig {
    /// The mode `posture` names (the default where validation would
    /// refuse it).
    pub fn posture(&self) -> PostureMode {
        PostureMode::from_name(&self.posture).unwrap_or_default()
    }
}

impl Default for FitConfig {
    fn default() -> Self {
        FitConfig {
            iterations: 6,
            birth_iterations: 30,
            anneal: 2.0,
            birth_anneal: 4.0,
            sigma: 0.5,
            sigma_min_px: 4.0,
            w_limits: 0.1,
            w_accel: 0.03,
            accel_depth: 0.25,
            w_pose: 3.0,
            w_floor: 0.3,
            w_prior: 0.05,
            solver: "gauss-newton".into(),
            posture: "auto".into(),
        }
    }
}

pub const MAX_ITERATIONS: u32 = 200;
pub const MAX_PERSONS: usize = 32;

impl Config {
    /// Parses TOML text; `path` names the source in messages.
    /// Every problem is reported at once (syntax, types, unknown keys,
    /// ranges), each with its line.
    pub fn from_toml(text: &str, path: &str) -> Result<Config, ConfigError> {
        let load::Parsed {
            value,
            lines,
            mut problems,
            faulty,
        } = load::parse_all::<Config>(text);
        if let Some(cfg) = &value {
            // A key already reported stood in with a default: not again.
            problems.extend(
                (cfg.validate().into_iter())
                    .filter(|p| !faulty.iter().any(|f| f == load::key_of(p)))
                    .map(|p| lines.locate(p)),
            );
            problems.sort_by_key(|p| load::line_of_problem(p));
        }
        match value {
            Some(cfg) if problems.is_empty() => Ok(cfg),
            _ => Err(ConfigError::Invalid {
                path: path.to_string(),
                problems,
            }),
        }
    }

    /// The `[detector]` section of a config that need not have `[camera]`
    /// (`mocapd detect`); with any other section the whole config is validated.
    pub fn detector_from_toml(text: &str, path: &str) -> Result<DetectorConfig, ConfigError> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct DetectOnly {
            camera: Option<toml::Value>,
            #[serde(default)]
            detector: DetectorConfig,
            tracking: Option<toml::Value>,
            fit: Option<toml::Value>,
            source: Option<toml::Value>,
            pipeline: Option<toml::Value>,
            sinks: Option<toml::Value>,
            log: Option<toml::Value>,
        }
        let load::Parsed {
            value, problems, ..
        } = load::parse_all::<DetectOnly>(text);
        let Some(partial) = value.filter(|_| problems.is_empty()) else {
            return Err(ConfigError::Invalid {
                path: path.to_string(),
                problems,
            });
        };
        let others = [
            &partial.camera,
            &partial.tracking,
            &partial.fit,
            &partial.source,
            &partial.pipeline,
            &partial.sinks,
            &partial.log,
        ];
        if others.iter().any(|v| v.is_some()) {
            return Ok(Config::from_toml(text, path)?.detector);
        }
        let mut problems = Vec::new();
        partial.detector.validate_into(&mut problems);
        checked(partial.detector, problems, path)
    }

    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.display().to_string(),
            source,
        })?;
        let cfg = Config::from_toml(&text, &path.display().to_string())?;
        for n in cfg.notices() {
            tracing::warn!("{}: {n}", path.display());
        }
        Ok(cfg)
    }

    /// What a valid config says that has no effect, each naming its keys
    /// (logged as warnings when a config is loaded).
    pub fn notices(&self) -> Vec<String> {
        let c = &self.camera;
        let mut n = Vec::new();
        if c.height_m.is_none() {
            for (key, v) in [("pitch_deg", c.pitch_deg), ("roll_deg", c.roll_deg)] {
                if v != 0.0 {
                    n.push(format!(
                        "camera.{key} = {v} has no effect without camera.height_m \
                         (the mounting angles place the floor plane, which needs the height)"
                    ));
                }
            }
        }
        n
    }

    /// Every problem of the config, each naming its key path; empty if fine.
    pub fn validate(&self) -> Vec<String> {
        let mut p = Vec::new();
        let c = &self.camera;
        if c.width == 0 || c.width > 16384 {
            p.push(format!("camera.width = {} must be in 1..=16384", c.width));
        }
        if c.height == 0 || c.height > 16384 {
            p.push(format!("camera.height = {} must be in 1..=16384", c.height));
        }
        let pinhole = [("fx", c.fx), ("fy", c.fy), ("cx", c.cx), ("cy", c.cy)];
        let given = pinhole.iter().filter(|(_, v)| v.is_some()).count();
        match (c.hfov_deg, given) {
            (Some(_), n) if n > 0 => p.push(
                "camera.hfov_deg cannot be combined with camera.fx/fy/cx/cy: give one or the other"
                    .into(),
            ),
            (Some(h), _) => {
                if !(h.is_finite() && h > 1.0 && h < 179.0) {
                    p.push(format!("camera.hfov_deg = {h} must be in (1, 179)"));
                }
            }
            (None, 4) => {
                for (k, v) in pinhole {
                    let v = v.unwrap_or(0.0);
                    if !v.is_finite() {
                        p.push(format!("camera.{k} = {v} must be finite"));
                    }
                }
                for k in ["fx", "fy"] {
                    let v = if k == "fx" { c.fx } else { c.fy }.unwrap_or(0.0);
                    if v.is_finite() && v <= 0.0 {
                        p.push(format!("camera.{k} = {v} must be positive"));
                    }
                }
            }
            (None, _) => {
                for (k, v) in pinhole {
                    if v.is_none() {
                        p.push(format!(
                            "camera.{k} is missing (give fx, fy, cx, cy, or hfov_deg)"
                        ));
                    }
                }
            }
        }
        if let Some(d) = &c.distortion {
            let n = d.coeffs.len();
            match d.model.as_str() {
                "opencv" if n == 4 || n == 5 => {}
                "opencv" => p.push(format!(
                    "camera.distortion.coeffs has {n} values; model \"opencv\" takes 4 or 5 (k1, k2, p1, p2[, k3])"
                )),
                "fisheye" if n == 4 => {}
                "fisheye" => p.push(format!(
                    "camera.distortion.coeffs has {n} values; model \"fisheye\" takes 4 (k1, k2, k3, k4)"
                )),
                m => p.push(format!(
                    "camera.distortion.model = \"{m}\" is not known (use \"opencv\" or \"fisheye\")"
                )),
            }
            if d.coeffs.iter().any(|v| !v.is_finite()) {
                p.push("camera.distortion.coeffs must all be finite".into());
            }
        }
        if let Some(h) = c.height_m {
            if !(h.is_finite() && h > 0.05 && h < 50.0) {
                p.push(format!("camera.height_m = {h} must be in (0.05, 50)"));
            }
        }
        if !(c.pitch_deg.is_finite() && c.pitch_deg.abs() < 89.0) {
            p.push(format!(
                "camera.pitch_deg = {} must be in (-89, 89)",
                c.pitch_deg
            ));
        }
        if !(c.roll_deg.is_finite() && c.roll_deg.abs() < 89.0) {
            p.push(format!(
                "camera.roll_deg = {} must be in (-89, 89)",
                c.roll_deg
            ));
        }

        let t = &self.tracking;
        unit(&mut p, "tracking.birth_score", t.birth_score);
        unit(&mut p, "tracking.keep_score", t.keep_score);
        unit(&mut p, "tracking.min_keypoint_conf", t.min_keypoint_conf);
        range_u(&mut p, "tracking.birth_frames", t.birth_frames, 1, 1000);
        if let Some(n) = t.death_frames {
            range_u(&mut p, "tracking.death_frames", n, 1, 100_000);
        }
        if !(t.death_s.is_finite() && t.death_s > 0.0 && t.death_s <= 3600.0) {
            p.push(format!(
                "tracking.death_s = {} must be in (0, 3600] seconds",
                t.death_s
            ));
        }
        for (key, s) in [("occlusion_s", t.occlusion_s), ("away_s", t.away_s)] {
            if !(s.is_finite() && (0.0..=3600.0).contains(&s)) {
                p.push(format!("tracking.{key} = {s} must be in [0, 3600] seconds"));
            }
        }
        range_u(&mut p, "tracking.height_frames", t.height_frames, 1, 10_000);
        if t.max_persons == 0 || t.max_persons > MAX_PERSONS {
            p.push(format!(
                "tracking.max_persons = {} must be in 1..={MAX_PERSONS}",
                t.max_persons
            ));
        }
        positive(&mut p, "tracking.gate", t.gate);
        for (k, v) in [
            ("tracking.default_height_m", t.default_height_m),
            ("tracking.min_height_m", t.min_height_m),
            ("tracking.max_height_m", t.max_height_m),
        ] {
            if !(v.is_finite() && (0.5..=2.6).contains(&v)) {
                p.push(format!("{k} = {v} must be in [0.5, 2.6]"));
            }
        }
        if t.min_height_m > t.max_height_m {
            p.push("tracking.min_height_m must not exceed tracking.max_height_m".into());
        } else if !(t.min_height_m..=t.max_height_m).contains(&t.default_height_m) {
            p.push("tracking.default_height_m must lie within [min_height_m, max_height_m]".into());
        }

        self.detector.validate_into(&mut p);
        if let Some(s) = &self.source {
            s.validate_into(&mut p);
        }
        self.pipeline.validate_into(&mut p);
        self.log.validate_into(&mut p);
        self.sinks.validate_into(&mut p, t.max_persons);

        let f = &self.fit;
        range_u(&mut p, "fit.iterations", f.iterations, 1, MAX_ITERATIONS);
        range_u(
            &mut p,
            "fit.birth_iterations",
            f.birth_iterations,
            1,
            MAX_ITERATIONS,
        );
        positive(&mut p, "fit.sigma", f.sigma);
        for (k, v) in [
            ("fit.anneal", f.anneal),
            ("fit.birth_anneal", f.birth_anneal),
        ] {
            if !(v.is_finite() && (1.0..=100.0).contains(&v)) {
                p.push(format!("{k} = {v} must be in [1, 100]"));
            }
        }
        positive(&mut p, "fit.sigma_min_px", f.sigma_min_px);
        for (k, v) in [
            ("fit.w_limits", f.w_limits),
            ("fit.w_accel", f.w_accel),
            ("fit.accel_depth", f.accel_depth),
            ("fit.w_pose", f.w_pose),
            ("fit.w_floor", f.w_floor),
            ("fit.w_prior", f.w_prior),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                p.push(format!("{k} = {v} must be a finite number >= 0"));
            }
        }
        if f.solver != "gauss-newton" && f.solver != "gradient" {
            p.push(format!(
                "fit.solver = \"{}\" is not known (use \"gauss-newton\" or \"gradient\")",
                f.solver
            ));
        }
        if PostureMode::from_name(&f.posture).is_none() {
            p.push(format!(
                "fit.posture = \"{}\" is not known (use \"{}\")",
                f.posture,
                PostureMode::NAMES.join("\", \"")
            ));
        }
        p
    }
}

impl DetectorConfig {
    /// Appends the section's problems, each naming its key.
    fn validate_into(&self, p: &mut Vec<String>) {
        let d = self;
        if d.input_size % 32 != 0 || !(96..=1024).contains(&d.input_size) {
            p.push(format!(
                "detector.input_size = {} must be a multiple of 32 in 96..=1024",
                d.input_size
            ));
        }
        if d.input_width != 0 && (d.input_width % 32 != 0 || !(96..=1024).contains(&d.input_width))
        {
            p.push(format!(
                "detector.input_width = {} must be 0 (square, input_size) or a multiple of 32 in 96..=1024",
                d.input_width
            ));
        }
        unit(p, "detector.min_score", d.min_score);
        range_u(p, "detector.threads", d.threads, 1, 64);
        range_u(p, "detector.tile_grid[0]", d.tile_grid[0], 1, 4);
        range_u(p, "detector.tile_grid[1]", d.tile_grid[1], 1, 4);
        range_f(p, "detector.tile_overlap", d.tile_overlap, 0.0, 0.5);
        range_u(p, "detector.max_inferences", d.max_inferences, 1, 17);
        range_u(p, "detector.tile_every", d.tile_every, 0, 100_000);
        range_f(p, "detector.tile_below_px", d.tile_below_px, 0.0, 1024.0);
        range_u(p, "detector.warmup", d.warmup, 0, 100);
        if !["disable", "basic", "extended", "all"].contains(&d.optimization.as_str()) {
            p.push(format!(
                "detector.optimization = \"{}\" is not known (use disable, basic, extended or all)",
                d.optimization
            ));
        }
        if d.model.is_empty() {
            p.push("detector.model must name an ONNX file".into());
        }
        let unknown: Vec<&String> = (d.providers.iter())
            .filter(|e| !PROVIDERS.contains(&e.as_str()))
            .collect();
        let dup = (1..d.providers.len()).any(|i| d.providers[..i].contains(&d.providers[i]));
        if d.providers.is_empty() || !unknown.is_empty() || dup {
            p.push(format!(
                "detector.providers = {:?}: name each of {} at most once, in order of preference (the CPU is always the last resort)",
                d.providers,
                PROVIDERS.join(", ")
            ));
        }
    }
}

impl Config {
    /// What `mocapd run` needs beyond a valid config: a source and a sink.
    pub fn run_problems(&self) -> Vec<String> {
        let mut p = Vec::new();
        if self.source.is_none() {
            p.push(format!(
                "[source] is missing: mocapd run needs source.uri ({})",
                daemon::SOURCE_SCHEMES
            ));
        }
        if self.sinks.count() == 0 {
            p.push(
                "no sink: mocapd run needs at least one, e.g. [sinks.jsonl] path = \"-\"".into(),
            );
        }
        p
    }

    /// Loads a config for `mocapd run`: valid, with a source and a sink.
    pub fn load_for_run(path: &Path) -> Result<Config, ConfigError> {
        let cfg = Config::load(path)?;
        let problems = cfg.run_problems();
        checked(cfg, problems, &path.display().to_string())
    }
}

fn unit(p: &mut Vec<String>, key: &str, v: f64) {
    if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
        p.push(format!("{key} = {v} must be in [0, 1]"));
    }
}

fn positive(p: &mut Vec<String>, key: &str, v: f64) {
    if !(v.is_finite() && v > 0.0) {
        p.push(format!("{key} = {v} must be a finite number > 0"));
    }
}

fn range_f(p: &mut Vec<String>, key: &str, v: f64, lo: f64, hi: f64) {
    if !(v.is_finite() && (lo..=hi).contains(&v)) {
        p.push(format!("{key} = {v} must be in [{lo}, {hi}]"));
    }
}

fn range_u(p: &mut Vec<String>, key: &str, v: u32, lo: u32, hi: u32) {
    if !(lo..=hi).contains(&v) {
        p.push(format!("{key} = {v} must be in {lo}..={hi}"));
    }
}

/// `Ok(value)` if no problem was found, else every problem.
fn checked<T>(value: T, problems: Vec<String>, file: &str) -> Result<T, ConfigError> {
    if problems.is_empty() {
        Ok(value)
    } else {
        Err(ConfigError::Invalid {
            path: file.to_string(),
            problems,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::Posture;

    const MIN: &str =
        "[camera]\nwidth = 640\nheight = 480\nfx = 600.0\nfy = 600.0\ncx = 320.0\ncy = 240.0\n";

    #[test]
    fn camera_only_is_valid_with_defaults() {
        let c = Config::from_toml(MIN, "t.toml").unwrap();
        assert!(c.tracking.personalize_skeleton && c.tracking.localize_init);
        assert_eq!(c.fit.iterations, 6);
    }

    #[test]
    fn mounting_angles_without_a_height_are_noticed() {
        let angles = format!("{MIN}pitch_deg = 24.0\nroll_deg = -2.0\n");
        let n = Config::from_toml(&angles, "t.toml").unwrap().notices();
        assert_eq!(n.len(), 2, "{n:?}");
        assert!(n[0].contains("camera.pitch_deg = 24") && n[0].contains("camera.height_m"));
        assert!(n[1].contains("camera.roll_deg = -2"));
        let mounted = format!("{angles}height_m = 1.2\n");
        assert!(Config::from_toml(&mounted, "t.toml")
            .unwrap()
            .notices()
            .is_empty());
        assert!(Config::from_toml(MIN, "t.toml")
            .unwrap()
            .notices()
            .is_empty());
    }

    #[test]
    fn missing_camera_is_named() {
        let e = Config::from_toml("[tracking]\n", "t.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("camera"), "{e}");
    }

    #[test]
    fn unknown_key_is_named_with_line() {
        let e = Config::from_toml(&format!("{MIN}bogus = 1\n"), "t.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("bogus") && e.contains("line 8"), "{e}");
        let e = Config::from_toml(&format!("{MIN}[fit]\nitters = 3\n"), "t.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("itters"), "{e}");
    }

    #[test]
    fn occlusion_s_and_away_s_default_and_bad_values_are_named() {
        let c = Config::from_toml(MIN, "t.toml").unwrap();
        assert_eq!((c.tracking.occlusion_s, c.tracking.away_s), (1.5, 3.0));
        for key in ["occlusion_s", "away_s"] {
            for bad in ["-1.0", "nan", "4000.0"] {
                let text = format!("{MIN}[tracking]\n{key} = {bad}\n");
                let e = Config::from_toml(&text, "t.toml").unwrap_err().to_string();
                assert!(
                    e.contains(&format!("tracking.{key} = ")) && e.contains("[0, 3600]"),
                    "{e}"
                );
            }
            let text = format!("{MIN}[tracking]\n{key} = 0.0\n");
            assert!(Config::from_toml(&text, "t.toml").is_ok(), "0 turns it off");
        }
    }

    #[test]
    fn the_depth_share_of_the_acceleration_weight_has_a_default_and_is_checked() {
        let c = Config::from_toml(MIN, "t.toml").unwrap();
        assert_eq!(c.fit.accel_depth, 0.25);
        let text = format!("{MIN}[fit]\naccel_depth = -0.5\n");
        let e = Config::from_toml(&text, "t.toml").unwrap_err().to_string();
        assert!(
            e.contains("fit.accel_depth = -0.5 must be a finite number >= 0"),
            "{e}"
        );
        let firm = format!("{MIN}[fit]\naccel_depth = 1.0\n");
        let c = Config::from_toml(&firm, "t.toml").unwrap();
        assert_eq!(c.fit.accel_depth, 1.0);
    }

    #[test]
    fn the_posture_defaults_to_auto_and_an_unknown_one_is_named() {
        let c = Config::from_toml(MIN, "t.toml").unwrap();
        assert_eq!(c.fit.posture(), PostureMode::Auto);
        let seated = format!("{MIN}[fit]\nposture = \"seated\"\n");
        let c = Config::from_toml(&seated, "t.toml").unwrap();
        assert_eq!(c.fit.posture(), PostureMode::Always(Posture::Seated));
        let text = format!("{MIN}[fit]\nposture = \"sitting\"\niterations = 0\n");
        let e = Config::from_toml(&text, "t.toml").unwrap_err().to_string();
        assert!(
            e.contains(
                "fit.posture = \"sitting\" is not known (use \"auto\", \"standing\", \"seated\")"
            ),
            "{e}"
        );
        // Listed with the section's other problems, not instead of them.
        assert!(e.contains("fit.iterations"), "{e}");
    }

    #[test]
    fn the_learned_prior_is_on_by_default_and_its_weight_checked() {
        let c = Config::from_toml(MIN, "t.toml").unwrap();
        assert_eq!(c.fit.w_prior, 0.05);
        let text = format!("{MIN}[fit]\nw_prior = -0.1\n");
        let e = Config::from_toml(&text, "t.toml").unwrap_err().to_string();
        assert!(
            e.contains("fit.w_prior = -0.1 must be a finite number >= 0"),
            "{e}"
        );
        let off = format!("{MIN}[fit]\nw_prior = 0.0\n");
        assert_eq!(Config::from_toml(&off, "t.toml").unwrap().fit.w_prior, 0.0);
    }

    #[test]
    fn every_problem_is_listed() {
        let text = format!("{MIN}[fit]\niterations = 0\nsigma = -1\n[tracking]\nbirth_score = 2\n");
        let e = Config::from_toml(&text, "t.toml").unwrap_err();
        let ConfigError::Invalid { problems, .. } = e else {
            panic!("{e}")
        };
        assert_eq!(problems.len(), 3, "{problems:?}");
        assert!(problems.iter().any(|p| p.starts_with("fit.iterations")));
        assert!(problems.iter().any(|p| p.starts_with("fit.sigma")));
        assert!(problems
            .iter()
            .any(|p| p.starts_with("tracking.birth_score")));
    }

    #[test]
    fn detector_section_alone_is_enough_for_detect() {
        let d = Config::detector_from_toml("[detector]\ninput_size = 320\n", "d.toml").unwrap();
        assert_eq!((d.input_size, d.threads), (320, 2));
        let e = Config::detector_from_toml("[detector]\ninput_size = 300\n", "d.toml").unwrap_err();
        assert!(e.to_string().contains("detector.input_size = 300"), "{e}");
        let d = Config::detector_from_toml("[detector]\ninput_width = 448\n", "d.toml").unwrap();
        assert_eq!(d.input_dims(), (448, 256));
        assert_eq!(DetectorConfig::default().input_dims(), (256, 256));
        let e =
            Config::detector_from_toml("[detector]\ninput_width = 450\n", "d.toml").unwrap_err();
        assert!(e.to_string().contains("detector.input_width = 450"), "{e}");
        let e = Config::detector_from_toml("[detector]\nmodle = \"x\"\n", "d.toml").unwrap_err();
        assert!(e.to_string().contains("modle"), "{e}");
        // With a [camera] the whole file must be valid.
        let e = Config::detector_from_toml("[camera]\nwidth = 640\n", "d.toml").unwrap_err();
        assert!(e.to_string().contains("height"), "{e}");
        assert_eq!(
            Config::detector_from_toml(MIN, "d.toml")
                .unwrap()
                .input_size,
            256
        );
    }

    #[test]
    fn hfov_and_pinhole_conflict_and_distortion_arity() {
        let text = "[camera]\nwidth = 640\nheight = 480\nhfov_deg = 60\nfx = 500\n\
                    distortion = { model = \"fisheye\", coeffs = [0.1] }\n";
        let e = Config::from_toml(text, "t.toml").unwrap_err().to_string();
        assert!(e.contains("camera.hfov_deg cannot be combined"), "{e}");
        assert!(e.contains("camera.distortion.coeffs has 1"), "{e}");
    }
}
