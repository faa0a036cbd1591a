//! `[sinks.uart]` (docs/uart.md): the serial port, its baud and mode, the
//! optional rate keys, and their validation, including whether the worst
//! case at `tracking.max_persons` fits the baud.

use crate::sink::uart::rate;
use serde::Deserialize;

/// The standard termios rates from 1200 baud up (Linux `B1200` ...
/// `B4000000`).
pub const STANDARD_BAUDS: [u32; 22] = [
    1200, 1800, 2400, 4800, 9600, 19200, 38400, 57600, 115_200, 230_400, 460_800, 500_000, 576_000,
    921_600, 1_000_000, 1_152_000, 1_500_000, 2_000_000, 2_500_000, 3_000_000, 3_500_000,
    4_000_000,
];

/// What goes over the line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum UartMode {
    /// The poses JSONL line of docs/formats.md, one per frame.
    Ndjson,
    /// COBS-framed fixed packets (docs/uart.md).
    #[default]
    Binary,
}

impl UartMode {
    pub fn name(self) -> &'static str {
        match self {
            UartMode::Ndjson => "ndjson",
            UartMode::Binary => "binary",
        }
    }

    /// `max_hz` when the config leaves it out, before the line's limit.
    pub fn default_max_hz(self) -> f64 {
        match self {
            UartMode::Ndjson => 10.0,
            UartMode::Binary => 30.0,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UartSinkConfig {
    /// The serial device, e.g. `/dev/ttyUSB0` (a path; opened with retry).
    pub port: String,
    #[serde(default = "default_baud")]
    pub baud: u32,
    #[serde(default)]
    pub mode: UartMode,
    /// Frames a second at most; unset: the mode's default (30 binary, 10
    /// ndjson), lowered to what the baud carries at the worst case.
    #[serde(default)]
    pub max_hz: Option<f64>,
    /// Seconds between heartbeat status messages (binary mode).
    #[serde(default = "default_heartbeat_s")]
    pub heartbeat_s: f64,
    /// How long one frame's write may wait for room in the OS buffer
    /// before the rest of the frame is dropped, milliseconds.
    #[serde(default = "default_write_timeout_ms")]
    pub write_timeout_ms: u32,
}

fn default_baud() -> u32 {
    115_200
}
fn default_heartbeat_s() -> f64 {
    1.0
}
fn default_write_timeout_ms() -> u32 {
    20
}

/// Below this a derived `max_hz` is refused: the line is too slow to be
/// useful at the worst case.
pub const MIN_CARRIED_HZ: f64 = 1.0;

impl UartSinkConfig {
    /// The frame rate the sink aims at: `max_hz`, or the mode's default
    /// lowered to what the baud carries at `max_persons`.
    pub fn effective_max_hz(&self, max_persons: usize) -> f64 {
        self.max_hz.unwrap_or_else(|| {
            let carried = rate::carried_hz(self.mode, max_persons, self.baud, self.heartbeat_s);
            self.mode.default_max_hz().min(carried)
        })
    }

    pub fn validate_into(&self, p: &mut Vec<String>, max_persons: usize) {
        if self.port.is_empty() {
            p.push("sinks.uart.port must name a serial device, e.g. \"/dev/ttyUSB0\"".into());
        }
        let baud_ok = STANDARD_BAUDS.contains(&self.baud);
        if !baud_ok {
            let list: Vec<String> = STANDARD_BAUDS.iter().map(u32::to_string).collect();
            p.push(format!(
                "sinks.uart.baud = {} is not a standard rate (use one of {})",
                self.baud,
                list.join(", ")
            ));
        }
        let hb_ok = self.heartbeat_s.is_finite() && (0.1..=3600.0).contains(&self.heartbeat_s);
        if !hb_ok {
            p.push(format!(
                "sinks.uart.heartbeat_s = {} must be in [0.1, 3600]",
                self.heartbeat_s
            ));
        }
        if !(1..=1000).contains(&self.write_timeout_ms) {
            p.push(format!(
                "sinks.uart.write_timeout_ms = {} must be in 1..=1000",
                self.write_timeout_ms
            ));
        }
        let mut hz_ok = true;
        if let Some(hz) = self.max_hz {
            if !(hz.is_finite() && hz > 0.0 && hz <= 1000.0) {
                p.push(format!("sinks.uart.max_hz = {hz} must be in (0, 1000]"));
                hz_ok = false;
            }
        }
        if !(baud_ok && hb_ok && hz_ok) || max_persons == 0 {
            return;
        }
        self.validate_rate(p, max_persons);
    }

    /// One line for check-config: the worst-case byte rate against the line.
    pub fn summary(&self, max_persons: usize) -> String {
        let hz = self.effective_max_hz(max_persons);
        let need = rate::worst_bytes_per_s(self.mode, max_persons, hz, self.heartbeat_s);
        let line = rate::line_bytes_per_s(self.baud);
        format!(
            "sinks.uart: worst case {need:.0} B/s of the {line:.0} B/s {} baud carries ({:.0}%): {} mode, {hz:.1} Hz at {max_persons} persons",
            self.baud,
            100.0 * need / line,
            self.mode.name()
        )
    }

    /// The worst case (every frame at `max_persons`) against the baud.
    fn validate_rate(&self, p: &mut Vec<String>, n: usize) {
        let mode = self.mode;
        let carried = rate::carried_hz(mode, n, self.baud, self.heartbeat_s);
        let frame = rate::worst_frame_bytes(mode, n);
        let line = rate::line_bytes_per_s(self.baud);
        let what = match mode {
            UartMode::Binary => format!("{frame} B per binary frame"),
            UartMode::Ndjson => format!(
                "about {frame} B per poses line, a realistic worst case of {} B a person",
                rate::NDJSON_PERSON_MAX
            ),
        };
        match self.max_hz {
            Some(hz) if hz > carried => {
                let need = rate::worst_bytes_per_s(mode, n, hz, self.heartbeat_s);
                p.push(format!(
                    "sinks.uart.max_hz = {hz} with sinks.uart.mode = \"{}\" at tracking.max_persons = {n} \
                     needs up to {need:.0} B/s ({what}) but sinks.uart.baud = {} carries {line:.0} B/s \
                     (8N1, 10 bits a byte): lower max_hz to {:.1} or less, raise baud, or lower tracking.max_persons",
                    mode.name(),
                    self.baud,
                    (carried * 10.0).floor() / 10.0
                ));
            }
            None if carried < MIN_CARRIED_HZ => p.push(format!(
                "sinks.uart.baud = {} with sinks.uart.mode = \"{}\" at tracking.max_persons = {n} \
                 carries {carried:.2} worst-case frames/s ({what}, {line:.0} B/s at 8N1); at least \
                 {MIN_CARRIED_HZ} is needed: raise baud, use mode = \"binary\", lower tracking.max_persons, \
                 or set sinks.uart.max_hz to accept a lower rate",
                self.baud,
                mode.name()
            )),
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::config::{Config, ConfigError};

    const MIN: &str = "[camera]\nwidth = 640\nheight = 480\nhfov_deg = 60\n";

    fn problems(extra: &str) -> Vec<String> {
        match Config::from_toml(&format!("{MIN}{extra}"), "t.toml") {
            Ok(_) => vec![],
            Err(ConfigError::Invalid { problems, .. }) => problems,
            Err(e) => vec![e.to_string()],
        }
    }

    #[test]
    fn the_spec_example_is_valid_and_derives_its_rate() {
        let text = format!(
            "{MIN}[sinks.uart]\nport = \"/dev/ttyUSB0\"\nbaud = 115200\nmode = \"ndjson\"\n"
        );
        let c = Config::from_toml(&text, "t.toml").unwrap();
        let u = c.sinks.uart.unwrap();
        // 11520 B/s over 8 persons of ~800 B: under 2 lines a second.
        let hz = u.effective_max_hz(8);
        assert!((1.7..1.8).contains(&hz), "{hz}");
        assert!((u.effective_max_hz(1) - 10.0).abs() < 1e-9, "capped at 10");
        let b = "[sinks.uart]\nport = \"/dev/ttyUSB0\"\n";
        let c = Config::from_toml(&format!("{MIN}{b}"), "t.toml").unwrap();
        let u = c.sinks.uart.unwrap();
        assert_eq!((u.baud, u.mode.name()), (115_200, "binary"));
    }

    #[test]
    fn bad_keys_are_named() {
        let p = problems(
            "[sinks.uart]\nport = \"\"\nbaud = 11520\nmax_hz = 0\nheartbeat_s = 0\nwrite_timeout_ms = 0\n",
        );
        assert_eq!(p.len(), 5, "{p:?}");
        assert!(p[0].starts_with("sinks.uart.port must name"), "{p:?}");
        assert!(
            p[1].starts_with("sinks.uart.baud = 11520 is not a standard rate (use one of 1200,"),
            "{p:?}"
        );
        // In the order of the file's lines.
        assert!(p[2].starts_with("sinks.uart.max_hz = 0 must be in (0, 1000]"));
        assert!(p[3].starts_with("sinks.uart.heartbeat_s = 0 must be"));
        assert!(p[4].starts_with("sinks.uart.write_timeout_ms = 0 must be"));
        let e = Config::from_toml(
            &format!("{MIN}[sinks.uart]\nport = \"/dev/x\"\nmode = \"text\"\n"),
            "t.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("sinks.uart.mode") && e.contains("ndjson"), "{e}");
    }

    #[test]
    fn a_rate_above_the_baud_names_the_keys() {
        let p = problems("[sinks.uart]\nport = \"/dev/x\"\nmax_hz = 30\n");
        assert_eq!(p.len(), 1, "{p:?}");
        let m = &p[0];
        assert!(
            m.starts_with("sinks.uart.max_hz = 30 with sinks.uart.mode = \"binary\" at tracking.max_persons = 8"),
            "{m}"
        );
        assert!(
            m.contains("sinks.uart.baud = 115200 carries 11520 B/s")
                && m.contains("lower max_hz to 10.7"),
            "{m}"
        );
        // The same rate fits at 921600 baud, or with 2 persons.
        assert!(
            problems("[sinks.uart]\nport = \"/dev/x\"\nmax_hz = 30\nbaud = 921600\n").is_empty()
        );
        let two = "[tracking]\nmax_persons = 2\n[sinks.uart]\nport = \"/dev/x\"\nmax_hz = 30\n";
        assert!(problems(two).is_empty());
    }

    #[test]
    fn a_line_too_slow_for_the_worst_case_is_refused() {
        let p = problems("[sinks.uart]\nport = \"/dev/x\"\nbaud = 9600\nmode = \"ndjson\"\n");
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(
            p[0].starts_with("sinks.uart.baud = 9600 with sinks.uart.mode = \"ndjson\" at tracking.max_persons = 8 carries 0.15"),
            "{p:?}"
        );
        assert!(
            p[0].contains("realistic worst case of 800 B a person"),
            "{p:?}"
        );
        // Accepting a low rate explicitly is fine when it fits.
        let ok = "[sinks.uart]\nport = \"/dev/x\"\nbaud = 9600\nmode = \"ndjson\"\nmax_hz = 0.1\n";
        assert!(problems(ok).is_empty());
    }
}
