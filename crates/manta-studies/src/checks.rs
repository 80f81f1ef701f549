//! Field checks shared by the study designs: each error names the field, the value and the
//! allowed range.

use manta_model::Material;

use crate::StudyError;

/// `v` finite and > 0 (`unit` completes the allowed range, e.g. `"mm"`).
pub(crate) fn positive(field: &str, v: f64, unit: &str) -> Result<(), StudyError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(StudyError::invalid(
            field,
            v,
            &format!("a finite value > 0 {unit}"),
        ))
    }
}

/// The sheet's St. Venant–Kirchhoff material, its density and the element size (at most a
/// third of the dome radius `radius`).
pub(crate) fn sheet_fields(
    youngs: f64,
    poisson: f64,
    density: f64,
    mesh_size: f64,
    radius: f64,
) -> Result<(), StudyError> {
    Material::StVenantKirchhoff { youngs, poisson }.validate()?;
    if !(density.is_finite() && (0.0..=1e-7).contains(&density)) {
        return Err(StudyError::invalid(
            "density",
            density,
            "0 <= density <= 1e-7 tonne/mm^3",
        ));
    }
    if !(mesh_size.is_finite() && mesh_size > 0.0 && mesh_size <= radius / 3.0) {
        return Err(StudyError::invalid(
            "mesh-size",
            mesh_size,
            &format!("0 < size <= R/3 = {:.3} mm", radius / 3.0),
        ));
    }
    Ok(())
}
