//! Errors of model construction and evaluation.

/// What went wrong while building or evaluating a model.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A user value outside its allowed range.
    #[error("invalid {field} = {value}: expected {allowed}")]
    Invalid {
        field: String,
        value: String,
        allowed: String,
    },
    #[error("mesh: {0}")]
    Mesh(String),
    #[error("material: {0}")]
    Material(String),
    #[error("element: {0}")]
    Element(String),
    #[error("element {element}: {message}")]
    AtElement { element: usize, message: String },
}

impl ModelError {
    pub fn invalid(field: &str, value: impl std::fmt::Display, allowed: &str) -> Self {
        ModelError::Invalid {
            field: field.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }
}
