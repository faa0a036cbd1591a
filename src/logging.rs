//! Where the log goes and how it looks: tracing to stderr, the level from
//! `RUST_LOG`, else `-v`, else `[log] level`; text or JSON lines. Under
//! journald (`JOURNAL_STREAM` set, as systemd does for a service) text lines
//! carry no timestamp (the journal stamps them) and start with the syslog
//! priority (`<3>` error ... `<7>` debug), which journald strips and keeps
//! as the entry's priority, so `journalctl -u mocapd -p warning` works.

use crate::config::LogFormat;
use std::fmt;
use std::io::{self, IsTerminal};
use tracing::{Event, Level, Subscriber};
use tracing_subscriber::fmt::format::{self, FormatEvent, FormatFields, Writer};
use tracing_subscriber::fmt::FmtContext;
use tracing_subscriber::registry::LookupSpan;
use tracing_subscriber::EnvFilter;

/// The filter: `RUST_LOG` if set, else `verbose` (from `-v`, already
/// offset by the command's base level) if above zero, else `config`.
pub fn filter(verbose: u8, config: &str) -> EnvFilter {
    if let Ok(f) = EnvFilter::try_from_default_env() {
        return f;
    }
    let level = match verbose {
        0 => config,
        1 => "info",
        2 => "debug",
        _ => "trace",
    };
    EnvFilter::try_new(level).unwrap_or_else(|_| EnvFilter::new("info"))
}

/// Installs the subscriber (once, at start-up).
pub fn init(filter: EnvFilter, format: LogFormat) {
    let journald = std::env::var_os("JOURNAL_STREAM").is_some();
    let b = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(io::stderr);
    match (format, journald) {
        (LogFormat::Json, _) => b.json().with_current_span(false).init(),
        (LogFormat::Text, true) => b
            .with_ansi(false)
            .event_format(Journald(format::format().without_time()))
            .init(),
        (LogFormat::Text, false) => b.with_ansi(io::stderr().is_terminal()).init(),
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
