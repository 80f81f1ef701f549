//! manta's models as ABAQUS/CalculiX decks, and manta against CalculiX on the same model.
//!
//! * [`export`]: the dome unit cell's indentation test as a deck (S3, S6 or C3D10), the one
//!   `manta export-inp dome` writes and `manta crosscheck` gives to CalculiX;
//! * [`calculix`]: running `ccx` on a deck and reading its `.dat` results;
//! * [`crosscheck`]: the dome cell indentation test in manta and in CalculiX, with both curves'
//!   features, their differences, both wall times, the curves and a plot.
//!
//! The crate sits above `manta-inp` (the deck format: reader, writer, runner) and
//! `manta-studies` (the dome cell), so that neither of those depends on the other.

pub mod calculix;
pub mod crosscheck;
pub mod export;

use manta_output::OutputError;
use manta_studies::StudyError;

/// What stopped an export or a cross-check.
#[derive(Debug, thiserror::Error)]
pub enum CcxError {
    /// A value outside its allowed range, or a model that cannot be built (the whole message).
    #[error("{0}")]
    Invalid(String),
    #[error(transparent)]
    Study(#[from] StudyError),
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Writing a result file failed (`what` names the file).
    #[error("{what}")]
    Write {
        what: String,
        #[source]
        source: OutputError,
    },
    /// Running a program or reading its output failed (`what` says which).
    #[error("{what}")]
    Run {
        what: String,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

impl CcxError {
    fn invalid(message: impl Into<String>) -> Self {
        CcxError::Invalid(message.into())
    }
}
