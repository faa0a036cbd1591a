//! The `mocapd` binary: parses the command line, sets up tracing, loads the
//! config and calls the library. Errors become one sentence on stderr and a
//! sysexits.h exit code; nothing here panics on bad input.

use clap::{Parser, Subcommand};
use mocapd::config::{Config, ConfigError, LogFormat};
use mocapd::error::Error;
use mocapd::logging;
use std::fs::File;
use std::io::{self, BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "mocapd",
    version,
    about = "Multi-person monocular 3D motion capture"
)]
struct Cli {
    /// More log output (-v info, -vv debug, -vvv trace; for `run`, whose
    /// level is `[log] level`, -v debug and -vv trace); RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The daemon: source -> detector -> tracker/fitter -> sinks, until
    /// SIGTERM/SIGINT (SIGHUP re-reads the config).
    Run {
        #[arg(long)]
        config: PathBuf,
    },
    /// Lists V4L2 cameras (or one), their formats, sizes and frame rates.
    Probe {
        /// A device (/dev/video0 or a /dev/v4l/by-id link); all when absent.
        device: Option<String>,
    },
    /// Offline tracking and 3D fitting of a detections JSONL stream.
    Fit {
        #[arg(long)]
        config: PathBuf,
        /// Detections JSONL, `-` for stdin.
        #[arg(long)]
        detections: String,
        /// Poses JSONL, `-` for stdout.
        #[arg(long)]
        out: String,
    },
    /// Runs only the 2D detector over a file source, writes detections JSONL.
    Detect {
        /// Config with a [detector] section (defaults without one).
        #[arg(long)]
        config: Option<PathBuf>,
        /// y4m:PATH, y4m:- (stdin) or images:DIR.
        #[arg(long)]
        source: String,
        /// Detections JSONL, `-` for stdout.
        #[arg(long)]
        out: String,
        /// Frame rate of an image folder (t = n / fps).
        #[arg(long, default_value_t = 30.0)]
        fps: f64,
    },
    /// Validates a config and prints every problem with its key path.
    CheckConfig { file: PathBuf },
    /// Draws the 2D keypoints, the fitted skeletons reprojected with their
    /// ids and the floor grid over the frames of a file source, as PNGs or
    /// one Y4M stream: a camera's calibration checked at a glance.
    Render {
        #[arg(long)]
        config: PathBuf,
        /// y4m:PATH, y4m:- (stdin) or images:DIR.
        #[arg(long)]
        source: String,
        /// A folder for frame_NNNNNN.png (created); PATH.y4m for one
        /// YUV4MPEG2 stream of the drawn frames; `-` for that stream on
        /// stdout (`| ffplay -`, `| ffmpeg -i - -pix_fmt yuv420p out.mp4`).
        #[arg(long)]
        out: PathBuf,
        /// Draw every Nth frame (all are tracked).
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
        every: u64,
    },
    /// Writes a synthetic benchmark scene: detections, ground truth, camera config.
    Sim {
        /// walk, distorted, crossing, crowd1..crowd6 (N people in view at once),
        /// real motion: street, kiosk, street-held, kiosk-held; scripted
        /// moves: moves, moves-held; seated in a car: cabin, cabin-held; close
        /// to a kiosk camera, legs out of view: approach, approach-held; legs
        /// hidden by desks and a counter: office, office-held.
        #[arg(long, default_value = "walk")]
        scenario: String,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Detector noise level (1 = default, 0 = perfect detections).
        #[arg(long, default_value_t = 1.0)]
        noise: f64,
        /// Detections JSONL, `-` for stdout.
        #[arg(long)]
        detections: String,
        #[arg(long)]
        truth: Option<PathBuf>,
        /// Where to write the scene's `[camera]` config.
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Scores a poses stream against a simulated scene's ground truth.
    Eval {
        #[arg(long)]
        config: PathBuf,
        #[arg(long)]
        truth: String,
        #[arg(long)]
        poses: String,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 64 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    // The daemon logs its stats and events at `[log] level` (info by
    // default), the other commands at warn; -v raises both a step a time.
    // A config that does not load leaves the defaults; `run` reports why.
    // `run` loads its config here, once: the log settings come from it.
    let run_cfg = match &cli.command {
        Command::Run { config } => Some(Config::load_for_run(config)),
        _ => None,
    };
    let (level, format, base) = match &run_cfg {
        Some(Ok(c)) => (c.log.level.clone(), c.log.format, 1),
        Some(Err(_)) => ("info".into(), LogFormat::Text, 1),
        None => ("warn".into(), LogFormat::Text, 0),
    };
    let verbose = match cli.verbose {
        0 => 0,
        v => v.saturating_add(base),
    };
    logging::init(verbose, &level, format);
    match run(cli.command, run_cfg) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("mocapd: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn run(cmd: Command, run_cfg: Option<Result<Config, ConfigError>>) -> Result<(), Error> {
    match cmd {
        Command::Run { config } => {
            let cfg = match run_cfg {
                Some(loaded) => loaded?,
                None => Config::load_for_run(&config)?,
            };
            let signals = mocapd::pipeline::Signals::default();
            for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
                // A second signal while draining exits at once (code 1).
                signal_hook::flag::register_conditional_shutdown(sig, 1, signals.term.clone())
                    .and_then(|_| signal_hook::flag::register(sig, signals.term.clone()))
                    .map_err(|e| Error::io("installing the signal handlers", e))?;
            }
            signal_hook::flag::register(signal_hook::consts::SIGHUP, signals.hup.clone())
                .map_err(|e| Error::io("installing the signal handlers", e))?;
            mocapd::pipeline::run(&config, cfg, &signals)
        }
        Command::Render {
            config,
            source,
            out,
            every,
        } => {
            let cfg = Config::load(&config)?;
            let out = mocapd::render::Output::from_arg(&out);
            let (n, d) = mocapd::render::run(&cfg, &source, &out, every)?;
            let summary = format!(
                "{}: {n} frame(s) drawn: {} skeleton(s), {} detection(s), {} floor-grid segment(s)",
                out.name(),
                d.skeletons,
                d.detections,
                d.grid_segments
            );
            // With the stream on stdout, nothing else may go there.
            if out == mocapd::render::Output::Stdout {
                eprintln!("{summary}");
            } else {
                println!("{summary}");
            }
            Ok(())
        }
        Command::Probe { device } => {
            print!("{}", mocapd::source::v4l2::probe(device.as_deref())?);
            Ok(())
        }
        Command::Fit {
            config,
            detections,
            out,
        } => {
            let cfg = Config::load(&config)?;
            let input = open_input(&detections)?;
            let output = open_output(&out)?;
            let s = mocapd::offline::run_fit(&cfg, input, display_name(&detections), output)?;
            tracing::info!(
                frames = s.frames,
                tracks = s.tracks,
                max_count = s.max_count,
                dropped_detections = s.stats.dropped_detections,
                births_refused_full = s.stats.births_refused_full,
                swaps_fixed = s.stats.swaps_fixed,
                turned_about = s.stats.turned_about,
                unmirrored = s.stats.unmirrored,
                "fit done"
            );
            if let Some(why) = &s.nobody_counted {
                tracing::warn!("{why}");
            }
            Ok(())
        }
        Command::CheckConfig { file } => check_config(&file),
        Command::Detect {
            config,
            source,
            out,
            fps,
        } => {
            if !(fps.is_finite() && fps > 0.0 && fps <= 1000.0) {
                return Err(Error::Usage(format!("--fps {fps}: must be in (0, 1000]")));
            }
            let detector = match config {
                Some(p) => load_detector_config(&p)?,
                None => mocapd::config::DetectorConfig::default(),
            };
            let output = open_output(&out)?;
            let s = mocapd::offline::run_detect(&detector, &source, fps, output)?;
            let median = |f: fn(&mocapd::detect::Timing) -> u64| {
                let ms: Vec<f64> = s.timings.iter().map(|t| f(t) as f64 / 1e6).collect();
                mocapd::bench::quantile(&ms, 0.5)
            };
            tracing::info!(
                frames = s.frames,
                persons = s.persons,
                preprocess_ms = median(|t| t.preprocess_ns),
                inference_ms = median(|t| t.inference_ns),
                decode_ms = median(|t| t.decode_ns),
                inferences = s.timings.iter().map(|t| t.passes as u64).sum::<u64>(),
                tiled = %mocapd::detect::tiles::why_counts(s.timings.iter().map(|t| t.tiled)),
                "detect done"
            );
            Ok(())
        }
        Command::Sim {
            scenario,
            seed,
            noise,
            detections,
            truth,
            config,
        } => sim(&scenario, seed, noise, &detections, truth, config),
        Command::Eval {
            config,
            truth,
            poses,
        } => {
            let cfg = Config::load(&config)?;
            let truth: Vec<mocapd::sim::TruthFrame> = read_jsonl(&truth)?;
            let poses: Vec<mocapd::formats::PoseFrame> = read_jsonl(&poses)?;
            let cam = mocapd::camera::Camera::from_config(&cfg.camera);
            print!("{}", mocapd::sim::evaluate(&cam, &truth, &poses));
            Ok(())
        }
    }
}

fn sim(
    scenario: &str,
    seed: u64,
    noise: f64,
    detections: &str,
    truth: Option<PathBuf>,
    config: Option<PathBuf>,
) -> Result<(), Error> {
    let scenario: mocapd::sim::Scenario = scenario.parse().map_err(|_| {
        Error::Usage(format!(
            "--scenario {scenario}: use walk, distorted, crossing, crowd1..crowd6, \
             street, kiosk, street-held, kiosk-held, moves, moves-held, cabin, cabin-held, \
             approach, approach-held, office or office-held"
        ))
    })?;
    if !(noise.is_finite() && (0.0..=10.0).contains(&noise)) {
        return Err(Error::Usage(format!("--noise {noise}: must be in [0, 10]")));
    }
    let scene = mocapd::sim::generate(scenario, seed, noise);
    write_jsonl(detections, &scene.detections)?;
    if let Some(p) = truth {
        write_jsonl(&p.display().to_string(), &scene.truth)?;
    }
    if let Some(p) = config {
        std::fs::write(&p, &scene.camera_toml)
            .map_err(|e| Error::io(format!("cannot write {}", p.display()), e))?;
    }
    Ok(())
}

fn write_jsonl<T: serde::Serialize>(path: &str, items: &[T]) -> Result<(), Error> {
    let mut out = mocapd::offline::JsonLines::new(open_output(path)?, "JSONL");
    for it in items {
        out.write(it)?;
    }
    out.finish()
}

fn read_jsonl<T: serde::de::DeserializeOwned>(path: &str) -> Result<Vec<T>, Error> {
    let input = open_input(path)?;
    let mut v = Vec::new();
    for (i, line) in input.lines().enumerate() {
        let line = line.map_err(|e| Error::io(format!("reading {path}"), e))?;
        if line.trim().is_empty() {
            continue;
        }
        let item = serde_json::from_str(&line).map_err(|e| {
            Error::Input(mocapd::formats::InputError::Bad {
                source_name: path.to_string(),
                line: i + 1,
                message: e.to_string(),
            })
        })?;
        v.push(item);
    }
    Ok(v)
}

/// The [detector] section of a config file; `detect` needs no [camera].
fn load_detector_config(path: &Path) -> Result<mocapd::config::DetectorConfig, Error> {
    let text = std::fs::read_to_string(path).map_err(|source| {
        Error::Config(mocapd::config::ConfigError::Read {
            path: path.display().to_string(),
            source,
        })
    })?;
    Ok(mocapd::config::Config::detector_from_toml(
        &text,
        &path.display().to_string(),
    )?)
}

fn check_config(file: &Path) -> Result<(), Error> {
    // A daemon's config (it has a source or a sink) is checked as `run`
    // would: a source and a sink are then required too.
    let daemon = |c: &Config| c.source.is_some() || c.sinks.count() > 0;
    let loaded = Config::load(file).and_then(|c| {
        let problems = if daemon(&c) {
            c.run_problems()
        } else {
            Vec::new()
        };
        if problems.is_empty() {
            Ok(c)
        } else {
            Err(mocapd::config::ConfigError::Invalid {
                path: file.display().to_string(),
                problems,
            })
        }
    });
    let cfg = match loaded {
        Ok(c) => c,
        Err(mocapd::config::ConfigError::Invalid { path, problems }) => {
            for p in &problems {
                eprintln!("{path}: {p}");
            }
            return Err(Error::Config(mocapd::config::ConfigError::Invalid {
                path,
                problems: vec![format!("{} problem(s)", problems.len())],
            }));
        }
        Err(e) => return Err(e.into()),
    };
    let mut out = io::stdout().lock();
    let _ = writeln!(
        out,
        "{}: ok (camera {}x{}, floor plane {}, {} fit iterations, up to {} persons)",
        file.display(),
        cfg.camera.width,
        cfg.camera.height,
        if cfg.camera.height_m.is_some() {
            "on"
        } else {
            "off"
        },
        cfg.fit.iterations,
        cfg.tracking.max_persons
    );
    let n = cfg.tracking.max_persons;
    if let Some(u) = &cfg.sinks.uart {
        let _ = writeln!(out, "  {}", u.summary(n));
    }
    if let Some(c) = &cfg.sinks.can {
        let _ = writeln!(out, "  {}", c.summary(n));
    }
    Ok(())
}

fn display_name(path: &str) -> &str {
    if path == "-" {
        "<stdin>"
    } else {
        path
    }
}

fn open_input(path: &str) -> Result<Box<dyn BufRead>, Error> {
    if path == "-" {
        return Ok(Box::new(BufReader::new(io::stdin())));
    }
    let f = File::open(path).map_err(|e| Error::io(format!("cannot open {path}"), e))?;
    Ok(Box::new(BufReader::new(f)))
}

fn open_output(path: &str) -> Result<Box<dyn Write>, Error> {
    if path == "-" {
        return Ok(Box::new(BufWriter::new(io::stdout())));
    }
    let f = File::create(path).map_err(|e| Error::io(format!("cannot create {path}"), e))?;
    Ok(Box::new(BufWriter::new(f)))
}
