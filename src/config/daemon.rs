//! The daemon's tables of the config (`mocapd run`, interfaces.md "The
//! daemon's config"): `[source]`, `[pipeline]` and `[sinks.*]`, their
//! defaults and their validation into the shared problem list.

use super::{range_f, range_u};
use crate::source::v4l2::FormatPref;
use serde::Deserialize;

/// How a file source is played.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Pace {
    /// At the stream's own frame rate; the worker gets the newest frame and
    /// frames it cannot keep up with are dropped and counted, as from a camera.
    #[default]
    Realtime,
    /// As fast as the pipeline goes, every frame processed (capture waits
    /// for the worker instead of dropping).
    Fast,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SourceConfig {
    /// `v4l2:/dev/video0`, `y4m:PATH`, `y4m:-` (stdin) or `images:DIR`.
    pub uri: String,
    /// images: the frame rate; v4l2: the rate asked of the camera.
    pub fps: f64,
    pub pace: Pace,
    /// File sources: start again at the end; frame numbers and t keep rising.
    #[serde(rename = "loop")]
    pub loop_: bool,
    /// v4l2 only: the pixel format asked of the camera.
    pub format: FormatPref,
    /// v4l2 only: mmap buffers.
    pub buffers: u32,
}

impl Default for SourceConfig {
    fn default() -> Self {
        SourceConfig {
            uri: String::new(),
            fps: 30.0,
            pace: Pace::Realtime,
            loop_: false,
            format: FormatPref::Auto,
            buffers: 4,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PipelineConfig {
    /// How often the stats line is logged (and published where a sink
    /// publishes), seconds.
    pub stats_interval_s: f64,
    /// Frames each sink's queue holds; a slow sink drops its oldest.
    pub sink_queue: usize,
}

impl Default for PipelineConfig {
    fn default() -> Self {
        PipelineConfig {
            stats_interval_s: 10.0,
            sink_queue: 16,
        }
    }
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SinksConfig {
    pub jsonl: Option<JsonlSinkConfig>,
    pub mqtt: Option<super::mqtt::MqttSinkConfig>,
    pub uart: Option<super::UartSinkConfig>,
    pub can: Option<super::CanSinkConfig>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JsonlSinkConfig {
    /// A file (created or truncated), or "-" for stdout.
    pub path: String,
}

pub const SOURCE_SCHEMES: &str = "v4l2:/dev/videoN, y4m:PATH, y4m:- or images:DIR";

impl SourceConfig {
    pub(super) fn validate_into(&self, p: &mut Vec<String>) {
        let scheme = self
            .uri
            .split_once(':')
            .map(|(s, rest)| (s, rest.is_empty()));
        match scheme {
            Some(("v4l2" | "y4m" | "images", false)) => {}
            _ => p.push(format!(
                "source.uri = {:?} is not a source (use {SOURCE_SCHEMES})",
                self.uri
            )),
        }
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 1000.0) {
            p.push(format!("source.fps = {} must be in (0, 1000]", self.fps));
        }
        range_u(p, "source.buffers", self.buffers, 2, 32);
        let file = (self.uri.starts_with("y4m:") && self.uri != "y4m:-")
            || self.uri.starts_with("images:");
        if self.loop_ && !file {
            p.push(format!(
                "source.loop = true needs a file source (y4m:PATH or images:DIR); {:?} cannot be played again",
                self.uri
            ));
        }
    }
}

impl PipelineConfig {
    pub(super) fn validate_into(&self, p: &mut Vec<String>) {
        range_f(
            p,
            "pipeline.stats_interval_s",
            self.stats_interval_s,
            0.1,
            86_400.0,
        );
        if !(1..=1024).contains(&self.sink_queue) {
            p.push(format!(
                "pipeline.sink_queue = {} must be in 1..=1024",
                self.sink_queue
            ));
        }
    }
}

impl SinksConfig {
    /// How many sinks are configured.
    pub fn count(&self) -> usize {
        usize::from(self.jsonl.is_some())
            + usize::from(self.mqtt.is_some())
            + usize::from(self.uart.is_some())
            + usize::from(self.can.is_some())
    }

    /// `max_persons` (`tracking.max_persons`) sets the worst case a sink's
    /// link must carry.
    pub(super) fn validate_into(&self, p: &mut Vec<String>, max_persons: usize) {
        if let Some(j) = &self.jsonl {
            if j.path.is_empty() {
                p.push("sinks.jsonl.path must name a file, or \"-\" for stdout".into());
            }
        }
        if let Some(m) = &self.mqtt {
            m.validate_into(p);
        }
        if let Some(u) = &self.uart {
            u.validate_into(p, max_persons);
        }
        if let Some(c) = &self.can {
            c.validate_into(p, max_persons);
        }
    }
}
