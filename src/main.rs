//! The `mocapd` binary: parses the command line, sets up tracing, loads the
//! config and calls the library. Errors become one sentence on stderr and a
//! sysexits.h exit code; nothing here panics on bad input.

use clap::{Parser, Subcommand};
use mocapd::config::Config;
use mocapd::error::Error;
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
    /// More log output (-v info, -vv debug, -vvv trace); RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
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
    /// Validates a config and prints every problem with its key path.
    CheckConfig { file: PathBuf },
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
    init_tracing(cli.verbose);
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("mocapd: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn init_tracing(verbose: u8) {
    let level = match verbose {
        0 => "warn",
        1 => "info",
        2 => "debug",
        _ => "trace",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(level));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(io::stderr)
        .init();
}

fn run(cmd: Command) -> Result<(), Error> {
    match cmd {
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
                "fit done"
            );
            Ok(())
        }
        Command::CheckConfig { file } => check_config(&file),
    }
}

fn check_config(file: &Path) -> Result<(), Error> {
    let cfg = match Config::load(file) {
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
