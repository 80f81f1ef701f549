//! Checks of model spec fields shared by the shell and solid models.

use crate::ModelError;

/// `values` for `n` elements: one value for all, or one per element.
pub(crate) fn per_element<T: Copy>(
    values: &[T],
    n: usize,
    field: &str,
) -> Result<Vec<T>, ModelError> {
    match values.len() {
        1 => Ok(vec![values[0]; n]),
        m if m == n => Ok(values.to_vec()),
        m => Err(ModelError::invalid(
            field,
            format!("{m} values"),
            &format!("1 or {n} (one per element)"),
        )),
    }
}

/// Checks that the mass density (tonne/mm^3) is finite and non-negative.
pub(crate) fn check_density(density: f64) -> Result<(), ModelError> {
    if !(density.is_finite() && density >= 0.0) {
        return Err(ModelError::invalid(
            "density",
            density,
            "a finite value >= 0 tonne/mm^3",
        ));
    }
    Ok(())
}
