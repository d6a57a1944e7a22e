//! Errors of the library, by concern (after image-rs): the file system, decoding a
//! probe, encoding an output, and parameters or data the caller gave.

use std::path::PathBuf;

/// Result with the library's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// Every way the library can fail. The library never panics on user data.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be opened, read, written or renamed. The operating system's
    /// error is the [`source`](std::error::Error::source), so a chain printed on one
    /// line reads "path: what the system said".
    #[error("{}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        error: std::io::Error,
    },
    /// A probe file is not a readable image of its format.
    #[error("{}: cannot decode {format}: {reason}", path.display())]
    Decode {
        /// The file concerned.
        path: PathBuf,
        /// The container format, e.g. "Radiance HDR".
        format: &'static str,
        /// What is wrong with it, as a sentence fragment.
        reason: String,
    },
    /// An output could not be encoded.
    #[error("cannot encode {format}: {reason}")]
    Encode {
        /// The container format, e.g. "KTX2".
        format: &'static str,
        /// Why.
        reason: String,
    },
    /// The GPU backend could not be used (no adapter, a lost device, a limit).
    #[error("GPU backend: {reason}")]
    Gpu {
        /// What was tried and what failed.
        reason: String,
    },
    /// A parameter is out of its range or names nothing known.
    #[error("invalid {name} {value:?}: {reason}")]
    InvalidParameter {
        /// The parameter's name as the user knows it (e.g. "--size").
        name: &'static str,
        /// The offending value.
        value: String,
        /// What would be valid.
        reason: String,
    },
    /// The input's content violates the contract (e.g. NaN texels, wrong aspect).
    #[error("{}: {reason}", path.display())]
    InvalidInput {
        /// The file concerned.
        path: PathBuf,
        /// What is wrong with its content.
        reason: String,
    },
    /// A file extension names no supported format.
    #[error("{}: unsupported file type (expected {expected})", path.display())]
    UnsupportedFormat {
        /// The file concerned.
        path: PathBuf,
        /// The supported extensions.
        expected: &'static str,
    },
}

impl Error {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            error: source,
        }
    }

    pub(crate) fn invalid(
        name: &'static str,
        value: impl ToString,
        reason: impl Into<String>,
    ) -> Self {
        Error::InvalidParameter {
            name,
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    pub(crate) fn encode(format: &'static str, reason: impl Into<String>) -> Self {
        Error::Encode {
            format,
            reason: reason.into(),
        }
    }
}
