//! `[log]`: the daemon's log level (or per-module filter) and its format,
//! text or JSON lines; validated into the shared problem list.

use serde::Deserialize;

/// How each log line is written to stderr.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum LogFormat {
    /// Human text; under journald without timestamps and with the syslog
    /// priority prefix, so `journalctl -p warning` works.
    #[default]
    Text,
    /// One JSON object per line (timestamp, level, target, fields).
    Json,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LogConfig {
    /// `error`, `warn`, `info`, `debug` or `trace`, or comma-separated
    /// `target=level` directives (`info,mocapd::sink=debug`). `-v` on the
    /// command line and `RUST_LOG` take precedence.
    pub level: String,
    pub format: LogFormat,
}

impl Default for LogConfig {
    fn default() -> Self {
        LogConfig {
            level: "info".into(),
            format: LogFormat::Text,
        }
    }
}

const LEVELS: [&str; 6] = ["off", "error", "warn", "info", "debug", "trace"];

impl LogConfig {
    pub(super) fn validate_into(&self, p: &mut Vec<String>) {
        let bad: Vec<&str> = self
            .level
            .split(',')
            .map(str::trim)
            .filter(|d| {
                let (target, level) = d.rsplit_once('=').unwrap_or(("x", d));
                let target_ok = !target.is_empty()
                    && target
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':');
                !(target_ok && LEVELS.contains(&level.to_ascii_lowercase().as_str()))
            })
            .collect();
        if !bad.is_empty() {
            p.push(format!(
                "log.level = {:?}: {:?} is not a level (use {} or target=level directives, e.g. \"info,mocapd::sink=debug\")",
                self.level,
                bad.join(","),
                LEVELS.join(", ")
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problems(level: &str) -> Vec<String> {
        let mut p = Vec::new();
        LogConfig {
            level: level.into(),
            format: LogFormat::Json,
        }
        .validate_into(&mut p);
        p
    }

    #[test]
    fn levels_and_directives_pass_and_anything_else_is_named() {
        for ok in [
            "info",
            "WARN",
            "info,mocapd::sink=debug",
            "off",
            "mocapd=trace",
        ] {
            assert_eq!(problems(ok), Vec::<String>::new(), "{ok}");
        }
        let p = problems("loud,mocapd=info");
        assert_eq!(p.len(), 1);
        assert!(
            p[0].starts_with("log.level = \"loud,mocapd=info\": \"loud\" is not"),
            "{p:?}"
        );
        assert_eq!(problems("").len(), 1);
        assert_eq!(problems("=debug").len(), 1);
    }
}
