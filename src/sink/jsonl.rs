//! The JSON-lines sink: the poses stream of interfaces.md, one line per
//! processed frame, to a file or stdout, so the daemon is useful with no
//! broker at all. Each line goes out in one write, so a reader (or a file
//! cut by a kill) never sees half a line.

use super::{Delivery, Output, Sink, SinkError};
use crate::config::JsonlSinkConfig;
use crate::error::Error;
use crate::offline::JsonLines;
use std::io::Write;

pub struct JsonlSink {
    out: JsonLines<Box<dyn Write + Send>>,
    path: String,
}

impl JsonlSink {
    /// Creates (or truncates; with `append`, after a reload, appends to)
    /// the file, or takes stdout for "-".
    pub fn open(cfg: &JsonlSinkConfig, append: bool) -> Result<JsonlSink, Error> {
        let w: Box<dyn Write + Send> = if cfg.path == "-" {
            Box::new(std::io::stdout())
        } else {
            let f = std::fs::OpenOptions::new()
                .create(true)
                .write(true)
                .append(append)
                .truncate(!append)
                .open(&cfg.path)
                .map_err(|e| {
                    Error::io(format!("sinks.jsonl.path: cannot create {}", cfg.path), e)
                })?;
            Box::new(f)
        };
        Ok(JsonlSink {
            out: JsonLines::new(w, "poses"),
            path: if cfg.path == "-" {
                "<stdout>".into()
            } else {
                cfg.path.clone()
            },
        })
    }
}

impl Sink for JsonlSink {
    fn name(&self) -> &'static str {
        "jsonl"
    }

    fn write(&mut self, out: &Output) -> Result<Delivery, SinkError> {
        self.out
            .write(&out.poses)
            .and_then(|()| self.out.flush())
            .map(|()| Delivery::Sent)
            .map_err(|e| SinkError {
                sink: "jsonl",
                message: format!("{}: {e}", self.path),
                fatal: true,
            })
    }
}
