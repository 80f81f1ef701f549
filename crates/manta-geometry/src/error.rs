use manta_mesh::MeshError;
use thiserror::Error;

/// Errors of design validation and meshing.
///
/// Validation errors name the field (e.g. `dome[0].height`, `sizing.rim`,
/// `outline[3]`), the offending value and the admissible range, e.g.
/// `invalid dome[0].height = -1: expected h > 0 mm`.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DesignError {
    /// A design or sizing field is out of its admissible range.
    #[error("invalid {field} = {value}: expected {expected}")]
    Invalid {
        /// Field path, e.g. `"dome[1].chamber.radius"`.
        field: String,
        /// The offending value, formatted.
        value: String,
        /// The admissible range / requirement (with the reason where useful).
        expected: String,
    },
    /// The planar mesher failed (node budget exceeded, ...).
    #[error("meshing failed: {0}")]
    Mesh(#[from] MeshError),
    /// Internal consistency failure of the mesh assembly (should not happen for a valid design).
    #[error("mesh assembly failed: {0}")]
    Assembly(String),
}

impl DesignError {
    pub(crate) fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> DesignError {
        DesignError::Invalid {
            field: field.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }
}
