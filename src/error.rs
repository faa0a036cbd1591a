//! The crate's top-level error and its mapping to sysexits.h exit codes
//! (interfaces.md: 64 usage, 65 data, 74 I/O, 78 config).

use crate::config::ConfigError;
use crate::detect::DetectError;
use crate::formats::InputError;
use crate::source::SourceError;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Input(#[from] InputError),
    #[error("{what}: {source}")]
    Io {
        what: String,
        source: std::io::Error,
    },
    #[error(transparent)]
    Source(#[from] SourceError),
    #[error(transparent)]
    Detect(#[from] DetectError),
    #[error("{0}")]
    Usage(String),
}

impl Error {
    pub fn io(what: impl Into<String>, source: std::io::Error) -> Error {
        Error::Io {
            what: what.into(),
            source,
        }
    }

    /// The sysexits.h code for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Usage(_) => 64,
            Error::Input(InputError::Bad { .. }) => 65,
            Error::Input(InputError::Io { .. }) | Error::Io { .. } => 74,
            Error::Config(ConfigError::Read { .. }) => 74,
            Error::Config(_) => 78,
            Error::Source(SourceError::Unsupported { .. }) => 64,
            Error::Source(SourceError::BadData { .. }) => 65,
            Error::Source(SourceError::Io { .. } | SourceError::Lost { .. }) => 74,
            // A model or library that is not there cannot be read (74); one
            // whose content is wrong (checksum, shapes) is bad data (65).
            Error::Detect(DetectError::NoLibrary { .. } | DetectError::Library { .. }) => 74,
            Error::Detect(DetectError::Model { message, .. })
                if message.starts_with("no such file") =>
            {
                74
            }
            Error::Detect(DetectError::Model { .. }) => 65,
            Error::Detect(DetectError::Inference { .. } | DetectError::Letterbox(_)) => 65,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_codes_follow_sysexits() {
        let bad = Error::Input(InputError::Bad {
            source_name: "x".into(),
            line: 3,
            message: "m".into(),
        });
        assert_eq!(bad.exit_code(), 65);
        let cfg = Error::Config(ConfigError::Invalid {
            path: "c".into(),
            problems: vec!["m".into()],
        });
        assert_eq!(cfg.exit_code(), 78);
        let io = Error::io("writing out", std::io::Error::other("disk full"));
        assert_eq!(io.exit_code(), 74);
        assert_eq!(Error::Usage("u".into()).exit_code(), 64);
    }
}
