//! Errors of the studies.

/// What stopped a study.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A user value outside its allowed range (names the field, value and range).
    #[error("{0}")]
    Invalid(String),
    #[error("geometry: {0}")]
    Design(#[from] manta_geometry::DesignError),
    #[error("model: {0}")]
    Model(#[from] manta_model::ModelError),
    /// A solve failed; the study keeps and writes what it has.
    #[error("{stage}: {message}")]
    Solve { stage: String, message: String },
    #[error("output: {0}")]
    Output(#[from] manta_output::OutputError),
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

impl StudyError {
    pub fn invalid(field: &str, value: impl std::fmt::Display, allowed: &str) -> Self {
        StudyError::Invalid(format!("invalid {field} = {value}: expected {allowed}"))
    }
    pub fn solve(stage: &str, message: impl Into<String>) -> Self {
        StudyError::Solve {
            stage: stage.into(),
            message: message.into(),
        }
    }
}

/// The message of a caught panic (a study that records a failed point instead of aborting).
pub(crate) fn panic_text(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "unknown panic".into())
}
