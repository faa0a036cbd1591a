//! Where the log goes and how it looks: tracing to stderr, the level from
//! `RUST_LOG`, else `-v`, else `[log] level`; text or JSON lines. Under
//! journald (`JOURNAL_STREAM` set, as systemd does for a service) text lines
//! carry no timestamp (the journal stamps them) and start with the syslog
//! priority (`<3>` error ... `<7>` debug), which journald strips and keeps
//! as the entry's priority, so `journalctl -u mocapd -p warning` works.
//! A SIGHUP reload applies a new `[log] level` (`reloaded`) unless
//! `RUST_LOG` or `-v` set the level; the format stays until a restart.

use crate::config::{LogConfig, LogFormat};
use std::fmt;
use std::io::{self, IsTerminal};
use std::sync::OnceLock;
use tracing::{Event, Level, Subscriber};
use tracing_subscriber::fmt::format::{self, FormatEvent, FormatFields, Writer};
use tracing_subscriber::fmt::FmtContext;
use tracing_subscriber::registry::LookupSpan;
use tracing_subscriber::{reload, EnvFilter};

/// Replaces the running filter; set by `init` when the level came from the
/// config, so a reload may change it.
type SetFilter = Box<dyn Fn(EnvFilter) -> Result<(), String> + Send + Sync>;
static SET_FILTER: OnceLock<SetFilter> = OnceLock::new();

/// The filter: `RUST_LOG` if set, else `verbose` (from `-v`, already
/// offset by the command's base level) if above zero, else `config`; and
/// whether it came from `config`.
fn filter(verbose: u8, config: &str) -> (EnvFilter, bool) {
    if let Ok(f) = EnvFilter::try_from_default_env() {
        return (f, false);
    }
    let level = match verbose {
        0 => config,
        1 => "info",
        2 => "debug",
        _ => "trace",
    };
    let f = EnvFilter::try_new(level).unwrap_or_else(|_| EnvFilter::new("info"));
    (f, verbose == 0)
}

/// Installs the subscriber (once, at start-up), with the level from
/// `RUST_LOG`, else `verbose`, else `config`.
pub fn init(verbose: u8, config: &str, format: LogFormat) {
    let (filter, from_config) = filter(verbose, config);
    let journald = std::env::var_os("JOURNAL_STREAM").is_some();
    let b = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(io::stderr);
    match (format, journald) {
        (LogFormat::Json, _) => {
            let b = b.json().with_current_span(false).with_filter_reloading();
            keep(b.reload_handle(), from_config);
            b.init()
        }
        (LogFormat::Text, true) => {
            let b = b
                .with_ansi(false)
                .event_format(Journald(format::format().without_time()))
                .with_filter_reloading();
            keep(b.reload_handle(), from_config);
            b.init()
        }
        (LogFormat::Text, false) => {
            let b = b
                .with_ansi(io::stderr().is_terminal())
                .with_filter_reloading();
            keep(b.reload_handle(), from_config);
            b.init()
        }
    }
}

fn keep<S: 'static>(h: reload::Handle<EnvFilter, S>, from_config: bool) {
    if from_config {
        let _ = SET_FILTER.set(Box::new(move |f| h.reload(f).map_err(|e| e.to_string())));
    }
}

/// After a reload: applies the new `[log] level` when the config sets the
/// level, and says what stays as it was.
pub fn reloaded(old: &LogConfig, new: &LogConfig) {
    if new.format != old.format {
        tracing::warn!(
            "log.format = {:?} takes effect at the next start; the log keeps its format",
            new.format
        );
    }
    if new.level == old.level {
        return;
    }
    let Some(set) = SET_FILTER.get() else {
        tracing::warn!(
            level = %new.level,
            "log.level changed, but RUST_LOG or -v sets the level; it stays"
        );
        return;
    };
    // The level was validated with the config.
    match EnvFilter::try_new(&new.level)
        .map_err(|e| e.to_string())
        .and_then(set)
    {
        Ok(()) => tracing::info!(level = %new.level, "log level changed"),
        Err(e) => tracing::error!("log.level = {:?} not applied: {e}", new.level),
    }
}

/// The syslog priority of a level (sd-daemon(3)).
pub fn priority(level: Level) -> u8 {
    match level {
        Level::ERROR => 3,
        Level::WARN => 4,
        Level::INFO => 6,
        _ => 7,
    }
}

/// A text format with the `<N>` priority prefix journald understands.
struct Journald<F>(F);

impl<S, N, F> FormatEvent<S, N> for Journald<F>
where
    S: Subscriber + for<'a> LookupSpan<'a>,
    N: for<'a> FormatFields<'a> + 'static,
    F: FormatEvent<S, N>,
{
    fn format_event(
        &self,
        ctx: &FmtContext<'_, S, N>,
        mut w: Writer<'_>,
        event: &Event<'_>,
    ) -> fmt::Result {
        write!(w, "<{}>", priority(*event.metadata().level()))?;
        self.0.format_event(ctx, w, event)
    }
}
