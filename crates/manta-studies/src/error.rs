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
